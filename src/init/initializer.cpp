#include "msvio/init/initializer.h"

#include <cmath>

#include <fmt/format.h>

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

}  // namespace msvio
