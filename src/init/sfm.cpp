#include "msvio/init/sfm.h"

#include <cmath>
#include <optional>

#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>

namespace msvio {
namespace {

/// Camera-from-world transform used inside SfM: x_c = R_cw x_w + t_cw.
struct CameraFromWorld {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return q * x + t; }
  Pose worldFromCamera() const { return Pose(q, t).inverse(); }
};

/// Reprojection residual (3.211): z(R l + p) − z(h), scaled to pixels so that thresholds and the
/// reported RMS are in pixels. Autodiff: SfM runs once per initialization attempt, and the
/// analytic form (3.214)-(3.216) would buy nothing measurable.
struct SfmReprojectionError {
  SfmReprojectionError(const Eigen::Vector2d& obs, double focal) : obs_(obs), focal_(focal) {}
  template <typename T>
  bool operator()(const T* q_cw, const T* t_cw, const T* l_w, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(q_cw);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t(t_cw);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> l(l_w);
    const Eigen::Matrix<T, 3, 1> p = q * l + t;
    if (p.z() < T(1e-9)) return false;  // behind the camera: reject the step
    r[0] = T(focal_) * (p.x() / p.z() - T(obs_.x()));
    r[1] = T(focal_) * (p.y() / p.z() - T(obs_.y()));
    return true;
  }
  Eigen::Vector2d obs_;
  double focal_;
};

class SfmSolver {
 public:
  SfmSolver(const std::vector<SfmFrame>& frames, double focal, const SfmOptions& o)
      : frames_(frames), focal_(focal), opt_(o), poses_(frames.size()) {}

  Result<SfmResult> run() {
    const int n = static_cast<int>(frames_.size());
    if (n < 3) return Status::Errorf("SfM needs at least 3 keyframes, got {}", n);
    const int last = n - 1;
    std::string why_not = "no keyframe had enough correspondences with the newest";
    int l = -1;
    for (int i = 0; i < last && l < 0; ++i) {
      const Status s = tryRelativePose(i, last);
      if (s.ok()) {
        l = i;
      } else {
        why_not = s.message();
      }
    }
    if (l < 0) return Status::Error("SfM: " + why_not);

    triangulatePair(l, last);
    for (int i = l + 1; i < last; ++i) {
      if (Status s = solvePnp(i, i - 1); !s.ok()) return s;
      triangulatePair(i, last);
    }
    for (int i = l + 1; i < last; ++i) triangulatePair(l, i);
    for (int i = l - 1; i >= 0; --i) {
      if (Status s = solvePnp(i, i + 1); !s.ok()) return s;
      triangulatePair(i, l);
    }
    triangulateRemaining();
    if (Status s = bundleAdjust(l, last); !s.ok()) return s;

    SfmResult result;
    result.reference_index = l;
    for (const auto& p : poses_) result.T_lc.push_back(p->worldFromCamera());
    result.landmarks = landmarks_;
    result.rms_px = rms_px_;
    if (!(rms_px_ <= opt_.max_ba_rms_px)) {
      return Status::Errorf("SfM: bundle adjustment RMS error {:.3f} px exceeds {:.3f} px", rms_px_,
                            opt_.max_ba_rms_px);
    }
    return result;
  }

 private:
  Status tryRelativePose(int i, int last) {
    std::vector<cv::Point2d> a, b;
    double parallax = 0.0;
    for (const auto& [id, x] : frames_[i].features) {
      auto it = frames_[last].features.find(id);
      if (it == frames_[last].features.end()) continue;
      a.emplace_back(x.x(), x.y());
      b.emplace_back(it->second.x(), it->second.y());
      parallax += (x - it->second).norm();
    }
    const int m = static_cast<int>(a.size());
    if (m < opt_.min_correspondences) {
      return Status::Errorf("keyframe {} shares {} features with the newest (< {})", i, m,
                            opt_.min_correspondences);
    }
    parallax = parallax / m * focal_;
    if (parallax < opt_.min_parallax_px) {
      return Status::Errorf("keyframe {} has mean parallax {:.1f} px to the newest (< {:.1f} px)", i, parallax,
                            opt_.min_parallax_px);
    }
    cv::setRNGSeed(opt_.seed);  // OpenCV's RANSAC draws from cv::theRNG()
    cv::Mat mask;
    const cv::Mat E = cv::findEssentialMat(a, b, 1.0, cv::Point2d(0, 0), cv::RANSAC, opt_.ransac_confidence,
                                           opt_.ransac_threshold_px / focal_, mask);
    if (E.rows != 3 || E.cols != 3) return Status::Errorf("keyframe {}: essential matrix estimation failed", i);
    cv::Mat R, t;
    const int inliers = cv::recoverPose(E, a, b, R, t, 1.0, cv::Point2d(0, 0), mask);
    if (inliers < opt_.min_inliers) {
      return Status::Errorf("keyframe {}: {} essential-matrix inliers (< {})", i, inliers, opt_.min_inliers);
    }
    Eigen::Matrix3d R_e;
    Eigen::Vector3d t_e;
    cv::cv2eigen(R, R_e);
    cv::cv2eigen(t, t_e);
    // OpenCV: x_last = R x_i + t, i.e. the camera-from-world transform of `last` with i as world.
    poses_[i] = CameraFromWorld{};
    poses_[last] = CameraFromWorld{Eigen::Quaterniond(R_e).normalized(), t_e};
    return Status::Ok();
  }

