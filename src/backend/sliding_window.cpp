#include "msvio/backend/sliding_window.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>
#include <Eigen/SparseCore>
#include <ceres/ceres.h>

#include "msvio/backend/covariance.h"
#include "msvio/backend/factors/anchored_reprojection_factor.h"
#include "msvio/backend/factors/bias_prior.h"
#include "msvio/backend/factors/first_estimate.h"
#include "msvio/backend/factors/imu_factor.h"
#include "msvio/backend/factors/reprojection_factor.h"
#include "msvio/backend/manifold.h"
#include "msvio/backend/window_solver.h"
#include "msvio/core/so3.h"

namespace msvio {

using TrailKey = std::pair<int, int64_t>;  // (camera, feature id)

struct SlidingWindow::Keyframe {
  Timestamp t_ns = 0;
  double pose[7] = {0, 0, 0, 0, 0, 0, 1};  // p (3), q (x y z w)
  double sb[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};  // v, b_a, b_ω
  std::optional<Preintegrator> imu_from_prev;
  std::map<TrailKey, Eigen::Vector2d> obs;

  Pose T_wb() const {
    return Pose(Eigen::Quaterniond(pose[6], pose[3], pose[4], pose[5]).normalized(),
                Eigen::Vector3d(pose[0], pose[1], pose[2]));
  }
  void setState(const NavState& x) {
    t_ns = x.t_ns;
    Eigen::Map<Eigen::Vector3d>{pose} = x.p;
    Eigen::Map<Eigen::Quaterniond>{pose + 3} = x.q.normalized();
    Eigen::Map<Eigen::Vector3d>{sb} = x.v;
    Eigen::Map<Eigen::Vector3d>{sb + 3} = x.b_a;
    Eigen::Map<Eigen::Vector3d>{sb + 6} = x.b_w;
  }
};

struct SlidingWindow::Trail {
  int cam_id = 0;
  int64_t id = 0;
  std::vector<Keyframe*> observers;  // window order; observers.front() is the anchor
  /// Landmark λ = [x, y, ρ]: point on the anchor camera's normalized plane and inverse depth,
  /// p_ci = [x, y, 1] / ρ. With the thesis' inverse-depth model [x, y] stays at the anchor
  /// observation (3.136); with the anchored-bearing model it is estimated
  /// (factors/anchored_reprojection_factor.h).
  double lm[3] = {0.0, 0.0, 0.0};
  bool has_depth = false;
  double invDepth() const { return lm[2]; }
  Eigen::Vector3d anchorPoint() const { return Eigen::Vector3d(lm[0], lm[1], 1.0) / lm[2]; }  ///< p_ci [m]
};

struct SlidingWindow::Problem {
  /// with_ceres = false: only the cost functions are kept here (the native solver refers to them).
  explicit Problem(bool with_ceres) {
    if (with_ceres) problem = std::make_unique<ceres::Problem>(makeOptions());
  }
  static ceres::Problem::Options makeOptions() {
    ceres::Problem::Options o;
    o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // one shared Cauchy loss below
    return o;
  }
  PoseManifold pose_manifold;
  std::unique_ptr<ceres::LossFunction> reprojection_loss;  // shared by every reprojection residual
  std::unique_ptr<ceres::Problem> problem;                   // Ceres path only
  std::vector<std::unique_ptr<ceres::CostFunction>> owned;   // native path: the cost functions
  // The landmarks are solved in this contiguous copy (3 values per trail, Trail::lm), not in the
  // trails: Ceres orders the blocks of one ordering group by address, so blocks in heap nodes
  // would make the elimination order (and the last bits of the solution) depend on allocation
  // history. Values 3i..3i+2 belong to depth_trails[i]; depth_blocks[i] is the block Ceres sees
  // (all 3 values, or only ρ for the inverse-depth model); optimize() writes the solution back.
  std::vector<double> depth_values;
  std::vector<Trail*> depth_trails;
  std::vector<double*> depth_blocks;
  /// A residual of landmark i, with the window indices of its two poses (anchor residual of the
  /// anchored-bearing model: observer = −1, no pose).
  struct DepthResidual {
    ceres::ResidualBlockId id;
    int anchor;
    int observer;
  };
  std::vector<std::vector<DepthResidual>> depth_residuals;  // parallel to depth_values (Ceres path)
  std::vector<ceres::ResidualBlockId> state_residuals;      // IMU, priors, gauge: keyframe states only
  int num_reprojection = 0;
};

SlidingWindow::SlidingWindow(const SlidingWindowOptions& options, const ImuOptions& imu_options,
                             std::vector<CameraCalibration> cameras)
    : options_(options),
      imu_options_(imu_options),
      cameras_(std::move(cameras)),
      anchored_bearing_(options.landmark_model == "anchored_bearing") {}

bool SlidingWindow::hasTrail(int cam_id, int64_t feature_id) const {
  return trails_.count(TrailKey(cam_id, feature_id)) > 0;
}

void SlidingWindow::setLandmark(Trail& trail, const Eigen::Vector3d& p_ci) const {
  // The thesis' model keeps the anchor observation as the bearing (3.136); the anchored-bearing
  // model starts from the point's own bearing.
  const Eigen::Vector2d& h = trail.observers.front()->obs.at(TrailKey(trail.cam_id, trail.id));
  const Eigen::Vector2d xy = anchored_bearing_ ? Eigen::Vector2d(p_ci.head<2>() / p_ci.z()) : h;
  trail.lm[0] = xy.x();
  trail.lm[1] = xy.y();
  trail.lm[2] = 1.0 / p_ci.z();
  trail.has_depth = true;
}

SlidingWindow::~SlidingWindow() = default;

NavState SlidingWindow::state(size_t k) const {
  const Keyframe& kf = *keyframes_.at(k);
  NavState x;
  x.t_ns = kf.t_ns;
  const Pose T = kf.T_wb();
  x.p = T.p;
  x.q = T.q;
  x.v = Eigen::Map<const Eigen::Vector3d>(kf.sb);
  x.b_a = Eigen::Map<const Eigen::Vector3d>(kf.sb + 3);
  x.b_w = Eigen::Map<const Eigen::Vector3d>(kf.sb + 6);
  return x;
}

int SlidingWindow::numTrackedFeatures() const {
  int n = 0;
  for (const auto& [key, t] : trails_) n += t.has_depth ? 1 : 0;
  return n;
}

std::map<int64_t, Eigen::Vector3d> SlidingWindow::landmarks() const {
  std::map<int64_t, Eigen::Vector3d> out;
  for (const auto& [key, t] : trails_) {
    if (!t.has_depth || t.observers.empty()) continue;
    const Keyframe* a = t.observers.front();
    const Pose T_wc = a->T_wb() * cameras_[t.cam_id].T_bc;
    out[key.second] = T_wc * t.anchorPoint();
  }
  return out;
}

Status SlidingWindow::initialize(const std::vector<NavState>& states,
                                 const std::vector<std::vector<WindowObservation>>& obs,
                                 std::vector<Preintegrator> imu_between,
                                 const std::map<int64_t, Eigen::Vector3d>& landmarks_w) {
  if (Status s = validateOptions(options_); !s.ok()) return s;
  if (states.size() < 2 || obs.size() != states.size() || imu_between.size() + 1 != states.size()) {
    return Status::Errorf("SlidingWindow::initialize: {} states, {} observation sets, {} preintegrations",
                          states.size(), obs.size(), imu_between.size());
  }
  keyframes_.clear();
  trails_.clear();
  priors_.clear();
  gauge_pose_.reset();
  // The bias prior is centred on the initializer's biases (bias_prior.h).
  bias_prior_acc_ = states.front().b_a;
  bias_prior_gyro_ = states.front().b_w;
  for (size_t k = 0; k < states.size(); ++k) {
    std::optional<Preintegrator> pre;
    if (k > 0) pre = std::move(imu_between[k - 1]);
    if (Status s = addKeyframe(states[k], obs[k], std::move(pre)); !s.ok()) return s;
  }
  for (auto& [key, trail] : trails_) {
    auto it = landmarks_w.find(key.second);
    const Keyframe* a = trail.observers.front();
    if (it != landmarks_w.end()) {
      const Pose T_cw = (a->T_wb() * cameras_[trail.cam_id].T_bc).inverse();
      const Eigen::Vector3d p_ci = T_cw * it->second;
      if (p_ci.z() > options_.min_depth_m && p_ci.z() < options_.max_depth_m) {
        setLandmark(trail, p_ci);
        continue;
      }
    }
    triangulate(trail);
  }
  return Status::Ok();
}

Status SlidingWindow::addKeyframe(const NavState& guess, const std::vector<WindowObservation>& obs,
                                  std::optional<Preintegrator> imu_from_prev) {
  if (!keyframes_.empty() && guess.t_ns <= keyframes_.back()->t_ns) {
    return Status::Errorf("SlidingWindow: keyframe at {} ns is not after the newest ({} ns)", guess.t_ns,
                          keyframes_.back()->t_ns);
  }
  if (!keyframes_.empty() && !imu_from_prev) {
    return Status::Error("SlidingWindow: a keyframe after the first needs its preintegration");
  }
  auto kf = std::make_unique<Keyframe>();
  kf->setState(guess);
  kf->imu_from_prev = std::move(imu_from_prev);
  for (const auto& o : obs) {
    if (o.cam_id < 0 || o.cam_id >= static_cast<int>(cameras_.size())) {
      return Status::Errorf("SlidingWindow: observation of unknown camera {}", o.cam_id);
    }
    if (!o.xn.allFinite()) continue;
    const TrailKey key(o.cam_id, o.feature_id);
    kf->obs[key] = o.xn;
    Trail& t = trails_[key];
    t.cam_id = o.cam_id;
    t.id = o.feature_id;
    t.observers.push_back(kf.get());
  }
  keyframes_.push_back(std::move(kf));
  return Status::Ok();
}

bool SlidingWindow::triangulate(Trail& trail) const {
  // Multi-view DLT in the anchor camera's frame: each observation x_j of camera pose T_{c_j c_a}
  // gives two rows of x (P_3 X) − P_1 X = 0, y (P_3 X) − P_2 X = 0 (X in the anchor camera).
  // A second pass without the observations that reproject beyond triangulation_threshold_px keeps
  // gross outliers from corrupting the initial depth; an outlying anchor rejects the trail.
  trail.has_depth = false;
  const size_t n = trail.observers.size();
  if (n < 2) return false;
  const TrailKey key(trail.cam_id, trail.id);
  const CameraCalibration& cam = cameras_[trail.cam_id];
  const Pose T_wa = trail.observers.front()->T_wb() * cam.T_bc;
  std::vector<Pose> T_ja(n);
  for (size_t j = 0; j < n; ++j) T_ja[j] = (trail.observers[j]->T_wb() * cam.T_bc).inverse() * T_wa;
  std::vector<char> use(n, 1);
  Eigen::Vector3d p_a = Eigen::Vector3d::Zero();
  for (int pass = 0; pass < 2; ++pass) {
    int rows = 0;
    Eigen::MatrixXd A(2 * n, 4);
    for (size_t j = 0; j < n; ++j) {
      if (!use[j]) continue;
      Eigen::Matrix<double, 3, 4> P;
      P.leftCols<3>() = T_ja[j].R();
      P.col(3) = T_ja[j].p;
      const Eigen::Vector2d& x = trail.observers[j]->obs.at(key);
      A.row(rows++) = x.x() * P.row(2) - P.row(0);
      A.row(rows++) = x.y() * P.row(2) - P.row(1);
    }
    if (rows < 4) return false;
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A.topRows(rows), Eigen::ComputeFullV);
    const Eigen::Vector4d X = svd.matrixV().col(3);
    if (std::abs(X(3)) < 1e-12) return false;
    p_a = X.head<3>() / X(3);
    if (!(p_a.z() > options_.min_depth_m && p_a.z() < options_.max_depth_m)) return false;
    bool all_good = true;
    for (size_t j = 0; j < n; ++j) {
      const Eigen::Vector3d pj = T_ja[j] * p_a;
      const double err_px = pj.z() > 0 ? (pj.head<2>() / pj.z() - trail.observers[j]->obs.at(key)).norm() * cam.fx
                                       : std::numeric_limits<double>::infinity();
      const bool good = err_px <= options_.triangulation_threshold_px;
      if (!good && j == 0) return false;
      if (!good && use[j]) all_good = false;
      use[j] = good;
    }
    if (all_good) break;
    if (pass == 1) return false;
  }
  for (size_t j = 0; j < n; ++j) {
    if (use[j] && (T_ja[j] * p_a).z() < options_.min_depth_m) return false;
  }
  setLandmark(trail, p_a);
  return true;
}

