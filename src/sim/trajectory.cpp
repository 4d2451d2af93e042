#include "msvio/sim/trajectory.h"

#include <algorithm>
#include <cmath>

#include "msvio/core/so3.h"

namespace msvio::sim {
namespace {

/// d/dθ of a single-axis rotation exp(θ K) is exp(θ K) K, where K = skew(axis).
Eigen::Matrix3d axisRot(int axis, double a) {
  return expSO3(Eigen::Vector3d::Unit(axis) * a);
}
Eigen::Matrix3d axisSkew(int axis) { return skew(Eigen::Vector3d::Unit(axis)); }

/// Finite-difference first and second derivatives at the knots (see QuinticSpline1D::fromSamples);
/// entries with rest[i] true get zero derivatives.
void finiteDiffDerivs(const std::vector<double>& t, const std::vector<double>& y,
                      const std::vector<bool>& rest, std::vector<double>* dy,
                      std::vector<double>* ddy) {
  const size_t n = t.size();
  dy->assign(n, 0.0);
  ddy->assign(n, 0.0);
  for (size_t i = 0; i < n; ++i) {
    if (rest[i]) continue;
    if (i == 0 || i + 1 == n) {
      const size_t a = (i == 0) ? 0 : n - 2;
      (*dy)[i] = (y[a + 1] - y[a]) / (t[a + 1] - t[a]);
      continue;
    }
    const double h0 = t[i] - t[i - 1];
    const double h1 = t[i + 1] - t[i];
    (*dy)[i] = -h1 / (h0 * (h0 + h1)) * y[i - 1] + (h1 - h0) / (h0 * h1) * y[i] +
               h0 / (h1 * (h0 + h1)) * y[i + 1];
    (*ddy)[i] = 2.0 * (y[i + 1] * h0 - y[i] * (h0 + h1) + y[i - 1] * h1) / (h0 * h1 * (h0 + h1));
  }
}

/// Unwraps an angle sequence so that consecutive values differ by less than π.
void unwrap(std::vector<double>* a) {
  for (size_t i = 1; i < a->size(); ++i) {
    (*a)[i] = (*a)[i - 1] + wrapAngle((*a)[i] - (*a)[i - 1]);
  }
}

}  // namespace

void eulerZyxToRotation(const ChannelDerivs& e, Eigen::Matrix3d* R, Eigen::Matrix3d* R_dot,
                        Eigen::Matrix3d* R_ddot) {
  // Factors F_k = exp(e_k K_k) for k = z, y, x; F' = F K e', F'' = F (K e'' + K² e'^2).
  const int axes[3] = {2, 1, 0};   // Rz(ψ) Ry(θ) Rx(φ)
  const int idx[3] = {2, 1, 0};    // channel index of ψ, θ, φ
  Eigen::Matrix3d F[3], F1[3], F2[3];
  for (int k = 0; k < 3; ++k) {
    const Eigen::Matrix3d K = axisSkew(axes[k]);
    F[k] = axisRot(axes[k], e.d0[idx[k]]);
    F1[k] = F[k] * K * e.d1[idx[k]];
    F2[k] = F[k] * (K * e.d2[idx[k]] + K * K * e.d1[idx[k]] * e.d1[idx[k]]);
  }
  *R = F[0] * F[1] * F[2];
  if (R_dot) *R_dot = F1[0] * F[1] * F[2] + F[0] * F1[1] * F[2] + F[0] * F[1] * F1[2];
  if (R_ddot) {
    *R_ddot = F2[0] * F[1] * F[2] + F[0] * F2[1] * F[2] + F[0] * F[1] * F2[2] +
              2.0 * (F1[0] * F1[1] * F[2] + F1[0] * F[1] * F1[2] + F[0] * F1[1] * F1[2]);
  }
}

KinematicState SimTrajectory::evaluate(double t_in) const {
  const double t = std::clamp(t_in, startTime(), endTime());
  KinematicState s;
  s.t = t_in;
  const ChannelDerivs p = position(t);
  const ChannelDerivs e = euler(t, p);
  Eigen::Matrix3d R, Rd, Rdd;
  eulerZyxToRotation(e, &R, &Rd, &Rdd);
  s.T_wb = Pose(Eigen::Quaterniond(R).normalized(), p.d0);
  s.v_w = p.d1;
  s.a_w = p.d2;
  // ω_b^ = Rᵀ Ṙ; differentiating, (α_b)^ = Ṙᵀ Ṙ + Rᵀ R̈ (skew-symmetric by construction).
  const Eigen::Matrix3d W = R.transpose() * Rd;
  const Eigen::Matrix3d A = Rd.transpose() * Rd + R.transpose() * Rdd;
  s.omega_b = 0.5 * vee(Eigen::Matrix3d(W - W.transpose()));
  s.alpha_b = 0.5 * vee(Eigen::Matrix3d(A - A.transpose()));
  return s;
}

// ---------------------------------------------------------------- harmonic

double HarmonicChannel::eval(double t, int k) const {
  double v = 0.0;
  if (k == 0) v = c0 + c1 * t;
  if (k == 1) v = c1;
  for (const Harmonic& h : terms) {
    const double w = 2.0 * M_PI * h.freq_hz;
    const double arg = w * t + h.phase;
    // d^k/dt^k sin(arg) = w^k sin(arg + kπ/2).
    v += h.amplitude * std::pow(w, k) * std::sin(arg + 0.5 * M_PI * k);
  }
  return v;
}

HarmonicTrajectory::HarmonicTrajectory(std::vector<HarmonicChannel> channels, double t0, double t1,
                                       bool velocity_aligned_yaw, double yaw_offset)
    : ch_(std::move(channels)), t0_(t0), t1_(t1), velocity_aligned_yaw_(velocity_aligned_yaw),
      yaw_offset_(yaw_offset) {
  ch_.resize(6);
}

ChannelDerivs HarmonicTrajectory::position(double t) const {
  ChannelDerivs d;
  for (int i = 0; i < 3; ++i) {
    d.d0[i] = ch_[i].eval(t, 0);
    d.d1[i] = ch_[i].eval(t, 1);
    d.d2[i] = ch_[i].eval(t, 2);
    d.d3[i] = ch_[i].eval(t, 3);
  }
  return d;
}

/// Exact derivatives of ψ = atan2(v_y, v_x): ψ' = (v_x a_y − v_y a_x)/s, s = v_x² + v_y².
static void velocityAlignedYaw(const ChannelDerivs& p, double offset, double* y0, double* y1,
                               double* y2) {
  const double vx = p.d1.x(), vy = p.d1.y(), ax = p.d2.x(), ay = p.d2.y();
  const double jx = p.d3.x(), jy = p.d3.y();
  const double s = std::max(vx * vx + vy * vy, 1e-12);
  const double num = vx * ay - vy * ax;
  *y0 = std::atan2(vy, vx) + offset;
  *y1 = num / s;
  *y2 = ((vx * jy - vy * jx) * s - num * (2.0 * vx * ax + 2.0 * vy * ay)) / (s * s);
}

ChannelDerivs HarmonicTrajectory::euler(double t, const ChannelDerivs& pos) const {
  ChannelDerivs d;
  for (int i = 0; i < 3; ++i) {
    d.d0[i] = ch_[3 + i].eval(t, 0);
    d.d1[i] = ch_[3 + i].eval(t, 1);
    d.d2[i] = ch_[3 + i].eval(t, 2);
  }
  if (velocity_aligned_yaw_) velocityAlignedYaw(pos, yaw_offset_, &d.d0[2], &d.d1[2], &d.d2[2]);
  return d;
}

std::unique_ptr<SimTrajectory> makeToyTrajectory(double duration_s) {
  std::vector<HarmonicChannel> c(6);
  const double f = 1.0 / 1.5;
  c[0].terms = {{1.0, f, 0.5 * M_PI}};  // cos(2πt/1.5)
  c[1].terms = {{1.0, f, 0.0}};         // sin(2πt/1.5)
  c[2].c0 = 3.0;
  c[2].c1 = 1.0;                        // t + 3
  c[4].terms = {{0.1, 1.0 / 0.3, 0.0}}; // θ = 0.1 sin(2πt/0.3)
  c[5].c0 = 0.5 * M_PI;
  c[5].terms = {{1.0, f, 0.0}};         // ψ = π/2 + sin(2πt/1.5)
  return std::make_unique<HarmonicTrajectory>(std::move(c), 0.0, duration_s);
}

std::unique_ptr<SimTrajectory> makeCircleTrajectory(const Eigen::Vector3d& center, double radius,
                                                    double speed, double duration_s,
                                                    bool velocity_aligned_yaw, double fixed_yaw,
                                                    double z_amplitude, double z_freq_hz) {
  std::vector<HarmonicChannel> c(6);
  const double w = speed / radius;
  const double f = w / (2.0 * M_PI);
  c[0].c0 = center.x();
  c[0].terms = {{radius, f, 0.5 * M_PI}};
  c[1].c0 = center.y();
  c[1].terms = {{radius, f, 0.0}};
  c[2].c0 = center.z();
  if (z_amplitude != 0.0) c[2].terms = {{z_amplitude, z_freq_hz, 0.0}};
  if (velocity_aligned_yaw) {
    c[5].c0 = 0.5 * M_PI;  // tangent of a counter-clockwise circle
    c[5].c1 = w;
  } else {
    c[5].c0 = fixed_yaw;
  }
  return std::make_unique<HarmonicTrajectory>(std::move(c), 0.0, duration_s);
}

std::unique_ptr<SimTrajectory> makeHoverTrajectory(const Eigen::Vector3d& p, double yaw,
                                                   double duration_s, double pos_amplitude,
                                                   double att_amplitude) {
  std::vector<HarmonicChannel> c(6);
  // Incommensurate low frequencies: a slow, smooth drift like a real hover.
  const double fp[3] = {0.11, 0.17, 0.23};
  const double fa[3] = {0.29, 0.31, 0.13};
  for (int i = 0; i < 3; ++i) {
    c[i].c0 = p[i];
    if (pos_amplitude > 0) c[i].terms = {{pos_amplitude, fp[i], 0.3 * i}};
    if (att_amplitude > 0) c[3 + i].terms = {{att_amplitude, fa[i], 0.7 * i}};
  }
  c[5].c0 = yaw;
  return std::make_unique<HarmonicTrajectory>(std::move(c), 0.0, duration_s);
}

std::unique_ptr<SimTrajectory> makeLissajousTrajectory(const Eigen::Vector3d& center,
                                                       const Eigen::Vector3d& half_extent,
                                                       double base_freq_hz, double duration_s,
                                                       double yaw_amplitude, double tilt_amplitude) {
  std::vector<HarmonicChannel> c(6);
  const double f = base_freq_hz;
  c[0].c0 = center.x();
  c[0].terms = {{half_extent.x(), f, 0.0}, {0.15 * half_extent.x(), 2.3 * f, 0.4}};
  c[1].c0 = center.y();
  c[1].terms = {{half_extent.y(), 0.8 * f, 1.1}, {0.15 * half_extent.y(), 2.9 * f, 2.0}};
  c[2].c0 = center.z();
  c[2].terms = {{half_extent.z(), 1.3 * f, 0.5}};
  c[3].terms = {{tilt_amplitude, 2.1 * f, 0.2}, {0.5 * tilt_amplitude, 5.3 * f, 1.3}};
  c[4].terms = {{tilt_amplitude, 1.7 * f, 1.9}, {0.5 * tilt_amplitude, 4.7 * f, 0.1}};
  c[5].terms = {{yaw_amplitude, 0.6 * f, 0.0}, {0.3 * yaw_amplitude, 3.1 * f, 0.8}};
  return std::make_unique<HarmonicTrajectory>(std::move(c), 0.0, duration_s);
}

// ---------------------------------------------------------------- splines

QuinticSpline1D::QuinticSpline1D(std::vector<double> t, std::vector<double> y,
                                 std::vector<double> dy, std::vector<double> ddy)
    : t_(std::move(t)), y_(std::move(y)), dy_(std::move(dy)), ddy_(std::move(ddy)) {}

QuinticSpline1D QuinticSpline1D::fromSamples(const std::vector<double>& t,
                                             const std::vector<double>& y, bool rest_at_ends) {
  std::vector<bool> rest(t.size(), false);
  if (rest_at_ends && !rest.empty()) rest.front() = rest.back() = true;
  std::vector<double> dy, ddy;
  finiteDiffDerivs(t, y, rest, &dy, &ddy);
  return QuinticSpline1D(t, y, dy, ddy);
}

double QuinticSpline1D::eval(double t, int k) const {
  if (t_.size() == 1) return k == 0 ? y_.front() : 0.0;
  // Clamp to the knot range: the channel holds its end state (with its end derivatives).
  const double tc = std::clamp(t, t_.front(), t_.back());
  size_t i = static_cast<size_t>(std::upper_bound(t_.begin(), t_.end(), tc) - t_.begin());
  i = std::min(std::max<size_t>(i, 1), t_.size() - 1) - 1;
  t = tc;
  const double h = t_[i + 1] - t_[i];
  const double s = (t - t_[i]) / h;
  const double dp = y_[i + 1] - y_[i];
  const double v0 = h * dy_[i], v1 = h * dy_[i + 1];
  const double a0 = h * h * ddy_[i], a1 = h * h * ddy_[i + 1];
  // Quintic Hermite in s: coefficients match (y, y', y'') at both knots.
  const double c[6] = {y_[i],
                       v0,
                       0.5 * a0,
                       10.0 * dp - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1,
                       -15.0 * dp + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1,
                       6.0 * dp - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1};
  double v = 0.0;
  for (int n = 5; n >= k; --n) {
    double coef = c[n];
    for (int j = 0; j < k; ++j) coef *= (n - j);
    v = v * s + coef;
  }
  return v / std::pow(h, k);
}

SplineTrajectory::SplineTrajectory(std::vector<QuinticSpline1D> channels) : ch_(std::move(channels)) {}

ChannelDerivs SplineTrajectory::position(double t) const {
  ChannelDerivs d;
  for (int i = 0; i < 3; ++i) {
    d.d0[i] = ch_[i].eval(t, 0);
    d.d1[i] = ch_[i].eval(t, 1);
    d.d2[i] = ch_[i].eval(t, 2);
    d.d3[i] = ch_[i].eval(t, 3);
  }
  return d;
}

ChannelDerivs SplineTrajectory::euler(double t, const ChannelDerivs& /*pos*/) const {
  ChannelDerivs d;
  for (int i = 0; i < 3; ++i) {
    d.d0[i] = ch_[3 + i].eval(t, 0);
    d.d1[i] = ch_[3 + i].eval(t, 1);
    d.d2[i] = ch_[3 + i].eval(t, 2);
  }
  return d;
}

Result<std::unique_ptr<SimTrajectory>> makeWaypointTrajectory(const std::vector<Waypoint>& wps,
                                                              YawMode yaw_mode, bool tilt,
                                                              double tilt_dt) {
  const size_t n = wps.size();
  if (n < 2) return Status::Error("a waypoint trajectory needs at least 2 waypoints");
  for (size_t i = 1; i < n; ++i) {
    if (!(wps[i].t > wps[i - 1].t)) {
      return Status::Errorf("waypoint {}: time {} s is not after the previous waypoint's {} s", i,
                            wps[i].t, wps[i - 1].t);
    }
  }
  std::vector<double> t(n);
  std::vector<bool> rest(n);
  for (size_t i = 0; i < n; ++i) {
    t[i] = wps[i].t;
    rest[i] = wps[i].stop || i == 0 || i + 1 == n;
  }
  std::vector<QuinticSpline1D> ch(6);
  for (int k = 0; k < 3; ++k) {
    std::vector<double> y(n), dy, ddy;
    for (size_t i = 0; i < n; ++i) y[i] = wps[i].p[k];
    finiteDiffDerivs(t, y, rest, &dy, &ddy);
    ch[k] = QuinticSpline1D(t, y, dy, ddy);
  }
  // Yaw knots.
  std::vector<double> yaw(n);
  for (size_t i = 0; i < n; ++i) {
    if (yaw_mode == YawMode::kFixed) {
      yaw[i] = wps[i].yaw;
      continue;
    }
    // Heading of travel: the chord through the neighbours; at stops the incoming segment (or the
    // outgoing one when the body has not moved yet), so that the body turns while stopped only
    // when a pause (two stop waypoints) gives it time to.
    const size_t a = (i == 0) ? 0 : i - 1;
    const size_t b = (i + 1 == n) ? n - 1 : i + 1;
    Eigen::Vector3d d = wps[b].p - wps[a].p;
    if (wps[i].stop || i == 0 || i + 1 == n) {
      d = wps[i].p - wps[a].p;
      if (d.head<2>().norm() < 1e-9) d = wps[b].p - wps[i].p;
    }
    if (d.head<2>().norm() < 1e-9) {
      // Not moving horizontally: keep the previous heading (or look ahead for the first one).
      double y0 = wps[i].yaw;
      if (i > 0) {
        y0 = yaw[i - 1];
      } else {
        for (size_t j = 1; j < n; ++j) {
          const Eigen::Vector3d dj = wps[j].p - wps[0].p;
          if (dj.head<2>().norm() > 1e-9) {
            y0 = std::atan2(dj.y(), dj.x());
            break;
          }
        }
      }
      yaw[i] = y0;
    } else {
      yaw[i] = std::atan2(d.y(), d.x());
    }
  }
  unwrap(&yaw);
  {
    std::vector<double> dy, ddy;
    finiteDiffDerivs(t, yaw, rest, &dy, &ddy);
    ch[5] = QuinticSpline1D(t, yaw, dy, ddy);
  }
  if (!tilt) {
    ch[3] = QuinticSpline1D({t.front(), t.back()}, {0.0, 0.0}, {0.0, 0.0}, {0.0, 0.0});
    ch[4] = ch[3];
  } else {
    // Multirotor tilt: body z along the specific force f = a_w − g_w, expressed in the yaw frame.
    if (!(tilt_dt > 0)) return Status::Error("tilt_dt must be > 0");
    std::vector<double> ts, roll, pitch;
    const int m = std::max(2, static_cast<int>(std::ceil((t.back() - t.front()) / tilt_dt)) + 1);
    for (int j = 0; j < m; ++j) {
      const double tj = t.front() + (t.back() - t.front()) * j / (m - 1);
      Eigen::Vector3d a(ch[0].eval(tj, 2), ch[1].eval(tj, 2), ch[2].eval(tj, 2));
      const Eigen::Vector3d f = rotZ(-ch[5].eval(tj, 0)) * (a - gravityWorld());
      ts.push_back(tj);
      pitch.push_back(std::atan2(f.x(), f.z()));
      roll.push_back(std::atan2(-f.y(), std::hypot(f.x(), f.z())));
    }
    ch[3] = QuinticSpline1D::fromSamples(ts, roll, true);
    ch[4] = QuinticSpline1D::fromSamples(ts, pitch, true);
  }
  return std::unique_ptr<SimTrajectory>(std::make_unique<SplineTrajectory>(std::move(ch)));
}

std::vector<Waypoint> squareStopsWaypoints(const Eigen::Vector3d& corner0, double side,
                                           double segment_s, double pause_s, int laps, double yaw) {
  const Eigen::Vector3d offs[4] = {{0, 0, 0}, {side, 0, 0}, {side, side, 0}, {0, side, 0}};
  std::vector<Waypoint> w;
  double t = 0.0;
  auto add = [&](const Eigen::Vector3d& p) {
    w.push_back({t, p, yaw, true});
  };
  add(corner0);
  for (int lap = 0; lap < laps; ++lap) {
    for (int k = 1; k <= 4; ++k) {
      t += segment_s;
      add(corner0 + offs[k % 4]);
      if (pause_s > 0) {
        t += pause_s;
        add(corner0 + offs[k % 4]);
      }
    }
  }
  return w;
}

std::vector<Waypoint> takeoffHoverLandWaypoints(const Eigen::Vector3d& ground, double height,
                                                double climb_s, double hover_s, double forward,
                                                double yaw) {
  const Eigen::Vector3d up = ground + Eigen::Vector3d(0, 0, height);
  const Eigen::Vector3d fwd = up + Eigen::Vector3d(forward, 0, 0);
  std::vector<Waypoint> w;
  double t = 0.0;
  w.push_back({t, ground, yaw, true});
  t += 1.0;  // sit on the ground for 1 s (IMU at rest before takeoff)
  w.push_back({t, ground, yaw, true});
  t += climb_s;
  w.push_back({t, up, yaw, true});
  t += hover_s;
  w.push_back({t, up, yaw, true});
  if (forward != 0.0) {
    t += climb_s + std::abs(forward) / 0.5;
    w.push_back({t, fwd, yaw, true});
    t += climb_s + std::abs(forward) / 0.5;
    w.push_back({t, up, yaw, true});
  }
  t += climb_s;
  w.push_back({t, ground, yaw, true});
  t += 1.0;
  w.push_back({t, ground, yaw, true});
  return w;
}

}  // namespace msvio::sim
