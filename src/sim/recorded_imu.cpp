#include "msvio/sim/recorded_imu.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <string_view>

namespace msvio::sim {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

/// Splits a CSV line into trimmed fields.
std::vector<std::string_view> splitCsv(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  for (size_t i = 0; i <= line.size(); ++i) {
    if (i == line.size() || line[i] == ',') {
      out.push_back(trim(line.substr(start, i - start)));
      start = i + 1;
    }
  }
  return out;
}

bool parseInt(std::string_view s, long long* v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *v);
  return r.ec == std::errc() && r.ptr == s.data() + s.size();
}

bool parseDouble(std::string_view s, double* v) {
  const auto r = std::from_chars(s.data(), s.data() + s.size(), *v, std::chars_format::general);
  return r.ec == std::errc() && r.ptr == s.data() + s.size() && std::isfinite(*v);
}

bool isBlankOrComment(std::string_view line) {
  line = trim(line);
  return line.empty() || line.front() == '#';
}

}  // namespace

Result<std::vector<ImuSample>> readImuCsv(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Status::Errorf("cannot open recorded IMU file '{}'", path);
  std::vector<ImuSample> out;
  std::string line;
  for (int lineno = 1; std::getline(f, line); ++lineno) {
    if (isBlankOrComment(line)) continue;
    const std::vector<std::string_view> fields = splitCsv(line);
    if (fields.size() != 7) {
      return Status::Errorf("{}:{}: expected 7 columns (t [ns], w_xyz [rad/s], a_xyz [m/s^2]), found {}", path,
                            lineno, fields.size());
    }
    ImuSample s;
    long long t = 0;
    if (!parseInt(fields[0], &t)) {
      return Status::Errorf("{}:{}: time stamp '{}' is not an integer [ns]", path, lineno, fields[0]);
    }
    s.t_ns = t;
    double v[6];
    for (int k = 0; k < 6; ++k) {
      if (!parseDouble(fields[static_cast<size_t>(k) + 1], &v[k])) {
        return Status::Errorf("{}:{}: column {} '{}' is not a finite number", path, lineno, k + 2,
                              fields[static_cast<size_t>(k) + 1]);
      }
    }
    s.gyro = Eigen::Vector3d(v[0], v[1], v[2]);
    s.acc = Eigen::Vector3d(v[3], v[4], v[5]);
    if (!out.empty() && s.t_ns <= out.back().t_ns) {
      return Status::Errorf("{}:{}: time stamp {} is not later than the previous one ({})", path, lineno, s.t_ns,
                            out.back().t_ns);
    }
    out.push_back(s);
  }
  if (out.size() < 2) return Status::Errorf("recorded IMU file '{}' has fewer than 2 samples", path);
  return out;
}

Result<std::vector<ImuSample>> recordedImuWindow(const std::vector<ImuSample>& all, Timestamp t_ref_ns,
                                                 Timestamp duration_ns, const std::string& path,
                                                 double* rate_hz) {
  if (all.size() < 2) return Status::Errorf("recorded IMU file '{}' has fewer than 2 samples", path);
  std::vector<Timestamp> dt(all.size() - 1);
  for (size_t i = 0; i + 1 < all.size(); ++i) dt[i] = all[i + 1].t_ns - all[i].t_ns;
  std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
  const Timestamp period = dt[dt.size() / 2];
  // Rounded to 0.01 Hz: the median spacing of real stamps carries sub-µs jitter.
  if (rate_hz) *rate_hz = std::round(1e9 / static_cast<double>(period) * 100.0) / 100.0;
  std::vector<ImuSample> out;
  for (const ImuSample& s : all) {
    const Timestamp tau = s.t_ns - t_ref_ns;
    if (tau < 0 || tau > duration_ns) continue;
    ImuSample m = s;
    m.t_ns = tau;
    out.push_back(m);
  }
  const Timestamp tol = period + period / 2;
  const double file_a = toSec(all.front().t_ns - t_ref_ns), file_b = toSec(all.back().t_ns - t_ref_ns);
  if (out.empty() || out.front().t_ns > tol || out.back().t_ns < duration_ns - tol) {
    return Status::Errorf(
        "recorded IMU file '{}' covers trajectory time [{:.3f}, {:.3f}] s, but the dataset spans [0, {:.3f}] s "
        "(trajectory time 0 is stamp {} ns); shorten duration_s or use a longer recording",
        path, file_a, file_b, toSec(duration_ns), t_ref_ns);
  }
  for (size_t i = 0; i + 1 < out.size(); ++i) {
    if (out[i + 1].t_ns - out[i].t_ns > 10 * period) {
      return Status::Errorf("recorded IMU file '{}': gap of {:.3f} s after trajectory time {:.3f} s (stamp {} ns)",
                            path, toSec(out[i + 1].t_ns - out[i].t_ns), toSec(out[i].t_ns),
                            out[i].t_ns + t_ref_ns);
    }
  }
  return out;
}

void RecordedBiases::at(Timestamp t, Eigen::Vector3d* b_g, Eigen::Vector3d* b_a) const {
  if (t_ns.empty()) {
    b_g->setZero();
    b_a->setZero();
    return;
  }
  const auto it = std::upper_bound(t_ns.begin(), t_ns.end(), t);
  if (it == t_ns.begin() || it == t_ns.end()) {
    const size_t i = it == t_ns.begin() ? 0 : t_ns.size() - 1;
    *b_g = gyro[i];
    *b_a = acc[i];
    return;
  }
  const size_t i = static_cast<size_t>(it - t_ns.begin()) - 1;
  const double w = static_cast<double>(t - t_ns[i]) / static_cast<double>(t_ns[i + 1] - t_ns[i]);
  *b_g = (1 - w) * gyro[i] + w * gyro[i + 1];
  *b_a = (1 - w) * acc[i] + w * acc[i + 1];
}

RecordedBiases readEurocStateBiases(const std::string& path) {
  RecordedBiases b;
  std::ifstream f(path, std::ios::binary);
  std::string line;
  while (f && std::getline(f, line)) {
    if (isBlankOrComment(line)) continue;
    const std::vector<std::string_view> fields = splitCsv(line);
    long long t = 0;
    double v[6];
    bool ok = fields.size() == 17 && parseInt(fields[0], &t);
    for (int k = 0; ok && k < 6; ++k) ok = parseDouble(fields[static_cast<size_t>(k) + 11], &v[k]);
    // Not an EuRoC state file (TUM, vicon0, ...) or a bad row: no biases at all rather than a mix
    // (the trajectory reader reports malformed rows).
    if (!ok || (!b.t_ns.empty() && t <= b.t_ns.back())) return RecordedBiases{};
    b.t_ns.push_back(t);
    b.gyro.emplace_back(v[0], v[1], v[2]);
    b.acc.emplace_back(v[3], v[4], v[5]);
  }
  return b;
}

}  // namespace msvio::sim