std::vector<SlidingWindow::Trail*> SlidingWindow::selectTrails() {
  std::vector<Trail*> candidates;
  for (auto& [key, t] : trails_) {
    if (static_cast<int>(t.observers.size()) < options_.min_feature_keyframes) continue;
    if (!t.has_depth && !triangulate(t)) continue;
    candidates.push_back(&t);
  }
  // Longest trails first (most constraints), ties by camera and id: deterministic.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Trail* a, const Trail* b) { return a->observers.size() > b->observers.size(); });
  if (static_cast<int>(candidates.size()) > options_.max_features) candidates.resize(options_.max_features);
  return candidates;
}

Status SlidingWindow::buildProblem(Problem& p, const std::vector<Trail*>& trails, bool gauge_prior,
                                  WindowSolver* native) {
  const Eigen::Vector3d g_w(0, 0, -imu_options_.gravity_magnitude);
  const int num_kf = static_cast<int>(keyframes_.size());
  auto windowIndex = [this](const Keyframe* kf) {
    for (size_t k = 0; k < keyframes_.size(); ++k) {
      if (keyframes_[k].get() == kf) return static_cast<int>(k);
    }
    return -1;
  };
  auto address = [this](const KeyframeBlock& b) {
    Keyframe& kf = *keyframes_[static_cast<size_t>(b.keyframe)];
    return b.pose ? kf.pose : kf.sb;
  };
  // A residual on keyframe blocks: into the native solver (p keeps the cost function) or Ceres.
  auto addState = [&](std::unique_ptr<ceres::CostFunction> cost, const std::vector<KeyframeBlock>& blocks) {
    if (native != nullptr) {
      const Status s = native->addStateResidual(cost.get(), nullptr, blocks);
      p.owned.push_back(std::move(cost));
      return s;
    }
    std::vector<double*> ptrs;
    for (const auto& b : blocks) ptrs.push_back(address(b));
    p.state_residuals.push_back(p.problem->AddResidualBlock(cost.release(), nullptr, ptrs));
    return Status::Ok();
  };
  if (native != nullptr) {
    native->reset(num_kf, anchored_bearing_ ? 3 : 1);
    for (int k = 0; k < num_kf; ++k) {
      std::copy_n(keyframes_[k]->pose, 7, native->pose(k));
      std::copy_n(keyframes_[k]->sb, 9, native->speedBias(k));
    }
  } else {
    for (auto& kf : keyframes_) {
      p.problem->AddParameterBlock(kf->pose, 7, &p.pose_manifold);
      p.problem->AddParameterBlock(kf->sb, 9);
    }
  }
  for (int k = 1; k < num_kf; ++k) {
    Keyframe& kj = *keyframes_[k];
    Keyframe& ki = *keyframes_[k - 1];
    if (!kj.imu_from_prev || kj.imu_from_prev->deltaT() > options_.max_imu_factor_dt_s) continue;
    kj.imu_from_prev->repropagateIfNeeded(Eigen::Map<const Eigen::Vector3d>(ki.sb + 3),
                                          Eigen::Map<const Eigen::Vector3d>(ki.sb + 6));
    auto factor = ImuFactor::create(*kj.imu_from_prev, g_w);
    if (!factor.ok()) continue;
    if (Status s = addState(withFirstEstimates(std::move(*factor), {ki.pose, ki.sb, kj.pose, kj.sb}),
                            {{k - 1, true}, {k - 1, false}, {k, true}, {k, false}});
        !s.ok()) {
      return s;
    }
  }
  p.reprojection_loss.reset(makeReprojectionLoss(options_.cauchy_scale));
  p.depth_values.clear();
  p.depth_values.reserve(3 * trails.size());  // no reallocation below: the block addresses stay valid
  for (Trail* t : trails) {
    const TrailKey key(t->cam_id, t->id);
    const CameraCalibration& cam = cameras_[t->cam_id];
    const Eigen::Matrix2d sqrt_info = normalizedPlaneSqrtInfo(options_.pixel_noise_px, cam.fx, cam.fy);
    Keyframe* anchor = t->observers.front();
    const Eigen::Vector2d& h = anchor->obs.at(key);
    double* lm = p.depth_values.data() + p.depth_values.size();
    p.depth_values.insert(p.depth_values.end(), t->lm, t->lm + 3);
    p.depth_trails.push_back(t);
    const int anchor_index = windowIndex(anchor);
    // Inverse-depth model (3.136): only ρ is a parameter; anchored bearing: all of λ, with the
    // anchor observation as a residual of its own.
    double* block = anchored_bearing_ ? lm : lm + 2;
    int landmark_index = -1;
    if (native != nullptr) {
      landmark_index = native->addLandmark(block);
      if (anchored_bearing_) {
        auto anchor_obs = std::make_unique<AnchorObservationFactor>(h, sqrt_info);
        if (Status s = native->addLandmarkOnlyResidual(anchor_obs.get(), p.reprojection_loss.get(), landmark_index);
            !s.ok()) {
          return s;
        }
        p.owned.push_back(std::move(anchor_obs));
      }
    } else {
      p.problem->AddParameterBlock(block, anchored_bearing_ ? 3 : 1);
      p.depth_blocks.push_back(block);
      p.depth_residuals.emplace_back();
      if (anchored_bearing_) {
        const ceres::ResidualBlockId id =
            p.problem->AddResidualBlock(new AnchorObservationFactor(h, sqrt_info), p.reprojection_loss.get(), block);
        p.depth_residuals.back().push_back({id, anchor_index, -1});
      }
    }
    for (size_t j = 1; j < t->observers.size(); ++j) {
      const Eigen::Vector2d& z_j = t->observers[j]->obs.at(key);
      std::unique_ptr<ceres::CostFunction> factor;
      if (anchored_bearing_) {
        factor = std::make_unique<AnchoredReprojectionFactor>(z_j, cam.T_bc, cam.T_bc, sqrt_info);
      } else {
        factor = std::make_unique<ReprojectionFactor>(h, z_j, cam.T_bc, cam.T_bc, sqrt_info);
      }
      auto cost = withFirstEstimates(std::move(factor), {anchor->pose, t->observers[j]->pose, nullptr});
      const int observer_index = windowIndex(t->observers[j]);
      if (native != nullptr) {
        if (Status s = native->addLandmarkResidual(cost.get(), p.reprojection_loss.get(), anchor_index,
                                                   observer_index, landmark_index);
            !s.ok()) {
          return s;
        }
        p.owned.push_back(std::move(cost));
      } else {
        const ceres::ResidualBlockId id = p.problem->AddResidualBlock(cost.release(), p.reprojection_loss.get(),
                                                                      anchor->pose, t->observers[j]->pose, block);
        p.depth_residuals.back().push_back({id, anchor_index, observer_index});
      }
      ++p.num_reprojection;
    }
  }
  for (const auto& prior : priors_) {
    if (native != nullptr) {
      std::vector<KeyframeBlock> blocks;
      for (const auto& b : prior->blocks) {
        KeyframeBlock kb{-1, true};
        for (int k = 0; k < num_kf; ++k) {
          if (b.address == keyframes_[k]->pose) kb = {k, true};
          if (b.address == keyframes_[k]->sb) kb = {k, false};
        }
        if (kb.keyframe < 0) return Status::Error("SlidingWindow: a marginalization prior holds a block outside the window");
        blocks.push_back(kb);
      }
      if (Status s = native->addPrior(prior, blocks); !s.ok()) return s;
      continue;
    }
    std::vector<double*> blocks;
    for (const auto& b : prior->blocks) blocks.push_back(const_cast<double*>(b.address));
    p.state_residuals.push_back(p.problem->AddResidualBlock(new MarginalizationFactor(prior), nullptr, blocks));
  }
  if (priors_.empty() && gauge_prior) {
    // Gauge prior on the first window pose at its value before this optimization (4.2.3).
    gauge_pose_ = keyframes_.front()->T_wb();
    if (Status s = addState(std::make_unique<GaugePriorFactor>(*gauge_pose_, options_.gauge), {{0, true}}); !s.ok()) {
      return s;
    }
    if (options_.bias_prior.enabled()) {
      if (Status s = addState(std::make_unique<BiasPriorFactor>(bias_prior_acc_, bias_prior_gyro_, options_.bias_prior),
                              {{0, false}});
          !s.ok()) {
        return s;
      }
    }
  }
  return Status::Ok();
}

