#pragma once
// Runs the sliding window keyframe by keyframe with an oracle front-end (known data association,
// noisy observations) and scores it against ground truth: RMSE ATE after 4-DOF alignment
// (H.3.2, H.13-H.14) and the average NEES of the published latest-state covariance.
//
// NEES blocks (the covariance is over the right perturbation [δp, δθ, δv, δb_a, δb_ω], 4.1):
//   position + yaw (4-DOF): [e_p; φ_z] with φ = Log(R_gt R_est^T) the world-frame rotation error,
//     whose covariance is R_est Σ_θ R_est^T;
//   tilt (2-DOF): φ_xy; velocity (3-DOF): e_v = v_gt − v_est.
// The first `nees_skip` keyframes after the initial window are left out (the gauge prior still
// dominates there).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "msvio/backend/sliding_window.h"
#include "msvio/core/so3.h"
#include "msvio/eval/alignment.h"

namespace msvio::test {

struct OracleKeyframe {
  NavState truth;
  std::vector<WindowObservation> obs;
  std::vector<Eigen::Vector2d> exact_xn;  ///< noise-free obs[i].xn (diagnostics; may be empty)
};

struct OracleInput {
  std::vector<CameraCalibration> cameras;
  ImuOptions imu;
  std::vector<ImuSample> samples;       ///< covering all keyframes
  std::vector<OracleKeyframe> keyframes;  ///< at the keyframe rate, in time order
};

/// Realistic initial errors of the first window (after a visual-inertial initialization).
struct InitialErrors {
  double position_m = 0.02;
  double velocity_mps = 0.02;
  double rotation_rad = 0.005;
  double acc_bias = 0.03;    ///< [m/s²]
  double gyro_bias = 0.002;  ///< [rad/s]
};

struct OracleRun {
  double ate_rmse_m = 0.0;
  double max_err_m = 0.0;
  double rot_rmse_deg = 0.0;
  double nees_pos = 0.0;      ///< 3-DOF, expected 3
  double nees_pos_yaw = 0.0;  ///< 4-DOF, expected 4
  double nees_tilt = 0.0;     ///< 2-DOF, expected 2
  double nees_vel = 0.0;      ///< 3-DOF, expected 3
  int keyframes = 0;
  int oldest_marginalizations = 0;
  int failed_steps = 0;
  int long_imu_skipped = 0;     ///< Σ WindowSolveSummary::num_long_imu_skipped
  int covariance_failures = 0;  ///< keyframes without a latest-state covariance
  std::vector<Eigen::Vector3d> p_est, p_gt;  ///< latest position after every keyframe
};

/// Called after every keyframe's optimization with the keyframe's index into OracleInput::keyframes.
using OracleObserver = std::function<void(const SlidingWindow& window, size_t k)>;

inline OracleRun runOracleWindow(const OracleInput& in, const SlidingWindowOptions& wo, uint32_t seed,
                                 const InitialErrors& err = {}, int nees_skip = 20,
                                 const OracleObserver& observer = nullptr) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  auto randn3 = [&] { return Eigen::Vector3d(n01(rng), n01(rng), n01(rng)); };
  SlidingWindow window(wo, in.imu, in.cameras);
  OracleRun out;
  const int n0 = wo.window_size + 1;
  if (static_cast<int>(in.keyframes.size()) < n0 + 1) {
    ADD_FAILURE() << "oracle input has too few keyframes";
    return out;
  }
  std::vector<NavState> states;
  std::vector<std::vector<WindowObservation>> obs;
  std::vector<Preintegrator> pre;
  // Diagnosis (MSVIO_TEST_EXACT_ANCHORS): observations that will anchor a new trail are given
  // without noise, which the inverse-depth model (3.131) assumes of its anchors.
  const bool exact_anchors = std::getenv("MSVIO_TEST_EXACT_ANCHORS") != nullptr;
  std::set<int64_t> initial_ids;
  auto observationsOf = [&](size_t k, bool initial) {
    std::vector<WindowObservation> o = in.keyframes[k].obs;
    if (!exact_anchors || in.keyframes[k].exact_xn.size() != o.size()) return o;
    for (size_t i = 0; i < o.size(); ++i) {
      const bool anchors = initial ? initial_ids.insert(o[i].feature_id).second
                                   : !window.hasTrail(o[i].cam_id, o[i].feature_id);
      if (anchors) o[i].xn = in.keyframes[k].exact_xn[i];
    }
    return o;
  };
  const Eigen::Vector3d b_a0 = in.keyframes.front().truth.b_a + err.acc_bias * randn3();
  const Eigen::Vector3d b_w0 = in.keyframes.front().truth.b_w + err.gyro_bias * randn3();
  // The pose that carries the gauge (GaugePriorOptions::keyframe) is exact, so the estimator's
  // frame is the truth's.
  const int gauge_k = wo.gauge.keyframe == GaugeKeyframe::kNewest ? n0 - 1 : 0;
  for (int k = 0; k < n0; ++k) {
    NavState x = in.keyframes[k].truth;
    if (k != gauge_k) {
      x.p += err.position_m * randn3();
      x.v += err.velocity_mps * randn3();
      x.q = (x.q * expQuat(err.rotation_rad * randn3())).normalized();
    }
    x.b_a = b_a0;
    x.b_w = b_w0;
    states.push_back(x);
    obs.push_back(observationsOf(k, true));
    if (k > 0) {
      auto p = Preintegrator::fromBuffer(in.imu, in.samples, in.keyframes[k - 1].truth.t_ns, x.t_ns, b_a0, b_w0);
      if (!p.ok()) {
        ADD_FAILURE() << p.status().message();
        return out;
      }
      pre.push_back(std::move(*p));
    }
  }
  if (Status s = window.initialize(states, obs, std::move(pre), {}); !s.ok()) {
    ADD_FAILURE() << s.message();
    return out;
  }
  std::vector<Eigen::Quaterniond> q_est, q_gt;
  double nees[4] = {0, 0, 0, 0};
  int nees_n = 0;
  const Eigen::Vector3d g(0, 0, -in.imu.gravity_magnitude);
  for (size_t k = n0 - 1; k < in.keyframes.size(); ++k) {
    if (k > static_cast<size_t>(n0 - 1)) {
      const NavState last = window.latest();
      auto p = Preintegrator::fromBuffer(in.imu, in.samples, last.t_ns, in.keyframes[k].truth.t_ns, last.b_a, last.b_w);
      if (!p.ok()) {
        ADD_FAILURE() << p.status().message();
        return out;
      }
      // Guess: the previous state propagated with the preintegrated deltas (3.34)-(3.36).
      NavState guess = last;
      const double dt = p->deltaT();
      guess.t_ns = in.keyframes[k].truth.t_ns;
      guess.p = last.p + last.v * dt + 0.5 * g * dt * dt + last.q * p->delta().alpha;
      guess.v = last.v + g * dt + last.q * p->delta().beta;
      guess.q = (last.q * p->delta().gamma).normalized();
      if (Status s = window.addKeyframe(guess, observationsOf(k, false), std::move(*p)); !s.ok()) {
        ADD_FAILURE() << s.message();
        return out;
      }
    }
    auto summary = window.optimize();
    if (!summary.ok()) ++out.failed_steps;
    if (summary.ok()) out.long_imu_skipped += summary->num_long_imu_skipped;
    if (observer) observer(window, k);
    const NavState est = window.latest();
    const NavState& gt = in.keyframes[k].truth;
    const Eigen::Vector3d e_p = gt.p - est.p;
    out.p_est.push_back(est.p);
    out.p_gt.push_back(gt.p);
    q_est.push_back(est.q);
    q_gt.push_back(gt.q);
    out.max_err_m = std::max(out.max_err_m, e_p.norm());
    auto cov = window.latestCovariance();
    if (!cov.ok()) ++out.covariance_failures;
    if (std::getenv("MSVIO_TEST_VERBOSE")) {
      std::printf("k %zu |e_p| %.4f |e_v| %.4f rot %.3f deg feats %d rms %.2f px sigma_p %.4f\n", k, e_p.norm(),
                  (gt.v - est.v).norm(), logQuat(Eigen::Quaterniond(gt.q.conjugate() * est.q)).norm() * 180 / M_PI,
                  summary.ok() ? summary->num_features : -1, summary.ok() ? summary->reprojection_rms_px : -1.0,
                  cov.ok() ? std::sqrt(cov->topLeftCorner<3, 3>().trace()) : -1.0);
      if (cov.ok()) std::printf("   sigma_th %.3f deg, sigma_v %.4f\n", std::sqrt(cov->block<3, 3>(3, 3).trace()) * 180 / M_PI, std::sqrt(cov->block<3, 3>(6, 6).trace()));
    }
    if (cov.ok() && static_cast<int>(k) >= n0 - 1 + nees_skip) {
      const Eigen::Matrix3d R = est.q.toRotationMatrix();
      const Eigen::Vector3d phi = logQuat(Eigen::Quaterniond(gt.q * est.q.conjugate()).normalized());
      const Eigen::Matrix3d S_phi = R * cov->block<3, 3>(3, 3) * R.transpose();
      Eigen::Matrix<double, 6, 6> J = Eigen::Matrix<double, 6, 6>::Zero();
      J.topLeftCorner<3, 3>().setIdentity();
      J.bottomRightCorner<3, 3>() = R;
      const Eigen::Matrix<double, 6, 6> S_pphi = J * cov->topLeftCorner<6, 6>() * J.transpose();
      Eigen::Vector4d e4;
      e4 << e_p, phi.z();
      Eigen::Matrix4d S4;
      S4.topLeftCorner<3, 3>() = S_pphi.topLeftCorner<3, 3>();
      S4.topRightCorner<3, 1>() = S_pphi.block<3, 1>(0, 5);
      S4.bottomLeftCorner<1, 3>() = S_pphi.block<1, 3>(5, 0);
      S4(3, 3) = S_pphi(5, 5);
      const Eigen::Vector3d e_v = gt.v - est.v;
      if (std::getenv("MSVIO_TEST_VERBOSE")) {
        std::printf("   nees pos %.2f pos+yaw %.2f vel %.2f | yaw err %.3f deg sigma %.3f deg\n",
                    e_p.dot(cov->topLeftCorner<3, 3>().ldlt().solve(e_p)), e4.dot(S4.ldlt().solve(e4)),
                    e_v.dot(cov->block<3, 3>(6, 6).ldlt().solve(e_v)), phi.z() * 180 / M_PI,
                    std::sqrt(S_pphi(5, 5)) * 180 / M_PI);
        const Eigen::Vector3d e_bw = gt.b_w - est.b_w;
        std::printf("   b_w err %.5f %.5f %.5f sigma %.5f %.5f %.5f | b_a err %.4f %.4f %.4f sigma %.4f\n", e_bw.x(),
                    e_bw.y(), e_bw.z(), std::sqrt((*cov)(12, 12)), std::sqrt((*cov)(13, 13)), std::sqrt((*cov)(14, 14)),
                    (gt.b_a - est.b_a).x(), (gt.b_a - est.b_a).y(), (gt.b_a - est.b_a).z(), std::sqrt((*cov)(9, 9)));
      }
      nees[0] += e_p.dot(cov->topLeftCorner<3, 3>().ldlt().solve(e_p));
      nees[1] += e4.dot(S4.ldlt().solve(e4));
      nees[2] += phi.head<2>().dot(S_phi.topLeftCorner<2, 2>().ldlt().solve(phi.head<2>()));
      nees[3] += e_v.dot(cov->block<3, 3>(6, 6).ldlt().solve(e_v));
      ++nees_n;
    }
    ++out.keyframes;
    auto m = window.marginalize();
    if (!m.ok()) {
      ADD_FAILURE() << m.status().message();
      return out;
    }
    if (*m) ++out.oldest_marginalizations;
  }
  const auto al = eval::align4DofPositions(out.p_est, out.p_gt);
  if (!al.ok()) {
    ADD_FAILURE() << al.status().message();
    return out;
  }
  double sq = 0, sq_rot = 0;
  for (size_t i = 0; i < out.p_est.size(); ++i) {
    sq += (al->applyPosition(out.p_est[i]) - out.p_gt[i]).squaredNorm();
    const Eigen::Quaterniond q_al(al->R * q_est[i].toRotationMatrix());
    sq_rot += logQuat(Eigen::Quaterniond(q_gt[i].conjugate() * q_al)).squaredNorm();
  }
  out.ate_rmse_m = std::sqrt(sq / out.p_est.size());
  out.rot_rmse_deg = std::sqrt(sq_rot / out.p_est.size()) * 180.0 / M_PI;
  if (nees_n > 0) {
    out.nees_pos = nees[0] / nees_n;
    out.nees_pos_yaw = nees[1] / nees_n;
    out.nees_tilt = nees[2] / nees_n;
    out.nees_vel = nees[3] / nees_n;
  }
  return out;
}

}  // namespace msvio::test
