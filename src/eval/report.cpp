#include "msvio/eval/report.h"

#include <cmath>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "msvio/core/so3.h"
#include "svg_plot.h"

namespace msvio::eval {
namespace {

using Json = nlohmann::ordered_json;
constexpr double kRadToDeg = 180.0 / M_PI;

Json statsJson(const ErrorStats& s) {
  return Json{{"count", s.count}, {"rmse", s.rmse},     {"mean", s.mean}, {"median", s.median}, {"std", s.std},
              {"min", s.min},     {"max", s.max},       {"q1", s.q1},     {"q3", s.q3}};
}

Json vec3Json(const Eigen::Vector3d& v) { return Json::array({v.x(), v.y(), v.z()}); }

Json neesJson(const NeesResult& n, bool include_series) {
  Json j{{"dof", n.dof},
         {"count", n.count},
         {"mean", n.mean},
         {"median", n.median},
         {"bound", n.bound},
         {"fraction_inside", n.fraction_inside},
         {"mean_interval", Json::array({n.mean_lower, n.mean_upper})},
         {"effective_count", n.effective_count},
         {"mean_interval_effective", Json::array({n.mean_lower_effective, n.mean_upper_effective})}};
  if (include_series) {
    Json v = Json::array();
    for (double x : n.values) v.push_back(std::isfinite(x) ? Json(x) : Json(nullptr));
    j["values"] = std::move(v);
  }
  return j;
}

std::string alignmentText(const Alignment& a) {
  return fmt::format("{} (yaw {:+.4f} deg, t [{:.4f}, {:.4f}, {:.4f}] m{}, from {} pose pairs)", a.method,
                     a.yaw * kRadToDeg, a.t.x(), a.t.y(), a.t.z(),
                     a.method == "sim3" ? fmt::format(", scale {:.6f}", a.scale) : "", a.num_used);
}

std::string offsetText(const EvaluationResult& r) {
  if (r.time_offset_estimate) {
    return fmt::format("{:+.6f} s (estimated from {}, correlation {:.3f})", r.time_offset,
                       r.time_offset_estimate->signal, r.time_offset_estimate->correlation);
  }
  return fmt::format("{:+.6f} s (given)", r.time_offset);
}

std::string overlapText(const EvaluationResult& r) {
  const Association& a = r.association;
  return fmt::format("{} of {} estimate poses used, over {:.3f} s (dropped: {} before, {} after the ground truth, {} "
                     "in gaps)",
                     a.est.size(), r.est_poses, a.gt.empty() ? 0.0 : toSec(a.gt.back().t_ns - a.gt.front().t_ns),
                     a.dropped_before,
                     a.dropped_after, a.dropped_gap);
}

/// The first `dof` axes of v·scale, 8 characters each, blank-padded to three ("-" for NaN).
std::string axesText(const Eigen::Vector3d& v, int dof, double scale) {
  std::string o;
  for (int k = 0; k < 3; ++k) {
    if (k >= dof) {
      o += fmt::format("{:>8}", "");
    } else if (std::isfinite(v(k))) {
      o += fmt::format("{:>8.3f}", scale * v(k));
    } else {
      o += fmt::format("{:>8}", "-");
    }
  }
  return o;
}

void calibrationRow(std::string& o, const char* name, const CalibrationBlock& b, double scale) {
  const std::string nees = b.estimated() ? fmt::format("{:.2f}/{}", b.nees.mean, b.dof) : "not estimated";
  o += fmt::format("  {:<11}{}{}{}{}{:>15}\n", name, axesText(b.final_error, b.dof, scale),
                   axesText(b.final_sigma, b.dof, scale), axesText(b.final_normalized, b.dof, 1.0),
                   axesText(b.rmse, b.dof, scale), nees);
}

/// Per camera: final error, final σ, final error/σ, RMSE and the NEES of p [mm], θ [deg], d [ms].
std::string calibrationTable(const CalibrationComparison& cal) {
  std::string o = "\nOnline calibration vs truth (error = estimate - truth; NEES with the file's per-axis sigma)\n";
  o += fmt::format("  {:<11}{:>24}{:>24}{:>24}{:>24}{:>15}\n", "block", "final error x y z", "final sigma x y z",
                   "final error/sigma", "rmse x y z", "NEES mean/dof");
  for (const CameraCalibrationComparison& c : cal.cameras) {
    o += fmt::format("{}: {} keyframes, truth {}{}\n", c.truth.camera, c.t.size(), c.truth.source,
                     c.truth.nominal ? " (nominal, not a truth)" : "");
    calibrationRow(o, "p [mm]", c.translation, 1e3);
    calibrationRow(o, "theta [deg]", c.rotation, kRadToDeg);
    calibrationRow(o, "d [ms]", c.time_offset, 1e3);
  }
  return o;
}

/// A value, or null when it is not finite (a block or axis without σ).
Json number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

/// The first `dof` axes of v·scale: an array, or a number for one DOF.
Json axesJson(const Eigen::Vector3d& v, int dof, double scale) {
  if (dof == 1) return number(scale * v.x());
  Json a = Json::array();
  for (int k = 0; k < dof; ++k) a.push_back(number(scale * v(k)));
  return a;
}

Json calibrationBlockJson(const CalibrationBlock& b, double scale, bool include_series) {
  Json j{{"estimated", b.estimated()},
         {"final_error", axesJson(b.final_error, b.dof, scale)},
         {"final_sigma", axesJson(b.final_sigma, b.dof, scale)},
         {"final_error_over_sigma", axesJson(b.final_normalized, b.dof, 1.0)},
         {"rmse", axesJson(b.rmse, b.dof, scale)},
         {"nees", neesJson(b.nees, include_series)}};
  if (include_series) {
    Json e = Json::array(), s = Json::array();
    for (std::size_t i = 0; i < b.error.size(); ++i) {
      e.push_back(axesJson(b.error[i], b.dof, scale));
      s.push_back(axesJson(b.sigma[i], b.dof, scale));
    }
    j["series"] = {{"error", e}, {"sigma", s}};
  }
  return j;
}

/// One entry per compared camera: p [m] (IMU frame), θ [deg] (camera axes), d [ms].
Json calibrationJson(const CalibrationComparison& cal, bool include_series) {
  Json cameras = Json::array();
  for (const CameraCalibrationComparison& c : cal.cameras) {
    Json j{{"camera", c.truth.camera},
           {"truth", c.truth.source},
           {"truth_is_nominal", c.truth.nominal},
           {"keyframes", c.t.size()},
           {"translation_m", calibrationBlockJson(c.translation, 1.0, include_series)},
           {"rotation_deg", calibrationBlockJson(c.rotation, kRadToDeg, include_series)},
           {"time_offset_ms", calibrationBlockJson(c.time_offset, 1e3, include_series)}};
    if (include_series) j["t_s"] = c.t;
    cameras.push_back(std::move(j));
  }
  return cameras;
}

}  // namespace

std::string formatTable(const EvaluationResult& r) {
  std::string o;
  o += fmt::format("time offset   : {}\n", offsetText(r));
  o += fmt::format("association   : {}\n", overlapText(r));
  if (r.reference_gravity) {
    o += fmt::format("reference     : levelled by the IMU's gravity (tilt {:.3f} deg, 1 sigma {:.3f} deg)\n",
                     r.reference_gravity->tilt_deg, r.reference_gravity->tilt_sigma_deg);
  }
  o += fmt::format("alignment     : {}\n", alignmentText(r.alignment));
  o += fmt::format("\n{:<16}{:>11}{:>11}{:>11}{:>11}{:>11}{:>11}\n", "ATE", "rmse", "mean", "median", "std", "min",
                   "max");
  auto row = [&](const char* name, const ErrorStats& s) {
    o += fmt::format("{:<16}{:>11.5f}{:>11.5f}{:>11.5f}{:>11.5f}{:>11.5f}{:>11.5f}\n", name, s.rmse, s.mean, s.median,
                     s.std, s.min, s.max);
  };
  row("position [m]", r.ate.translation);
  if (r.ate.has_rotation) row("rotation [deg]", r.ate.rotation);
  o += fmt::format("\nfinal drift   : {:.4f} m over a {:.3f} m ground-truth path = {:.3f} % (estimate path {:.3f} m)\n",
                   r.drift.final_drift, r.drift.gt_path_length, r.drift.drift_percent, r.drift.est_path_length);
  o += fmt::format("\nRPE (E = (T_gt,i^-1 T_gt,j)^-1 (T_al,i^-1 T_al,j) over sub-trajectories of length d)\n");
  o += fmt::format("{:<10}{:>8}{:>15}{:>15}{:>15}{:>15}{:>17}\n", "d [m]", "pairs", "trans rmse[m]", "trans med[%]",
                   "trans mean[%]", "rot med[deg]", "rot mean[deg/m]");
  for (const auto& s : r.rpe) {
    o += fmt::format("{:<10.3f}{:>8}{:>15.5f}{:>15.4f}{:>15.4f}{:>15.4f}{:>17.5f}\n", s.length, s.pairs,
                     s.translation.rmse, s.translation_percent.median, s.translation_percent.mean, s.rotation.median,
                     s.rotation_per_m.mean);
  }
  if (r.consistency) {
    const ConsistencyResult& c = *r.consistency;
    o += fmt::format("\nNEES ({} poses with covariance, {} without)\n", c.matched, c.unmatched);
    o += fmt::format("{:<12}{:>5}{:>10}{:>10}{:>10}{:>10}{:>24}{:>8}{:>22}\n", "block", "dof", "mean", "median", "bound",
                     "inside", "mean interval", "N_eff", "interval with N_eff");
    auto nees = [&](const char* name, const NeesResult& n) {
      if (n.count == 0) return;
      o += fmt::format("{:<12}{:>5}{:>10.3f}{:>10.3f}{:>10.3f}{:>9.1f}%{:>11.3f} .. {:<10.3f}{:>8.1f}{:>10.3f} .. {:<10.3f}\n",
                       name, n.dof, n.mean, n.median, n.bound, 100.0 * n.fraction_inside, n.mean_lower, n.mean_upper,
                       n.effective_count, n.mean_lower_effective, n.mean_upper_effective);
    };
    nees("position", c.position);
    nees("yaw", c.yaw);
    nees("tilt", c.tilt);
    nees("rotation", c.rotation);
    nees("pose", c.pose);
  }
  if (r.states) {
    const StateComparison& s = *r.states;
    o += fmt::format("\nStates ({} matched; NEES with the file's per-axis sigma)\n", s.t.size());
    o += fmt::format("{:<12}{:>30}{:>12}\n", "block", "rmse x y z", "NEES");
    if (s.has_biases) {
      o += fmt::format("{:<12}{:>10.4f}{:>10.4f}{:>10.4f}{:>9.2f}/3  [m/s^2]\n", "acc bias", s.acc_bias.rmse.x(),
                       s.acc_bias.rmse.y(), s.acc_bias.rmse.z(), s.acc_bias.nees_diagonal);
      o += fmt::format("{:<12}{:>10.5f}{:>10.5f}{:>10.5f}{:>9.2f}/3  [rad/s]\n", "gyro bias", s.gyro_bias.rmse.x(),
                       s.gyro_bias.rmse.y(), s.gyro_bias.rmse.z(), s.gyro_bias.nees_diagonal);
    } else {
      o += "biases      not compared: every bias of the ground truth is zero\n";
    }
    if (!s.velocity.estimate.empty()) {
      o += fmt::format("{:<12}{:>10.4f}{:>10.4f}{:>10.4f}{:>9.2f}/3  [m/s]  (aligned)\n", "velocity",
                       s.velocity.rmse.x(), s.velocity.rmse.y(), s.velocity.rmse.z(), s.velocity.nees_diagonal);
    }
    o += fmt::format("{:<12}{:>10.4f}{:>20}{:>9.2f}/1  [m/s]\n", "speed", s.speed.rmse.x(), "", s.speed.nees_diagonal);
  }
  if (r.calibration) o += calibrationTable(*r.calibration);
  for (const auto& n : r.notes) o += "note: " + n + "\n";
  return o;
}

std::string toJson(const EvaluationResult& r, const ReportInputs& in, bool include_series) {
  Json j;
  j["inputs"] = {{"estimate", in.est_path}, {"ground_truth", in.gt_path}, {"covariance", in.cov_path}, {"states", in.states_path},
                 {"calibration", in.calibration.csv_path}, {"calibration_truth", in.calibration.truth_files},
                 {"calibration_dataset", in.calibration.dataset_path},
                 {"ground_truth_format", r.gt_format}, {"estimate_poses", r.est_poses},
                 {"ground_truth_poses", r.gt_poses}};
  const EvalOptions& op = r.options;
  j["options"] = {
      {"time_offset", {{"mode", op.time_offset.mode}, {"offset", op.time_offset.offset},
                       {"search_range", op.time_offset.search_range}, {"resample_rate", op.time_offset.resample_rate},
                       {"smoothing_sigma", op.time_offset.smoothing_sigma},
                       {"derivative_interval", op.time_offset.derivative_interval}, {"signal", op.time_offset.signal}}},
      {"association", {{"interpolation", op.association.interpolation}, {"max_gt_gap", op.association.max_gt_gap}}},
      {"alignment", {{"method", op.alignment.method}, {"subset", op.alignment.subset},
                     {"first_duration", op.alignment.first_duration}, {"even_count", op.alignment.even_count}}},
      {"rpe", {{"lengths", op.rpe.lengths}, {"length_fractions", op.rpe.length_fractions}, {"stride", op.rpe.stride}}},
      {"consistency", {{"confidence", op.consistency.confidence},
                       {"stamp_tolerance", op.consistency.stamp_tolerance}}}};
  Json to{{"offset", r.time_offset}, {"estimated", r.time_offset_estimate.has_value()}};
  if (r.time_offset_estimate) {
    to["cost"] = r.time_offset_estimate->cost;
    to["correlation"] = r.time_offset_estimate->correlation;
    to["overlap_samples"] = r.time_offset_estimate->overlap_samples;
    to["signal"] = r.time_offset_estimate->signal;
  }
  j["time_offset"] = to;
  const Association& a = r.association;
  j["association"] = {{"pairs", a.est.size()},
                      {"overlap_begin", toSec(a.overlap_begin_ns)},
                      {"overlap_end", toSec(a.overlap_end_ns)},
                      {"dropped_before", a.dropped_before},
                      {"dropped_after", a.dropped_after},
                      {"dropped_gap", a.dropped_gap},
                      {"gt_has_rotation", a.gt_has_rotation}};
  Json R = Json::array();
  for (int i = 0; i < 3; ++i) R.push_back(Json::array({r.alignment.R(i, 0), r.alignment.R(i, 1), r.alignment.R(i, 2)}));
  j["alignment"] = {{"method", r.alignment.method}, {"scale", r.alignment.scale}, {"yaw_deg", r.alignment.yaw * kRadToDeg},
                    {"rotation", R}, {"translation", vec3Json(r.alignment.t)}, {"pairs_used", r.alignment.num_used}};
  if (r.reference_gravity) {
    const ReferenceGravity& g = *r.reference_gravity;
    j["reference_gravity"] = {{"gravity", vec3Json(g.gravity)},       {"acc_bias", vec3Json(g.acc_bias)},
                              {"tilt_deg", g.tilt_deg},               {"tilt_sigma_deg", g.tilt_sigma_deg},
                              {"residual_rms_m", g.residual_rms},     {"windows", g.windows}};
  }
  j["ate"] = {{"position_m", statsJson(r.ate.translation)}};
  if (r.ate.has_rotation) j["ate"]["rotation_deg"] = statsJson(r.ate.rotation);
  j["drift"] = {{"final_error_m", vec3Json(r.drift.final_error)}, {"final_drift_m", r.drift.final_drift},
                {"gt_path_length_m", r.drift.gt_path_length}, {"est_path_length_m", r.drift.est_path_length},
                {"drift_percent", r.drift.drift_percent}};
  Json rpe = Json::array();
  for (const auto& s : r.rpe) {
    rpe.push_back({{"length_m", s.length}, {"fraction", s.fraction}, {"pairs", s.pairs},
                   {"translation_m", statsJson(s.translation)}, {"translation_percent", statsJson(s.translation_percent)},
                   {"rotation_deg", statsJson(s.rotation)}, {"rotation_deg_per_m", statsJson(s.rotation_per_m)}});
  }
  j["rpe"] = rpe;
  if (r.states) {
    const auto block = [](const StateBlock& b) {
      return Json{{"rmse", {b.rmse.x(), b.rmse.y(), b.rmse.z()}}, {"nees_diagonal", b.nees_diagonal},
                  {"nees_count", b.nees_count}};
    };
    Json sj{{"matched", r.states->t.size()}, {"has_biases", r.states->has_biases}, {"speed", block(r.states->speed)}};
    if (r.states->has_biases) {
      sj["acc_bias"] = block(r.states->acc_bias);
      sj["gyro_bias"] = block(r.states->gyro_bias);
    }
    if (!r.states->velocity.estimate.empty()) sj["velocity"] = block(r.states->velocity);
    sj["speed"]["rmse"] = r.states->speed.rmse.x();
    j["states"] = sj;
  }
  if (r.calibration) j["calibration"] = calibrationJson(*r.calibration, include_series);
  if (r.odometry) {
    // The final stream's source switches and the time in each state (IMU clock).
    const OdometryTimeline& o = *r.odometry;
    Json sw = Json::array();
    for (const auto& x : o.switches) sw.push_back({{"t_ns", x.t_ns}, {"from", x.from}, {"to", x.to}});
    Json in_state = Json::object();
    for (size_t i = 0; i + 1 < o.t_ns.size(); ++i) {
      const double dt = toSec(o.t_ns[i + 1] - o.t_ns[i]);
      in_state[o.state[i]] = in_state.value(o.state[i], 0.0) + dt;
    }
    j["odometry"] = {{"path", o.path}, {"rows", o.t_ns.size()}, {"switches", sw}, {"time_in_state_s", in_state}};
  }
  if (r.consistency) {
    const ConsistencyResult& c = *r.consistency;
    Json cj{{"matched", c.matched}, {"unmatched", c.unmatched}, {"position", neesJson(c.position, include_series)}};
    if (c.yaw.dof > 0) {
      cj["yaw"] = neesJson(c.yaw, include_series);
      cj["tilt"] = neesJson(c.tilt, include_series);
      cj["rotation"] = neesJson(c.rotation, include_series);
      cj["pose"] = neesJson(c.pose, include_series);
    }
    if (include_series) {
      Json sp = Json::array(), se = Json::array(), idx = Json::array();  // consistency series
      for (std::size_t i = 0; i < c.matched; ++i) {
        idx.push_back(c.pose_index[i]);
        sp.push_back(vec3Json(c.sigma_position[i]));
        se.push_back(vec3Json(c.sigma_euler[i] * kRadToDeg));
      }
      cj["series"] = {{"pose_index", idx}, {"sigma_position_m", sp}, {"sigma_euler_deg", se}};
    }
    j["consistency"] = cj;
  }
  j["notes"] = r.notes;
  if (include_series) {
    const PoseErrorSeries& s = r.series;
    Json t = Json::array(), stamp = Json::array(), pe = Json::array(), rot = Json::array(), eul = Json::array();
    Json pal = Json::array(), pgt = Json::array();
    for (std::size_t i = 0; i < s.t.size(); ++i) {
      stamp.push_back(toSec(a.gt[i].t_ns));
      t.push_back(s.t[i]);
      pe.push_back(vec3Json(s.position_error[i]));
      pal.push_back(vec3Json(r.aligned[i].pose.p));
      pgt.push_back(vec3Json(a.gt[i].pose.p));
      if (!s.rotation_error.empty()) {
        rot.push_back(s.rotation_error[i]);
        eul.push_back(vec3Json(s.euler_error[i]));
      }
    }
    j["series"] = {{"stamp_s", stamp}, {"t_s", t}, {"position_aligned_m", pal}, {"position_gt_m", pgt},
                   {"position_error_m", pe}, {"rotation_error_deg", rot}, {"euler_error_deg", eul}};
  }
  return j.dump(1);
}

Status writeTextFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return Status::Errorf("{}: cannot open for writing", path);
  out << text;
  out.flush();
  if (!out) return Status::Errorf("{}: write failed", path);
  return Status::Ok();
}

}  // namespace msvio::eval