  std::optional<Eigen::Vector3d> triangulate(const CameraFromWorld& c0, const CameraFromWorld& c1,
                                             const Eigen::Vector2d& x0, const Eigen::Vector2d& x1) const {
    auto p = triangulateTwoView(c0.worldFromCamera(), c1.worldFromCamera(), x0, x1);
    if (!p.ok()) return std::nullopt;
    const double max_err = opt_.max_reprojection_px / focal_;
    for (const auto* c : {&c0, &c1}) {
      const Eigen::Vector3d pc = c->apply(*p);
      if (pc.z() <= 1e-6) return std::nullopt;
    }
    if ((c0.apply(*p).head<2>() / c0.apply(*p).z() - x0).norm() > max_err) return std::nullopt;
    if ((c1.apply(*p).head<2>() / c1.apply(*p).z() - x1).norm() > max_err) return std::nullopt;
    const Eigen::Vector3d r0 = *p - c0.worldFromCamera().p, r1 = *p - c1.worldFromCamera().p;
    const double angle = std::acos(std::clamp(r0.normalized().dot(r1.normalized()), -1.0, 1.0));
    if (angle * 180.0 / M_PI < opt_.min_triangulation_angle_deg) return std::nullopt;
    return *p;
  }

  void triangulatePair(int i, int j) {
    if (!poses_[i] || !poses_[j]) return;
    for (const auto& [id, xi] : frames_[i].features) {
      if (landmarks_.count(id)) continue;
      auto it = frames_[j].features.find(id);
      if (it == frames_[j].features.end()) continue;
      if (auto p = triangulate(*poses_[i], *poses_[j], xi, it->second)) landmarks_[id] = *p;
    }
  }

  /// Features seen by two or more posed keyframes but not yet triangulated: use the first and
  /// last keyframes that see them (largest baseline).
  void triangulateRemaining() {
    std::map<int64_t, std::pair<int, int>> span;
    for (int k = 0; k < static_cast<int>(frames_.size()); ++k) {
      if (!poses_[k]) continue;
      for (const auto& [id, x] : frames_[k].features) {
        (void)x;
        if (landmarks_.count(id)) continue;
        auto [it, inserted] = span.try_emplace(id, k, k);
        if (!inserted) it->second.second = k;
      }
    }
    for (const auto& [id, s] : span) {
      if (s.first == s.second) continue;
      if (auto p = triangulate(*poses_[s.first], *poses_[s.second], frames_[s.first].features.at(id),
                               frames_[s.second].features.at(id))) {
        landmarks_[id] = *p;
      }
    }
  }

  Status solvePnp(int i, int guess_from) {
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> img;
    for (const auto& [id, x] : frames_[i].features) {
      auto it = landmarks_.find(id);
      if (it == landmarks_.end()) continue;
      obj.emplace_back(it->second.x(), it->second.y(), it->second.z());
      img.emplace_back(x.x(), x.y());
    }
    if (static_cast<int>(obj.size()) < opt_.min_pnp_points) {
      return Status::Errorf("SfM: keyframe {} sees {} triangulated points (< {}) for PnP", i, obj.size(),
                            opt_.min_pnp_points);
    }
    const CameraFromWorld& g = *poses_[guess_from];
    cv::Mat rvec, tvec;
    cv::Mat R;
    cv::eigen2cv(Eigen::Matrix3d(g.q.toRotationMatrix()), R);
    cv::Rodrigues(R, rvec);
    cv::eigen2cv(g.t, tvec);
    const bool ok = cv::solvePnP(obj, img, cv::Mat::eye(3, 3, CV_64F), cv::Mat(), rvec, tvec, true,
                                 cv::SOLVEPNP_ITERATIVE);
    if (!ok) return Status::Errorf("SfM: PnP failed for keyframe {}", i);
    cv::Rodrigues(rvec, R);
    Eigen::Matrix3d R_e;
    Eigen::Vector3d t_e;
    cv::cv2eigen(R, R_e);
    cv::cv2eigen(tvec, t_e);
    if (!R_e.allFinite() || !t_e.allFinite()) return Status::Errorf("SfM: PnP diverged for keyframe {}", i);
    poses_[i] = CameraFromWorld{Eigen::Quaterniond(R_e).normalized(), t_e};
    return Status::Ok();
  }

