// Stillness from the IMU alone (aux/stillness.h).
#include "msvio/aux/stillness.h"

#include <fmt/format.h>

#include <cmath>

namespace msvio {

StillnessDetector::StillnessDetector(const StillnessOptions& options, double sigma_acc, double sigma_gyro,
                                     double gravity)
    : options_(options), sigma_a_(sigma_acc), sigma_w_(sigma_gyro), g_(gravity) {}

void StillnessDetector::add(const ImuSample& s) {
  window_.push_back(s);
  const Timestamp span = static_cast<Timestamp>(std::llround(options_.window_s * 1e9));
  while (window_.size() > 2 && window_.back().t_ns - window_[1].t_ns >= span) window_.pop_front();
  if (in_rest_ && !ref_full_) {
    if (ref_n_ == 0) ref_t0_ = s.t_ns;
    if (s.t_ns - ref_t0_ < span || ref_n_ < 2) {
      ref_acc_sum_ += s.acc;
      ref_gyro_sum_ += s.gyro;
      ++ref_n_;
    } else {
      ref_full_ = true;
    }
  }
}

void StillnessDetector::beginRest() {
  in_rest_ = true;
  ref_acc_sum_.setZero();
  ref_gyro_sum_.setZero();
  ref_n_ = 0;
  ref_full_ = false;
  // The rest is entered on a window that passed the test: it is the reference's start.
  for (const ImuSample& s : window_) {
    if (ref_n_ == 0) ref_t0_ = s.t_ns;
    ref_acc_sum_ += s.acc;
    ref_gyro_sum_ += s.gyro;
    ++ref_n_;
  }
}

void StillnessDetector::endRest() {
  if (in_rest_ && ref_n_ > 0) last_gyro_ref_ = referenceGyro();
  in_rest_ = false;
}

Eigen::Vector3d StillnessDetector::referenceAcc() const {
  return ref_n_ > 0 ? Eigen::Vector3d(ref_acc_sum_ / ref_n_) : Eigen::Vector3d::Zero();
}
Eigen::Vector3d StillnessDetector::referenceGyro() const {
  return ref_n_ > 0 ? Eigen::Vector3d(ref_gyro_sum_ / ref_n_) : Eigen::Vector3d::Zero();
}

double StillnessDetector::accBound() const {
  return options_.threshold_sigmas * sigma_a_ * std::sqrt(2.0 / options_.window_s);
}
double StillnessDetector::gyroBound() const {
  return options_.threshold_sigmas * sigma_w_ * std::sqrt(2.0 / options_.window_s);
}

StillnessTest StillnessDetector::test() const {
  StillnessTest r;
  const size_t n = window_.size();
  if (n == 0) return r;
  const double T = std::max(toSec(window_.back().t_ns - window_.front().t_ns), 1e-9);
  const bool full = T >= options_.window_s * (1.0 - 1e-6) - 1e-3;
  if (!in_rest_ && !full) {
    r.why = "window not full";
    return r;
  }
  Eigen::Vector3d a = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_old = Eigen::Vector3d::Zero(), w_old = Eigen::Vector3d::Zero();
  const size_t h = n / 2;
  for (size_t k = 0; k < n; ++k) {
    a += window_[k].acc;
    w += window_[k].gyro;
    if (k < h) {
      a_old += window_[k].acc;
      w_old += window_[k].gyro;
    }
  }
  const Eigen::Vector3d a_new = (a - a_old) / static_cast<double>(n - h);
  const Eigen::Vector3d w_new = (w - w_old) / static_cast<double>(n - h);
  a /= static_cast<double>(n);
  w /= static_cast<double>(n);
  // White noise of density σ: a mean over τ seconds has σ/√τ per axis.
  const double k = options_.threshold_sigmas;
  if (h > 0) {
    const double s_half = 2.0 / std::sqrt(T);  // two means over T/2 each
    r.z_half_acc = (a_new - a_old / static_cast<double>(h)).norm() / (sigma_a_ * s_half);
    r.z_half_gyro = (w_new - w_old / static_cast<double>(h)).norm() / (sigma_w_ * s_half);
  }
  const double s_ref = std::sqrt(2.0 / T);
  if (in_rest_ && ref_n_ > 0) {
    r.z_ref_acc = (a - referenceAcc()).norm() / (sigma_a_ * s_ref);
    r.z_ref_gyro = (w - referenceGyro()).norm() / (sigma_w_ * s_ref);
  }
  if (!in_rest_ && last_gyro_ref_) r.z_bias = (w - *last_gyro_ref_).norm() / (sigma_w_ * s_ref);
  r.gravity_dev_m_s2 = a.norm() - g_;
  if (r.z_ref_acc >= k) {
    r.why = fmt::format("accelerometer {:.1f} sigma from the rest's reference", r.z_ref_acc);
  } else if (r.z_ref_gyro >= k) {
    r.why = fmt::format("gyro {:.1f} sigma from the rest's reference", r.z_ref_gyro);
  } else if (r.z_half_acc >= k) {
    r.why = fmt::format("accelerometer halves {:.1f} sigma apart", r.z_half_acc);
  } else if (r.z_half_gyro >= k) {
    r.why = fmt::format("gyro halves {:.1f} sigma apart", r.z_half_gyro);
  } else if (r.z_bias >= k) {
    r.why = fmt::format("gyro {:.1f} sigma from the last rest's bias", r.z_bias);
  } else if (std::abs(r.gravity_dev_m_s2) >= options_.gravity_tolerance_m_s2) {
    r.why = fmt::format("|acc| {:+.3f} m/s^2 from g", r.gravity_dev_m_s2);
  }
  r.still = r.why.empty();
  return r;
}

}  // namespace msvio