Status SlidingWindow::solveCeres(const std::vector<Trail*>& trails, WindowSolveSummary& out) {
  Problem p(true);
  if (Status s = buildProblem(p, trails, true, nullptr); !s.ok()) return s;
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_SCHUR;
  so.trust_region_strategy_type = options_.trust_region == "lm" ? ceres::LEVENBERG_MARQUARDT : ceres::DOGLEG;
  so.max_num_iterations = options_.max_iterations;
  so.function_tolerance = options_.function_tolerance;
  so.parameter_tolerance = options_.parameter_tolerance;
  if (options_.max_solver_time_s > 0) so.max_solver_time_in_seconds = options_.max_solver_time_s;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  // Schur elimination order: the inverse depths (group 0, contiguous, so in trail order), then
  // each keyframe block in its own group in window order — never address order (deterministic).
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double* d : p.depth_blocks) ordering->AddElementToGroup(d, 0);
  int group = 1;
  for (auto& kf : keyframes_) {
    ordering->AddElementToGroup(kf->pose, group++);
    ordering->AddElementToGroup(kf->sb, group++);
  }
  so.linear_solver_ordering = ordering;
  ceres::Solver::Summary summary;
  ceres::Solve(so, p.problem.get(), &summary);
  if (!summary.IsSolutionUsable()) return Status::Error("SlidingWindow: solver failed: " + summary.message);
  for (size_t i = 0; i < p.depth_trails.size(); ++i) {
    std::copy(p.depth_values.begin() + 3 * i, p.depth_values.begin() + 3 * i + 3, p.depth_trails[i]->lm);
  }

  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.num_features = static_cast<int>(trails.size());
  out.num_reprojection = p.num_reprojection;
  out.solve_time_s = summary.total_time_in_seconds;

  // Latest-state covariance (4.1) from the final Jacobian — before any trail is removed:
  // the Schur complement of the inverse depths, then the newest keyframe's 15 states last.
  const auto t_cov = std::chrono::steady_clock::now();
  if (auto S = reducedStateInformation(p); S.ok()) {
    auto cov = blockCovariance(*S, static_cast<int>(S->cols()) - 15, 15);
    if (cov.ok()) {
      last_hessian_latest_cov_ = *cov;
      has_latest_cov_ = true;
    }
  }
  out.covariance_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_cov).count();
  return Status::Ok();
}

