#include "msvio/sim/imu_sim.h"

#include <cmath>
#include <optional>

#include "msvio/sim/random.h"

namespace msvio::sim {
namespace {

Eigen::Matrix3d rotFromRpy(const Eigen::Vector3d& rpy) {
  ChannelDerivs e;
  e.d0 = rpy;
  Eigen::Matrix3d R;
  eulerZyxToRotation(e, &R, nullptr, nullptr);
  return R;
}

}  // namespace

Status ImuSimOptions::validate() const {
  for (int r = 0; r < 3; ++r) {
    for (int c = r + 1; c < 3; ++c) {
      if (L_a(r, c) != 0.0) {
        return Status::Errorf("L_a must be lower triangular (thesis 3.10), but L_a({},{}) = {}", r, c,
                              L_a(r, c));
      }
    }
  }
  if (std::abs(L_a.determinant()) < 1e-6) return Status::Error("L_a is singular");
  if (std::abs(L_w.determinant()) < 1e-6) return Status::Error("L_w is singular");
  return Status::Ok();
}

ImuCalibration ImuSimOptions::calibration() const {
  ImuCalibration c = trueCalibration();
  auto stated = [](double nominal, double simulated) { return nominal > 0.0 ? nominal : simulated; };
  c.gyro_noise_density = stated(nominal_noise.gyro_noise_density, gyro_noise_density);
  c.gyro_random_walk = stated(nominal_noise.gyro_random_walk, gyro_random_walk);
  c.acc_noise_density = stated(nominal_noise.acc_noise_density, acc_noise_density);
  c.acc_random_walk = stated(nominal_noise.acc_random_walk, acc_random_walk);
  return c;
}

ImuCalibration ImuSimOptions::trueCalibration() const {
  ImuCalibration c;
  c.gyro_noise_density = gyro_noise_density;
  c.gyro_random_walk = gyro_random_walk;
  c.acc_noise_density = acc_noise_density;
  c.acc_random_walk = acc_random_walk;
  c.rate_hz = rate_hz;
  c.T_bi = Pose(Eigen::Quaterniond(rotFromRpy(rpy_bi)).normalized(), p_bi);
  return c;
}

void idealImu(const KinematicState& s, const ImuSimOptions& opts, Eigen::Vector3d* f_i,
              Eigen::Vector3d* omega_i) {
  const Eigen::Matrix3d R_wb = s.T_wb.R();
  const Eigen::Matrix3d R_bi = rotFromRpy(opts.rpy_bi);
  const Eigen::Vector3d& w = s.omega_b;
  // Specific force at the IMU location: rigid-body acceleration of the lever arm p_bi.
  const Eigen::Vector3d f_b = R_wb.transpose() * (s.a_w - gravityWorld()) +
                              s.alpha_b.cross(opts.p_bi) + w.cross(w.cross(opts.p_bi));
  *f_i = R_bi.transpose() * f_b;
  *omega_i = R_bi.transpose() * w;
}

std::vector<ImuSimSample> simulateImu(const SimTrajectory& traj, const ImuSimOptions& opts,
                                      Timestamp t0_ns, Timestamp t1_ns, uint64_t seed) {
  std::vector<ImuSimSample> out;
  const Timestamp dt_ns = fromSec(1.0 / opts.rate_hz);
  if (dt_ns <= 0 || t1_ns < t0_ns) return out;
  const double dt = toSec(dt_ns);
  const Eigen::Matrix3d La_inv = opts.L_a.inverse();
  const Eigen::Matrix3d Lw_inv = opts.L_w.inverse();
  // Discrete-time standard deviations (see file comment).
  const double sg = opts.gyro_noise_density / std::sqrt(dt);
  const double sa = opts.acc_noise_density / std::sqrt(dt);
  const double sbg = opts.gyro_random_walk * std::sqrt(dt);
  const double sba = opts.acc_random_walk * std::sqrt(dt);
  Rng rng(mixSeed(seed ^ 0x1A2B3C4DULL));
  Eigen::Vector3d bg = opts.initial_gyro_bias, ba = opts.initial_acc_bias;
  // Vibration has its own generators (sim/vibration.h), so the white-noise and bias draws
  // are the same with and without it, and zero RMS leaves every sample unchanged.
  std::optional<VibrationModel> vib;
  if (opts.vibration.enabled()) vib.emplace(opts.vibration, opts.rate_hz, seed);
  // Ground contact: its own generators, advanced on every sample, added only in contact.
  std::optional<VibrationModel> ground;
  if (opts.ground_vibration.enabled()) ground.emplace(opts.ground_vibration, opts.rate_hz, mixSeed(seed ^ 0x6C0A7ULL));
  out.reserve(static_cast<size_t>((t1_ns - t0_ns) / dt_ns + 1));
  for (Timestamp t = t0_ns; t <= t1_ns; t += dt_ns) {
    ImuSimSample s;
    s.truth = traj.evaluate(toSec(t));
    Eigen::Vector3d f_i, w_i;
    idealImu(s.truth, opts, &f_i, &w_i);
    if (vib) {
      Eigen::Vector3d va, vw;
      vib->next(toSec(t - t0_ns), &va, &vw);
      f_i += va;
      w_i += vw;
    }
    if (ground) {
      Eigen::Vector3d va, vw;
      ground->next(toSec(t - t0_ns), &va, &vw);
      if (s.truth.T_wb.p.z() <= opts.ground_contact_z_m) {
        f_i += va;
        w_i += vw;
      }
    }
    s.meas.t_ns = t;
    s.gyro_bias = bg;
    s.acc_bias = ba;
    s.meas.gyro = Lw_inv * w_i + bg;
    s.meas.acc = La_inv * f_i + ba;
    if (opts.noise) {
      // Fixed draw order (gyro xyz, acc xyz, gyro-bias xyz, acc-bias xyz) keeps runs reproducible.
      for (int k = 0; k < 3; ++k) s.meas.gyro[k] += sg * rng.normal();
      for (int k = 0; k < 3; ++k) s.meas.acc[k] += sa * rng.normal();
      for (int k = 0; k < 3; ++k) bg[k] += sbg * rng.normal();
      for (int k = 0; k < 3; ++k) ba[k] += sba * rng.normal();
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace msvio::sim