  Status bundleAdjust(int l, int last) {
    ceres::Problem::Options po;
    po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    ceres::EigenQuaternionManifold quat_manifold;
    const int n = static_cast<int>(frames_.size());
    std::vector<Eigen::Quaterniond> q(n);
    std::vector<Eigen::Vector3d> t(n);
    for (int k = 0; k < n; ++k) {
      q[k] = poses_[k]->q;
      t[k] = poses_[k]->t;
    }
    int residuals = 0;
    for (int k = 0; k < n; ++k) {
      for (const auto& [id, x] : frames_[k].features) {
        auto it = landmarks_.find(id);
        if (it == landmarks_.end()) continue;
        auto* cost = new ceres::AutoDiffCostFunction<SfmReprojectionError, 2, 4, 3, 3>(
            new SfmReprojectionError(x, focal_));
        problem.AddResidualBlock(cost, nullptr, q[k].coeffs().data(), t[k].data(), it->second.data());
        ++residuals;
      }
      if (problem.HasParameterBlock(q[k].coeffs().data())) {
        problem.SetManifold(q[k].coeffs().data(), &quat_manifold);
      }
    }
    if (residuals == 0) return Status::Error("SfM: no observations for bundle adjustment");
    // Gauge: keyframe l fixed (origin and orientation), newest keyframe's position fixed (scale).
    if (problem.HasParameterBlock(q[l].coeffs().data())) problem.SetParameterBlockConstant(q[l].coeffs().data());
    if (problem.HasParameterBlock(t[l].data())) problem.SetParameterBlockConstant(t[l].data());
    if (problem.HasParameterBlock(t[last].data())) problem.SetParameterBlockConstant(t[last].data());

    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_SCHUR;
    so.max_num_iterations = opt_.ba_max_iterations;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    if (!summary.IsSolutionUsable()) return Status::Error("SfM: bundle adjustment failed: " + summary.message);
    for (int k = 0; k < n; ++k) poses_[k] = CameraFromWorld{q[k].normalized(), t[k]};
    rms_px_ = std::sqrt(2.0 * summary.final_cost / (2.0 * residuals));
    return Status::Ok();
  }

  const std::vector<SfmFrame>& frames_;
  double focal_;
  SfmOptions opt_;
  std::vector<std::optional<CameraFromWorld>> poses_;
  std::map<int64_t, Eigen::Vector3d> landmarks_;
  double rms_px_ = 0.0;
};

}  // namespace

Result<Eigen::Vector3d> triangulateTwoView(const Pose& T_wc0, const Pose& T_wc1, const Eigen::Vector2d& x0,
                                           const Eigen::Vector2d& x1) {
  // DLT: each view gives x (P_3 X) − P_1 X = 0 and y (P_3 X) − P_2 X = 0 with P = [R_cw | t_cw].
  Eigen::Matrix4d A;
  int row = 0;
  for (const auto& [T_wc, x] : {std::pair<const Pose&, const Eigen::Vector2d&>(T_wc0, x0),
                                std::pair<const Pose&, const Eigen::Vector2d&>(T_wc1, x1)}) {
    const Pose T_cw = T_wc.inverse();
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = T_cw.R();
    P.col(3) = T_cw.p;
    A.row(row++) = x.x() * P.row(2) - P.row(0);
    A.row(row++) = x.y() * P.row(2) - P.row(1);
  }
  const Eigen::JacobiSVD<Eigen::Matrix4d> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d X = svd.matrixV().col(3);
  if (std::abs(X(3)) < 1e-12) return Status::Error("triangulation: point at infinity");
  const Eigen::Vector3d p = X.head<3>() / X(3);
  if (!p.allFinite()) return Status::Error("triangulation: not finite");
  return p;
}

Result<SfmResult> solveSfm(const std::vector<SfmFrame>& frames, double focal_px, const SfmOptions& options) {
  if (Status s = validateOptions(options); !s.ok()) return s;
  if (!(focal_px > 0)) return Status::Errorf("SfM: focal length {} must be positive", focal_px);
  return SfmSolver(frames, focal_px, options).run();
}

}  // namespace msvio