Status SlidingWindow::solveNative(const std::vector<Trail*>& trails, WindowSolveSummary& out) {
  if (!native_) native_ = std::make_unique<WindowSolver>();
  WindowSolver& solver = *native_;
  Problem p(false);
  if (Status s = buildProblem(p, trails, true, &solver); !s.ok()) return s;
  WindowSolverOptions so;
  so.dogleg = options_.trust_region != "lm";
  so.max_iterations = options_.max_iterations;
  so.function_tolerance = options_.function_tolerance;
  so.parameter_tolerance = options_.parameter_tolerance;
  so.max_time_s = options_.max_solver_time_s;
  auto summary = solver.solve(so);
  if (!summary.ok()) return Status::Error("SlidingWindow: solver failed: " + summary.status().message());
  for (size_t k = 0; k < keyframes_.size(); ++k) {
    std::copy_n(solver.pose(static_cast<int>(k)), 7, keyframes_[k]->pose);
    std::copy_n(solver.speedBias(static_cast<int>(k)), 9, keyframes_[k]->sb);
  }
  for (size_t i = 0; i < p.depth_trails.size(); ++i) {
    const double* l = solver.landmark(static_cast<int>(i));
    if (anchored_bearing_) {
      std::copy_n(l, 3, p.depth_trails[i]->lm);
    } else {
      p.depth_trails[i]->lm[2] = l[0];
    }
  }
  out.iterations = summary->iterations;
  out.initial_cost = summary->initial_cost;
  out.final_cost = summary->final_cost;
  out.num_features = static_cast<int>(trails.size());
  out.num_reprojection = p.num_reprojection;
  // Latest-state covariance (4.1): the final linearization's reduced system (landmarks
  // eliminated, undamped), the newest keyframe's 15 states last.
  const auto t_cov = std::chrono::steady_clock::now();
  Eigen::Matrix<double, 15, 15> cov;
  if (solver.latestCovariance(options_.marginalization.eigenvalue_threshold, cov).ok()) {
    last_hessian_latest_cov_ = cov;
    has_latest_cov_ = true;
  }
  out.covariance_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_cov).count();
  return Status::Ok();
}

