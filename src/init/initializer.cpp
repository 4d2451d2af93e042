#include "msvio/init/initializer.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "msvio/core/so3.h"

namespace msvio {

double accelerationExcitation(const std::vector<Preintegrator>& imu) {
  if (imu.size() < 2) return 0.0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> a;
  a.reserve(imu.size());
  for (const auto& p : imu) {
    if (p.deltaT() <= 0) continue;
    a.push_back(p.delta().beta / p.deltaT());
    mean += a.back();
  }
  if (a.size() < 2) return 0.0;
  mean /= static_cast<double>(a.size());
  double var = 0.0;
  for (const auto& x : a) var += (x - mean).squaredNorm();
  return std::sqrt(var / static_cast<double>(a.size() - 1));
}

InitResult initialize(const std::vector<InitKeyframe>& keyframes, std::vector<Preintegrator>& imu, const Pose& T_bc,
                      double focal_px, const InitializerOptions& options) {
  InitResult out;
  auto fail = [&out](InitFailure f, std::string msg) {
    out.success = false;
    out.failure = f;
    out.message = std::move(msg);
    return out;
  };
  if (Status s = validateOptions(options); !s.ok()) return fail(InitFailure::kSfmFailed, s.message());
  const size_t n = keyframes.size();
  if (n < 3 || imu.size() != n - 1) {
    return fail(InitFailure::kSfmFailed,
                fmt::format("initialization needs >= 3 keyframes and n-1 preintegrations (got {}, {})", n,
                            imu.size()));
  }
  out.excitation = accelerationExcitation(imu);
  if (out.excitation < options.min_acc_excitation) {
    return fail(InitFailure::kNotEnoughExcitation,
                fmt::format("waiting for motion: acceleration excitation {:.3f} m/s^2 < {:.3f} m/s^2",
                            out.excitation, options.min_acc_excitation));
  }

  // 3.7.1: up-to-scale camera poses in the frame of keyframe l.
  std::vector<SfmFrame> frames;
  frames.reserve(n);
  for (const auto& kf : keyframes) frames.push_back(kf.observations);
  const auto sfm = solveSfm(frames, focal_px, options.sfm);
  if (!sfm.ok()) return fail(InitFailure::kSfmFailed, sfm.status().message());
  out.sfm_rms_px = sfm->rms_px;

  // Camera → body orientations: R_{l b_k} = R_{l c_k} R_bc^T.
  const Eigen::Quaterniond q_cb = T_bc.q.conjugate();
  std::vector<Eigen::Quaterniond> q_body(n);
  std::vector<Eigen::Matrix3d> R_body(n);
  std::vector<Eigen::Vector3d> p_cam(n);
  for (size_t k = 0; k < n; ++k) {
    q_body[k] = (sfm->T_lc[k].q * q_cb).normalized();
    R_body[k] = q_body[k].toRotationMatrix();
    p_cam[k] = sfm->T_lc[k].p;
  }

  // 3.7.2: gyroscope bias, then repropagation (inside estimateGyroBias).
  const auto b_w = estimateGyroBias(q_body, imu, options.alignment);
  if (!b_w.ok()) return fail(InitFailure::kGyroBiasFailed, b_w.status().message());
  out.gyro_bias = *b_w;

  // 3.7.3: velocity, gravity, scale.
  const double g_mag = imu.front().options().gravity_magnitude;
  const auto vgs = estimateVelocityGravityScale(R_body, p_cam, T_bc.p, imu, g_mag, options.alignment);
  if (!vgs.ok()) return fail(InitFailure::kAlignmentFailed, vgs.status().message());
  out.scale = vgs->scale;
  out.gravity_sfm = vgs->g;

  // 3.7.4: metric body poses in the SfM frame, then the level world frame.
  std::vector<Pose> T_l_b(n);
  for (size_t k = 0; k < n; ++k) {
    T_l_b[k] = Pose(q_body[k], vgs->scale * p_cam[k] - R_body[k] * T_bc.p);
  }
  const Pose T_w_l = levelWorldFromSfm(vgs->g, T_l_b[0]);
  out.states.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const Pose T_w_b = T_w_l * T_l_b[k];
    NavState& x = out.states[k];
    x.t_ns = keyframes[k].t_ns;
    x.p = T_w_b.p;
    x.q = T_w_b.q;
    x.v = T_w_b.q * vgs->v_body[k];
    x.b_a.setZero();  // not estimated during initialization (3.7.4)
    x.b_w = *b_w;
  }
  for (const auto& [id, l] : sfm->landmarks) out.landmarks_w[id] = T_w_l * (vgs->scale * l);
  out.success = true;
  out.message = fmt::format("initialized: scale {:.4f}, |b_w| {:.4f} rad/s, SfM RMS {:.3f} px, excitation {:.3f} m/s^2",
                            out.scale, b_w->norm(), out.sfm_rms_px, out.excitation);
  return out;
}