Result<WindowSolveSummary> SlidingWindow::optimize() {
  if (keyframes_.size() < 2) return Status::Error("SlidingWindow::optimize: fewer than 2 keyframes");
  const std::vector<Trail*> trails = selectTrails();
  WindowSolveSummary out;
  has_latest_cov_ = false;
  const Status solved = options_.solver == "ceres" ? solveCeres(trails, out) : solveNative(trails, out);
  if (!solved.ok()) return solved;
  // Reprojection RMS [px] without the robust loss; trails whose depth left the valid range lose
  // it; observations far off their trail are removed (the Cauchy loss bounds their influence on
  // this solve, removal keeps them out of triangulation, marginalization and later solves).
  double sq = 0.0;
  int kept_residuals = 0;
  std::vector<TrailKey> rejected_trails;
  for (Trail* t : trails) {
    const double d = 1.0 / t->invDepth();
    if (!(t->invDepth() > 0) || d < options_.min_depth_m || d > options_.max_depth_m) {
      t->has_depth = false;
      continue;
    }
    const TrailKey key(t->cam_id, t->id);
    const CameraCalibration& cam = cameras_[t->cam_id];
    const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(options_.pixel_noise_px, cam.fx, cam.fy);
    Keyframe* anchor = t->observers.front();
    const double anchor_err_px =
        (Eigen::Vector2d(t->lm[0], t->lm[1]) - anchor->obs.at(key)).cwiseProduct(Eigen::Vector2d(cam.fx, cam.fy)).norm();
    if (anchor_err_px > options_.outlier_threshold_px) {
      ++out.num_outliers;
      rejected_trails.push_back(key);  // the anchor observation disagrees with the trail's landmark
      continue;
    }
    std::vector<Keyframe*> bad;
    for (size_t j = 1; j < t->observers.size(); ++j) {
      // [x, y] equals the anchor observation in the inverse-depth model: one factor serves both.
      AnchoredReprojectionFactor g(t->observers[j]->obs.at(key), cam.T_bc, cam.T_bc, S);
      const double* params[3] = {anchor->pose, t->observers[j]->pose, t->lm};
      Eigen::Vector2d r;
      g.Evaluate(params, r.data(), nullptr);
      const double err_px = options_.pixel_noise_px * r.norm();
      if (err_px > options_.outlier_threshold_px) {
        bad.push_back(t->observers[j]);
      } else {
        sq += r.squaredNorm();
        ++kept_residuals;
      }
    }
    if (bad.empty()) continue;
    ++out.num_outliers;
    if (2 * bad.size() >= t->observers.size() - 1) {
      rejected_trails.push_back(key);  // most observations disagree with the anchor: the anchor is suspect
      continue;
    }
    for (Keyframe* kf : bad) {
      kf->obs.erase(key);
      t->observers.erase(std::find(t->observers.begin(), t->observers.end(), kf));
    }
  }
  for (const TrailKey& key : rejected_trails) {
    for (Keyframe* kf : trails_.at(key).observers) kf->obs.erase(key);
    trails_.erase(key);
  }
  out.reprojection_rms_px =
      kept_residuals > 0 ? options_.pixel_noise_px * std::sqrt(sq / (2.0 * kept_residuals)) : 0.0;

  return out;
}

Result<Eigen::MatrixXd> SlidingWindow::hessian(Problem& p) const {
  if (!p.problem) return Status::Error("SlidingWindow::hessian: no Ceres problem");
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = p.depth_blocks;
  for (const auto& kf : keyframes_) {
    eo.parameter_blocks.push_back(kf->pose);
    eo.parameter_blocks.push_back(kf->sb);
  }
  ceres::CRSMatrix crs;
  if (!p.problem->Evaluate(eo, nullptr, nullptr, nullptr, &crs)) {
    return Status::Error("SlidingWindow: Jacobian evaluation failed");
  }
  // H = JᵀJ from the sparse Jacobian (dense would cost O(rows · cols²)).
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(crs.values.size());
  for (int r = 0; r < crs.num_rows; ++r) {
    for (int i = crs.rows[r]; i < crs.rows[r + 1]; ++i) triplets.emplace_back(r, crs.cols[i], crs.values[i]);
  }
  Eigen::SparseMatrix<double> J(crs.num_rows, crs.num_cols);
  J.setFromTriplets(triplets.begin(), triplets.end());
  return Eigen::MatrixXd(Eigen::SparseMatrix<double>(J.transpose() * J));
}

std::unique_ptr<ceres::CostFunction> SlidingWindow::withFirstEstimates(std::unique_ptr<ceres::CostFunction> cost,
                                                                       const std::vector<const double*>& blocks) const {
  if (!options_.first_estimate_jacobians || priors_.empty()) return cost;
  std::vector<const double*> first(blocks.size(), nullptr);
  bool any = false;
  for (size_t i = 0; i < blocks.size(); ++i) {
    for (const auto& prior : priors_) {
      for (size_t b = 0; b < prior->blocks.size() && blocks[i] != nullptr; ++b) {
        if (prior->blocks[b].address == blocks[i]) {
          first[i] = prior->x0[b].data();
          any = true;
        }
      }
    }
  }
  if (!any) return cost;
  return std::make_unique<FirstEstimateCostFunction>(std::move(cost), std::move(first));
}

Result<Eigen::MatrixXd> SlidingWindow::reducedStateInformation(Problem& p) const {
  // Information of the keyframe states with the landmarks eliminated (3.188 with m = the
  // landmarks), built from the residual blocks' tangent Jacobians (robust loss applied as in the
  // solver): each landmark touches only the poses that observe it, so its elimination is a
  // low-rank update of those poses' blocks — O(Σ observers²) instead of forming and reducing the
  // full sparse JᵀJ (bench: the full path was ~40 % of one window optimization).
  const ceres::Problem& problem = *p.problem;
  const int num_kf = static_cast<int>(keyframes_.size());
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(15 * num_kf, 15 * num_kf);
  auto offsetOf = [this](const double* block) {
    for (size_t k = 0; k < keyframes_.size(); ++k) {
      if (block == keyframes_[k]->pose) return static_cast<int>(15 * k);
      if (block == keyframes_[k]->sb) return static_cast<int>(15 * k + 6);
    }
    return -1;
  };
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  std::vector<double*> blocks;
  std::vector<RowMatrix> J;
  std::vector<double*> jac;
  std::vector<int> offsets;
  double cost = 0.0;
  for (ceres::ResidualBlockId id : p.state_residuals) {
    problem.GetParameterBlocksForResidualBlock(id, &blocks);
    const int rows = problem.GetCostFunctionForResidualBlock(id)->num_residuals();
    J.resize(blocks.size());
    jac.resize(blocks.size());
    offsets.resize(blocks.size());
    for (size_t k = 0; k < blocks.size(); ++k) {
      offsets[k] = offsetOf(blocks[k]);
      if (offsets[k] < 0) return Status::Error("SlidingWindow: a state residual uses a block outside the window");
      J[k].resize(rows, problem.ParameterBlockTangentSize(blocks[k]));
      jac[k] = J[k].data();
    }
    if (!problem.EvaluateResidualBlock(id, true, &cost, nullptr, jac.data())) {
      return Status::Error("SlidingWindow: residual evaluation failed (covariance)");
    }
    for (size_t a = 0; a < blocks.size(); ++a) {
      for (size_t c = 0; c < blocks.size(); ++c) {
        S.block(offsets[a], offsets[c], J[a].cols(), J[c].cols()).noalias() += J[a].transpose() * J[c];
      }
    }
  }
  // Landmarks: 1-D (inverse depth) or 3-D (anchored bearing). Each touches only the poses that
  // observe it, so its elimination is a rank-ld update of those poses' blocks (3.188).
  using LandmarkJacobian = Eigen::Matrix<double, 2, Eigen::Dynamic, Eigen::RowMajor, 2, 3>;
  using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 3, 3>;
  using PoseLandmarkBlock = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, 3>;
  Eigen::Matrix<double, 2, 6, Eigen::RowMajor> Ja, Jo;
  LandmarkJacobian Jl;
  double* jac3[3] = {Ja.data(), Jo.data(), nullptr};
  std::vector<PoseLandmarkBlock> u(num_kf);  // H_pose,landmark of the current landmark
  std::vector<int> touched;
  const double eps = options_.marginalization.eigenvalue_threshold;
  for (size_t i = 0; i < p.depth_residuals.size(); ++i) {
    const int ld = problem.ParameterBlockTangentSize(p.depth_blocks[i]);
    Jl.resize(2, ld);
    SmallMatrix H_ll = SmallMatrix::Zero(ld, ld);
    touched.clear();
    auto touch = [&](int k) {
      if (std::find(touched.begin(), touched.end(), k) == touched.end()) {
        touched.push_back(k);
        u[k].setZero(6, ld);
      }
    };
    for (const auto& r : p.depth_residuals[i]) {
      if (r.observer < 0) {  // anchor residual: landmark only
        double* jl[1] = {Jl.data()};
        if (!problem.EvaluateResidualBlock(r.id, true, &cost, nullptr, jl)) {
          return Status::Error("SlidingWindow: residual evaluation failed (covariance)");
        }
        H_ll.noalias() += Jl.transpose() * Jl;
        continue;
      }
      jac3[2] = Jl.data();
      if (!problem.EvaluateResidualBlock(r.id, true, &cost, nullptr, jac3)) {
        return Status::Error("SlidingWindow: residual evaluation failed (covariance)");
      }
      const int a = 15 * r.anchor, o = 15 * r.observer;
      S.block<6, 6>(a, a).noalias() += Ja.transpose() * Ja;
      S.block<6, 6>(o, o).noalias() += Jo.transpose() * Jo;
      S.block<6, 6>(a, o).noalias() += Ja.transpose() * Jo;
      S.block<6, 6>(o, a).noalias() += Jo.transpose() * Ja;
      touch(r.anchor);
      touch(r.observer);
      H_ll.noalias() += Jl.transpose() * Jl;
      u[r.anchor].noalias() += Ja.transpose() * Jl;
      u[r.observer].noalias() += Jo.transpose() * Jl;
    }
    // Pseudo-inverse of H_ll, eigenvalues <= ε treated as zero as in schurComplement (an
    // unconstrained landmark direction contributes nothing).
    const Eigen::SelfAdjointEigenSolver<SmallMatrix> es(H_ll);
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 3, 1> inv_ev(ld);
    bool any = false;
    for (int e = 0; e < ld; ++e) {
      const double ev = es.eigenvalues()(e);
      inv_ev(e) = ev > eps ? 1.0 / ev : 0.0;
      any = any || ev > eps;
    }
    if (!any) continue;
    const SmallMatrix H_ll_inv = es.eigenvectors() * inv_ev.asDiagonal() * es.eigenvectors().transpose();
    for (int a : touched) {
      const PoseLandmarkBlock uH = u[a] * H_ll_inv;
      for (int c : touched) S.block<6, 6>(15 * a, 15 * c).noalias() -= uH * u[c].transpose();
    }
  }
  return S;
}