InitResult initializeAtRest(const std::vector<InitKeyframe>& keyframes, std::vector<Preintegrator>& imu,
                            double focal_px, const InitializerOptions& options) {
  InitResult out;
  out.failure = InitFailure::kNotEnoughExcitation;
  const size_t n = keyframes.size();
  if (n < 2 || imu.size() + 1 != n) {
    out.message = fmt::format("initialization at rest: {} keyframes, {} preintegrations", n, imu.size());
    return out;
  }
  out.excitation = accelerationExcitation(imu);
  if (out.excitation >= options.min_acc_excitation) {
    out.message = fmt::format("not at rest: acceleration std-dev {:.3f} m/s^2 >= min_acc_excitation {:.3f}",
                              out.excitation, options.min_acc_excitation);
    return out;
  }
  // The image must not move either (a constant-velocity or turning rig has constant readings too).
  std::vector<double> motion;
  for (const auto& [id, x0] : keyframes.front().observations.features) {
    const auto it = keyframes.back().observations.features.find(id);
    if (it != keyframes.back().observations.features.end())
      motion.push_back((it->second - x0).norm() * focal_px);
  }
  if (motion.size() < 10) {
    out.message = fmt::format("initialization at rest: {} features span the window", motion.size());
    return out;
  }
  std::nth_element(motion.begin(), motion.begin() + motion.size() / 2, motion.end());
  const double median_px = motion[motion.size() / 2];
  if (median_px > options.rest_max_parallax_px) {
    out.message = fmt::format("not at rest: median image motion {:.2f} px > rest_max_parallax_px {:.2f}",
                              median_px, options.rest_max_parallax_px);
    return out;
  }
  // Mean readings over the window (at rest: L_a (â − b_a) = R_wbᵀ g_up, L_ω (ω̂ − b_ω) = 0, 3.11-3.12).
  Eigen::Vector3d acc = Eigen::Vector3d::Zero(), gyro = Eigen::Vector3d::Zero();
  int count = 0;
  for (const Preintegrator& p : imu) {
    for (size_t i = 1; i < p.samples().size(); ++i) {  // the first sample of each is the previous one's last
      acc += p.samples()[i].acc;
      gyro += p.samples()[i].gyro;
      ++count;
    }
  }
  if (count == 0) {
    out.message = "initialization at rest: no IMU samples";
    return out;
  }
  acc /= count;
  gyro /= count;
  const ImuOptions& io = imu.front().options();
  const Eigen::Vector3d f_b = io.L_a * acc;  // specific force in the body frame: −g rotated into it
  if (!(f_b.norm() > 0.5 * io.gravity_magnitude)) {
    out.message =
        fmt::format("initialization at rest: mean specific force {:.2f} m/s^2 is not gravity", f_b.norm());
    return out;
  }
  // R_wb f_b = +z |g| (the specific force at rest points up); yaw 0 as in 3.7.4.
  const Eigen::Matrix3d R_tilt =
      Eigen::Quaterniond::FromTwoVectors(f_b.normalized(), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d R_wb = rotZ(-yawOf(R_tilt)) * R_tilt;
  const Eigen::Vector3d b_w = gyro;
  const Eigen::Vector3d b_a = acc - io.L_a.inverse() * (f_b.normalized() * io.gravity_magnitude);
  for (Preintegrator& p : imu) p.repropagate(b_a, b_w);
  out.states.resize(n);
  for (size_t k = 0; k < n; ++k) {
    NavState& x = out.states[k];
    x.t_ns = keyframes[k].t_ns;
    x.p.setZero();
    x.q = Eigen::Quaterniond(R_wb).normalized();
    x.v.setZero();
    x.b_a = b_a;
    x.b_w = b_w;
  }
  out.gyro_bias = b_w;
  out.scale = 1.0;
  out.success = true;
  out.failure = InitFailure::kNone;
  out.message = fmt::format(
      "initialized at rest: tilt {:.2f} deg, |b_w| {:.4f} rad/s, b_a along gravity {:.3f} m/s^2, image "
      "motion "
      "{:.2f} px, excitation {:.3f} m/s^2",
      std::acos(std::clamp(R_wb(2, 2), -1.0, 1.0)) * 180.0 / M_PI, b_w.norm(),
      f_b.norm() - io.gravity_magnitude, median_px, out.excitation);
  return out;
}

}  // namespace msvio