Result<WindowInformation> SlidingWindow::information(bool with_gauge_prior) {
  Problem p(true);
  if (Status s = buildProblem(p, selectTrails(), with_gauge_prior, nullptr); !s.ok()) return s;
  auto H = hessian(p);
  if (!H.ok()) return H.status();
  WindowInformation out;
  out.H = std::move(*H);
  out.num_depths = 0;
  for (const double* block : p.depth_blocks) out.num_depths += p.problem->ParameterBlockTangentSize(block);
  return out;
}

Result<Eigen::MatrixXd> SlidingWindow::latestCovariance() const {
  if (!has_latest_cov_) return Status::Error("SlidingWindow: no covariance (not optimized, or singular Hessian)");
  return last_hessian_latest_cov_;
}

double SlidingWindow::parallaxPx(const Keyframe& a, const Keyframe& b) const {
  double sum = 0.0;
  int n = 0;
  for (const auto& [key, xa] : a.obs) {
    auto it = b.obs.find(key);
    if (it == b.obs.end()) continue;
    sum += (xa - it->second).norm() * cameras_[key.first].fx;
    ++n;
  }
  return n > 0 ? sum / n : 0.0;
}

void SlidingWindow::reanchor(Trail& trail, const Keyframe* leaving) {
  const TrailKey key(trail.cam_id, trail.id);
  const bool was_anchor = !trail.observers.empty() && trail.observers.front() == leaving;
  std::optional<Eigen::Vector3d> p_w;
  if (was_anchor && trail.has_depth) p_w = leaving->T_wb() * cameras_[trail.cam_id].T_bc * trail.anchorPoint();
  trail.observers.erase(std::remove(trail.observers.begin(), trail.observers.end(), leaving), trail.observers.end());
  if (!was_anchor || trail.observers.empty()) return;
  trail.has_depth = false;
  if (p_w) {
    const Pose T_cw = (trail.observers.front()->T_wb() * cameras_[trail.cam_id].T_bc).inverse();
    const Eigen::Vector3d p_ci = T_cw * *p_w;
    if (p_ci.z() > options_.min_depth_m && p_ci.z() < options_.max_depth_m) setLandmark(trail, p_ci);
  }
}

Result<bool> SlidingWindow::marginalize() {
  if (static_cast<int>(keyframes_.size()) <= options_.window_size) return false;
  const size_t n = keyframes_.size();
  const bool oldest = parallaxPx(*keyframes_[n - 2], *keyframes_[n - 1]) >= options_.keyframe_parallax_px;
  const Status s = oldest ? marginalizeOldest() : dropSecondNewest();
  if (!s.ok()) return s;
  return oldest;
}

Status SlidingWindow::marginalizeOldest() {
  Keyframe* k0 = keyframes_.front().get();
  std::vector<TrailKey> marginalized_trails;
  if (options_.use_marginalization) {
    MarginalizationBuilder builder;
    const auto pose_info = [](double* a) { return makeBlockInfo(a, BlockManifold::kPose); };
    const auto vec_info = [](double* a, int n) { return makeBlockInfo(a, BlockManifold::kEuclidean, n); };
    builder.addParameterBlock(pose_info(k0->pose));
    builder.addParameterBlock(vec_info(k0->sb, 9));
    std::vector<const double*> marginalized = {k0->pose, k0->sb};
    std::vector<std::shared_ptr<const MarginalizationPrior>> untouched;
    for (const auto& prior : priors_) {
      bool touches = false;
      for (const auto& b : prior->blocks) touches = touches || b.address == k0->pose || b.address == k0->sb;
      if (!touches) {
        untouched.push_back(prior);
        continue;
      }
      for (const auto& b : prior->blocks) builder.addParameterBlock(b);
      if (Status s = builder.addPrior(*prior); !s.ok()) return s;
    }
    if (priors_.empty() && gauge_pose_) {
      // The first marginalization carries the gauge prior into the marginalization prior
      // (4.2.3, footnote 2): afterwards the prior alone fixes position and yaw.
      GaugePriorFactor gauge(*gauge_pose_, options_.gauge);
      if (Status s = builder.addResidualBlock(&gauge, nullptr, {k0->pose}); !s.ok()) return s;
      if (options_.bias_prior.enabled()) {
        BiasPriorFactor bias(bias_prior_acc_, bias_prior_gyro_, options_.bias_prior);
        if (Status s = builder.addResidualBlock(&bias, nullptr, {k0->sb}); !s.ok()) return s;
      }
    }
    const Eigen::Vector3d g_w(0, 0, -imu_options_.gravity_magnitude);
    Keyframe* k1 = keyframes_[1].get();
    if (k1->imu_from_prev && k1->imu_from_prev->deltaT() <= options_.max_imu_factor_dt_s) {
      auto factor = ImuFactor::create(*k1->imu_from_prev, g_w);
      if (factor.ok()) {
        builder.addParameterBlock(pose_info(k1->pose));
        builder.addParameterBlock(vec_info(k1->sb, 9));
        const auto cost = withFirstEstimates(std::move(*factor), {k0->pose, k0->sb, k1->pose, k1->sb});
        if (Status s = builder.addResidualBlock(cost.get(), nullptr, {k0->pose, k0->sb, k1->pose, k1->sb});
            !s.ok()) {
          return s;
        }
      }
    }
    std::unique_ptr<ceres::LossFunction> loss(makeReprojectionLoss(options_.cauchy_scale));
    for (auto& [key, t] : trails_) {
      if (t.observers.size() < 2 || t.observers.front() != k0 || !t.has_depth) continue;
      const CameraCalibration& cam = cameras_[t.cam_id];
      const Eigen::Matrix2d S = normalizedPlaneSqrtInfo(options_.pixel_noise_px, cam.fx, cam.fy);
      const Eigen::Vector2d& h = k0->obs.at(key);
      double* block = anchored_bearing_ ? t.lm : t.lm + 2;
      builder.addParameterBlock(vec_info(block, anchored_bearing_ ? 3 : 1));
      marginalized.push_back(block);
      marginalized_trails.push_back(key);
      if (anchored_bearing_) {
        const AnchorObservationFactor f(h, S);
        if (Status s = builder.addResidualBlock(&f, loss.get(), {block}); !s.ok()) return s;
      }
      for (size_t j = 1; j < t.observers.size(); ++j) {
        builder.addParameterBlock(pose_info(t.observers[j]->pose));
        const Eigen::Vector2d& z_j = t.observers[j]->obs.at(key);
        std::unique_ptr<ceres::CostFunction> factor;
        if (anchored_bearing_) {
          factor = std::make_unique<AnchoredReprojectionFactor>(z_j, cam.T_bc, cam.T_bc, S);
        } else {
          factor = std::make_unique<ReprojectionFactor>(h, z_j, cam.T_bc, cam.T_bc, S);
        }
        const auto f = withFirstEstimates(std::move(factor), {k0->pose, t.observers[j]->pose, nullptr});
        if (Status s = builder.addResidualBlock(f.get(), loss.get(), {k0->pose, t.observers[j]->pose, block});
            !s.ok()) {
          return s;
        }
      }
    }
    auto prior = builder.marginalize(marginalized, options_.marginalization);
    if (!prior.ok()) return prior.status();
    untouched.push_back(std::make_shared<const MarginalizationPrior>(std::move(*prior)));
    priors_ = std::move(untouched);
  }
  if (!options_.reuse_marginalized_observations) {
    // Every observation of these trails is now inside the prior: using any of them again would
    // count it twice. The feature may continue as a new trail from the next keyframe on.
    for (const TrailKey& key : marginalized_trails) {
      for (Keyframe* kf : trails_.at(key).observers) kf->obs.erase(key);
      trails_.erase(key);
    }
  }
  for (auto it = trails_.begin(); it != trails_.end();) {
    reanchor(it->second, k0);
    it = it->second.observers.empty() ? trails_.erase(it) : std::next(it);
  }
  keyframes_.pop_front();
  keyframes_.front()->imu_from_prev.reset();
  return Status::Ok();
}

Status SlidingWindow::dropSecondNewest() {
  const size_t n = keyframes_.size();
  Keyframe* drop = keyframes_[n - 2].get();
  Keyframe* newest = keyframes_[n - 1].get();
  // Marginalize the dropped keyframe's blocks out of any prior that holds them.
  for (auto& prior : priors_) {
    bool touches = false;
    for (const auto& b : prior->blocks) touches = touches || b.address == drop->pose || b.address == drop->sb;
    if (!touches) continue;
    MarginalizationBuilder builder;
    std::vector<const double*> marginalized;
    for (const auto& b : prior->blocks) {
      builder.addParameterBlock(b);
      if (b.address == drop->pose || b.address == drop->sb) marginalized.push_back(b.address);
    }
    if (Status s = builder.addPrior(*prior); !s.ok()) return s;
    auto reduced = builder.marginalize(marginalized, options_.marginalization);
    if (!reduced.ok()) return reduced.status();
    prior = std::make_shared<const MarginalizationPrior>(std::move(*reduced));
  }
  // Merge the preintegrations on either side of the dropped keyframe (same raw samples).
  if (drop->imu_from_prev && newest->imu_from_prev) {
    const Preintegrator& a = *drop->imu_from_prev;
    Preintegrator merged(imu_options_, a.linearizationAccBias(), a.linearizationGyroBias());
    merged.start(a.samples().front());
    for (size_t i = 1; i < a.samples().size(); ++i) {
      if (Status s = merged.addSample(a.samples()[i]); !s.ok()) return s;
    }
    for (const ImuSample& s : newest->imu_from_prev->samples()) {
      if (Status st = merged.addSample(s); !st.ok()) return st;
    }
    newest->imu_from_prev = std::move(merged);
  } else {
    newest->imu_from_prev.reset();
  }
  for (auto it = trails_.begin(); it != trails_.end();) {
    reanchor(it->second, drop);
    it = it->second.observers.empty() ? trails_.erase(it) : std::next(it);
  }
  keyframes_.erase(keyframes_.begin() + static_cast<long>(n - 2));
  return Status::Ok();
}

}  // namespace msvio
