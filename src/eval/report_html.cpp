// The self-contained HTML report: inline CSS and SVG only, so it opens with no network.
#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "msvio/eval/report.h"
#include "svg_plot.h"

namespace msvio::eval {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr const char* kAxisColor[3] = {"#d62728", "#2ca02c", "#1f77b4"};
constexpr const char* kAxisName[3] = {"x", "y", "z"};
constexpr const char* kEulerName[3] = {"roll", "pitch", "yaw"};

using svg::line;

/// Trajectory projection onto axes (a, b): ground truth black, aligned estimate red.
std::string trajectoryView(const EvaluationResult& r, int a, int b, const std::string& id, const std::string& title) {
  std::vector<double> gx, gy, ex, ey;
  for (std::size_t i = 0; i < r.aligned.size(); ++i) {
    gx.push_back(r.association.gt[i].pose.p(a));
    gy.push_back(r.association.gt[i].pose.p(b));
    ex.push_back(r.aligned[i].pose.p(a));
    ey.push_back(r.aligned[i].pose.p(b));
  }
  svg::LinePlot p;
  p.id = id;
  p.title = title;
  p.xlabel = fmt::format("{} [m]", kAxisName[a]);
  p.ylabel = fmt::format("{} [m]", kAxisName[b]);
  p.equal_aspect = true;
  p.series.push_back(line(gx, gy, "#000", "ground truth", false));
  p.series.push_back(line(ex, ey, "#d62728", "estimate (aligned)", false));
  return svg::renderLinePlot(p);
}

/// Oblique (cabinet-like) projection of the 3D trajectories.
std::string obliqueView(const EvaluationResult& r) {
  const double c = std::cos(0.6), s = std::sin(0.6);
  auto proj = [&](const Eigen::Vector3d& v, double* u, double* w) {
    *u = v.x() - 0.5 * c * v.y();
    *w = v.z() - 0.5 * s * v.y();
  };
  std::vector<double> gx, gy, ex, ey;
  for (std::size_t i = 0; i < r.aligned.size(); ++i) {
    double u, w;
    proj(r.association.gt[i].pose.p, &u, &w);
    gx.push_back(u);
    gy.push_back(w);
    proj(r.aligned[i].pose.p, &u, &w);
    ex.push_back(u);
    ey.push_back(w);
  }
  svg::LinePlot p;
  p.id = "oblique";
  p.title = "3D view (oblique projection: x right, y into the page, z up)";
  p.xlabel = "x - 0.5 cos(34°) y [m]";
  p.ylabel = "z - 0.5 sin(34°) y [m]";
  p.equal_aspect = true;
  p.series.push_back(line(gx, gy, "#000", "ground truth", false));
  p.series.push_back(line(ex, ey, "#d62728", "estimate (aligned)", false));
  return svg::renderLinePlot(p);
}

/// Velocity (aligned) and bias estimates against the ground truth's, with the estimate's ±3σ
/// (issue 12).
std::string stateSection(const StateComparison& st) {
  const bool has_velocity = !st.velocity.estimate.empty();
  if (!has_velocity && !st.has_biases) return "";
  std::string o = "<h2>Velocity and IMU biases: estimate (±3&#963;) vs ground truth</h2>\n";
  if (!st.has_biases) o += "<p>The ground truth's biases are all zero: not compared.</p>\n";
  o += "<div class=\"plots\">\n";
  const auto draw = [&](const StateBlock& b, const char* name, const char* key, const char* unit) {
    for (int k = 0; k < 3; ++k) {
      svg::EnvelopeSeries s;
      s.t = st.t;
      for (std::size_t i = 0; i < st.t.size(); ++i) {
        s.estimate.push_back(b.estimate[i](k));
        s.truth.push_back(b.truth[i](k));
        s.sigma.push_back(b.sigma[i](k));
      }
      svg::LinePlot p = svg::envelopePlot(s, kAxisColor[k], "estimate", "ground truth");
      p.id = fmt::format("state-{}{}", key, k);
      p.title = fmt::format("{} {} (RMS error {:.3g})", name, kAxisName[k], b.rmse(k));
      p.ylabel = unit;
      o += svg::renderLinePlot(p);
    }
  };
  if (has_velocity) draw(st.velocity, "Velocity (estimate frame, aligned)", "v", "[m/s]");
  if (st.has_biases) {
    draw(st.acc_bias, "Accelerometer bias", "a", "[m/s²]");
    draw(st.gyro_bias, "Gyroscope bias", "w", "[rad/s]");
  }
  return o + "</div>\n";
}

/// How one calibration block is drawn: its name in titles, plot-id key, unit and scale from SI.
struct CalibrationBlockStyle {
  const char* name;
  const char* key;
  const char* unit;
  double scale;
};

/// Per axis of one calibration block: the error (estimate − truth) with ±3σ against the truth, 0.
std::string calibrationBlockPlots(const CameraCalibrationComparison& c, const CalibrationBlock& b, std::size_t camera,
                                  const CalibrationBlockStyle& style) {
  std::string o;
  for (int k = 0; k < b.dof; ++k) {
    svg::EnvelopeSeries s;
    s.t = c.t;
    s.truth.assign(c.t.size(), 0.0);
    for (std::size_t i = 0; i < c.t.size(); ++i) {
      s.estimate.push_back(style.scale * b.error[i](k));
      s.sigma.push_back(style.scale * b.sigma[i](k));
    }
    svg::LinePlot p = svg::envelopePlot(s, b.dof == 1 ? "#9467bd" : kAxisColor[k], "estimate − truth", "truth");
    p.id = fmt::format("calib{}-{}{}", camera, style.key, k);
    p.title = fmt::format("{} {}{} error (RMS {:.3g} {})", c.truth.camera, style.name, b.dof == 1 ? "" : kAxisName[k],
                          style.scale * b.rmse(k), style.unit);
    p.ylabel = fmt::format("[{}]", style.unit);
    o += svg::renderLinePlot(p);
  }
  return o;
}

/// "2.31 / 3 DOF" or "not estimated".
std::string neesText(const CalibrationBlock& b) {
  return b.estimated() ? fmt::format("{:.2f} / {} DOF ({:.0f} % inside the bound)", b.nees.mean, b.dof,
                                     100 * b.nees.fraction_inside)
                       : std::string("not estimated");
}

/// Online calibration against its truth, per camera: errors with ±3σ (issue 12).
std::string calibrationSection(const CalibrationComparison& cal) {
  std::string o = "<h2>Online calibration: estimate (±3&#963;) vs truth</h2>\n";
  for (std::size_t i = 0; i < cal.cameras.size(); ++i) {
    const CameraCalibrationComparison& c = cal.cameras[i];
    o += fmt::format("<p>{}: {} keyframes against {}{}. NEES p {}, &#952; {}, time offset {}.</p>\n",
                     svg::escapeXml(c.truth.camera), c.t.size(), svg::escapeXml(c.truth.source),
                     c.truth.nominal ? " (the nominal calibration, not a truth)" : "", neesText(c.translation),
                     neesText(c.rotation), neesText(c.time_offset));
    o += "<div class=\"plots\">\n";
    o += calibrationBlockPlots(c, c.translation, i, {"p_", "p", "mm", 1e3});
    o += calibrationBlockPlots(c, c.rotation, i, {"θ_", "r", "deg", kRadToDeg});
    o += calibrationBlockPlots(c, c.time_offset, i, {"time offset", "d", "ms", 1e3});
    o += "</div>\n";
  }
  return o;
}

std::string htmlRow(const std::string& k, const std::string& v) {
  return fmt::format("<tr><th>{}</th><td>{}</td></tr>\n", svg::escapeXml(k), svg::escapeXml(v));
}

/// The final stream's source and state over time (thesis 4.4: the states of Fig. 4.7, the source
/// switches of 4.4.2), from msvio run's odometry.csv, with the switch instants dashed.
std::string odometrySection(const EvaluationResult& r) {
  const OdometryTimeline& o = *r.odometry;
  // The report's time axis: seconds since the first associated ground-truth pose (t_gt = t_est +
  // offset), or since the first row without one.
  const Timestamp offset = static_cast<Timestamp>(std::llround(r.time_offset * 1e9));
  const Timestamp t0 = r.association.gt.empty() ? o.t_ns.front() + offset : r.association.gt.front().t_ns;
  auto T = [&](Timestamp t) { return toSec(t + offset - t0); };
  // A step series of the category index of each row: points only where it changes.
  auto steps = [&](const std::vector<std::string>& values, const std::vector<std::string>& names) {
    std::vector<double> x, y;
    double last = -1.0;
    for (size_t i = 0; i < values.size(); ++i) {
      const auto it = std::find(names.begin(), names.end(), values[i]);
      const double v = it == names.end() ? std::nan("") : static_cast<double>(it - names.begin());
      if (i > 0 && !(v == last)) {
        x.push_back(T(o.t_ns[i]));
        y.push_back(last);
      }
      if (i == 0 || !(v == last)) {
        x.push_back(T(o.t_ns[i]));
        y.push_back(v);
      }
      last = v;
    }
    x.push_back(T(o.t_ns.back()));
    y.push_back(last);
    return std::make_pair(x, y);
  };
  auto plot = [&](const char* id, const char* title, const std::vector<std::string>& values,
                  const std::vector<std::string>& names, const char* color) {
    svg::LinePlot p;
    p.id = id;
    p.title = title;
    p.xlabel = "t [s]";
    p.ylabel = "";
    p.height = 220;
    for (size_t k = 0; k < names.size(); ++k) p.y_categories.push_back({static_cast<double>(k), names[k]});
    for (const auto& sw : o.switches) {
      p.series.push_back(line({T(sw.t_ns), T(sw.t_ns)}, {-0.3, names.size() - 0.7}, "#888", "", true, true));
    }
    if (!o.switches.empty()) p.series.back().label = "source switch";
    auto [x, y] = steps(values, names);
    svg::Series s = line(std::move(x), std::move(y), color, "");
    s.width = 2.0;
    s.monotone_x = false;  // a few step points: no min/max decimation
    p.series.push_back(std::move(s));
    return svg::renderLinePlot(p);
  };
  std::string out = fmt::format(
      "<h2>Final stream: source and odometry state over time (thesis 4.4)</h2>\n<p>{} rows of {}, {} source "
      "switch{} (dashed)</p>\n<div class=\"plots\">\n",
      o.t_ns.size(), svg::escapeXml(o.path), o.switches.size(), o.switches.size() == 1 ? "" : "es");
  out += plot("odom-source", "Active source", o.source, odometrySourceNames(), "#1f77b4");
  out += plot("odom-state", "Odometry state (4.4.1)", o.state, odometryStateNames(), "#d62728");
  out += "</div>\n";
  return out;
}

/// Selected (red) and tracked-but-ignored (blue) features of a few keyframes, one plot per camera
/// (thesis Figs. 6.7-6.8), from msvio run's selection.csv: kMaxKeyframes keyframes evenly spread
/// over the run.
std::string selectionSection(const EvaluationResult& r) {
  constexpr size_t kMaxKeyframes = 4;
  const SelectionFeatures& sf = *r.selection;
  // The report's time axis (as odometrySection): seconds since the first associated ground-truth
  // pose, or since the file's first keyframe.
  const Timestamp offset = static_cast<Timestamp>(std::llround(r.time_offset * 1e9));
  const Timestamp t0 = r.association.gt.empty() ? sf.keyframes.front().t_ns + offset : r.association.gt.front().t_ns;
  std::vector<size_t> shown;
  const size_t n = sf.keyframes.size();
  for (size_t j = 0; j < std::min(n, kMaxKeyframes); ++j) {
    const size_t k = n <= kMaxKeyframes ? j : (j * (n - 1)) / (kMaxKeyframes - 1);
    if (shown.empty() || shown.back() != k) shown.push_back(k);
  }
  // One image frame per camera: the pixel range of all its features over the run.
  std::vector<double> umax(static_cast<size_t>(sf.cameras), 1.0), vmax(static_cast<size_t>(sf.cameras), 1.0);
  for (const auto& kf : sf.keyframes) {
    for (const auto& f : kf.features) {
      umax[static_cast<size_t>(f.camera)] = std::max(umax[static_cast<size_t>(f.camera)], f.u);
      vmax[static_cast<size_t>(f.camera)] = std::max(vmax[static_cast<size_t>(f.camera)], f.v);
    }
  }
  std::string o = fmt::format(
      "<h2>Selected (red) vs ignored (blue) features (thesis Figs. 6.7-6.8)</h2>\n<p>{} keyframes in {}; "
      "shown: {} of them, each camera's tracked features in the keyframe image</p>\n",
      n, svg::escapeXml(sf.path), shown.size());
  for (const size_t k : shown) {
    const auto& kf = sf.keyframes[k];
    o += "<div class=\"plots\">\n";
    for (int c = 0; c < sf.cameras; ++c) {
      std::vector<double> su, sv, iu, iv;
      for (const auto& f : kf.features) {
        if (f.camera != c) continue;
        (f.selected ? su : iu).push_back(f.u);
        (f.selected ? sv : iv).push_back(f.v);
      }
      svg::LinePlot p;
      p.id = fmt::format("sel-{}-{}", k, c);
      p.title = fmt::format("t = {:.2f} s, camera {}: {} selected, {} ignored", toSec(kf.t_ns + offset - t0), c, su.size(),
                            iu.size());
      p.xlabel = "u [px]";
      p.ylabel = "v [px]";
      p.y_down = true;
      p.x_lo = 0.0;
      p.x_hi = umax[static_cast<size_t>(c)];
      p.y_lo = 0.0;
      p.y_hi = vmax[static_cast<size_t>(c)];
      p.width = 420;
      p.height = 300;
      svg::Series ignored = line(std::move(iu), std::move(iv), "#1f77b4", "ignored");
      ignored.marker_radius = 2.0;
      svg::Series selected = line(std::move(su), std::move(sv), "#d62728", "selected");
      selected.marker_radius = 2.5;
      p.series.push_back(std::move(ignored));
      p.series.push_back(std::move(selected));
      o += svg::renderLinePlot(p);
    }
    o += "</div>\n";
  }
  return o;
}

}  // namespace

std::string toHtml(const EvaluationResult& r, const ReportInputs& in) {
  const PoseErrorSeries& s = r.series;
  std::string o;
  o += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  o += fmt::format("<title>{}</title>\n", svg::escapeXml(in.title));
  o += "<style>body{font-family:sans-serif;margin:20px;max-width:1200px;color:#222}"
       "h1{font-size:20px}h2{font-size:16px;margin-top:28px;border-bottom:1px solid #ccc}"
       "table{border-collapse:collapse;font-size:13px}th,td{border:1px solid #ccc;padding:3px 8px;text-align:left}"
       "pre{background:#f6f6f6;padding:10px;font-size:12px;overflow-x:auto}"
       ".plots{display:flex;flex-wrap:wrap;gap:8px}.plots svg{border:1px solid #ddd}"
       ".note{color:#8a5a00}</style>\n</head>\n<body>\n";
  o += fmt::format("<h1>{}</h1>\n", svg::escapeXml(in.title));
  o += "<table>\n";
  o += htmlRow("estimate", in.est_path);
  o += htmlRow("ground truth", fmt::format("{} ({})", in.gt_path, r.gt_format));
  if (!in.cov_path.empty()) o += htmlRow("covariance", in.cov_path);
  if (!in.states_path.empty()) o += htmlRow("states", in.states_path);
  if (!in.calibration.csv_path.empty()) o += htmlRow("online calibration", in.calibration.csv_path);
  o += htmlRow("pose pairs", fmt::format("{} of {} estimate poses", r.association.est.size(), r.est_poses));
  o += htmlRow("time offset", r.time_offset_estimate
                                  ? fmt::format("{:+.6f} s (estimated, correlation {:.3f})", r.time_offset,
                                                r.time_offset_estimate->correlation)
                                  : fmt::format("{:+.6f} s (given)", r.time_offset));
  o += htmlRow("alignment", fmt::format("{}: yaw {:+.3f}°, t = [{:.3f}, {:.3f}, {:.3f}] m, scale {:.6f}",
                                        r.alignment.method, r.alignment.yaw * kRadToDeg, r.alignment.t.x(),
                                        r.alignment.t.y(), r.alignment.t.z(), r.alignment.scale));
  o += htmlRow("ATE position (H.13)", fmt::format("{:.4f} m RMSE (max {:.4f} m)", r.ate.translation.rmse,
                                                  r.ate.translation.max));
  if (r.ate.has_rotation) {
    o += htmlRow("ATE rotation (H.14)", fmt::format("{:.4f}° RMSE (max {:.4f}°)", r.ate.rotation.rmse, r.ate.rotation.max));
  }
  o += htmlRow("final drift (H.4.2)", fmt::format("{:.4f} m over {:.3f} m = {:.3f} %", r.drift.final_drift,
                                                  r.drift.gt_path_length, r.drift.drift_percent));
  if (r.consistency) {
    // The mean's interval with the block's effective number of independent poses (statistics.h).
    const auto effective = [](const NeesResult& n) {
      return fmt::format("; one consistent run of N_eff = {:.1f} independent poses: {:.2f} .. {:.2f}", n.effective_count,
                         n.mean_lower_effective, n.mean_upper_effective);
    };
    o += htmlRow("NEES position (3 DOF)", fmt::format("mean {:.3f}, {:.1f} % inside the {:.0f} % bound{}",
                                                      r.consistency->position.mean,
                                                      100 * r.consistency->position.fraction_inside,
                                                      100 * r.options.consistency.confidence,
                                                      effective(r.consistency->position)));
    if (r.consistency->yaw.count > 0) {
      o += htmlRow("NEES yaw (1 DOF)", fmt::format("mean {:.3f}, {:.1f} % inside the bound{}", r.consistency->yaw.mean,
                                                   100 * r.consistency->yaw.fraction_inside,
                                                   effective(r.consistency->yaw)));
      o += htmlRow("NEES tilt (roll, pitch; 2 DOF)",
                   fmt::format("mean {:.3f}, {:.1f} % inside the bound{}", r.consistency->tilt.mean,
                               100 * r.consistency->tilt.fraction_inside, effective(r.consistency->tilt)));
    }
  }
  o += "</table>\n";
  for (const auto& n : r.notes) o += fmt::format("<p class=\"note\">note: {}</p>\n", svg::escapeXml(n));

  o += "<h2>Trajectory</h2>\n<div class=\"plots\">\n";
  o += trajectoryView(r, 0, 1, "top", "Top view (x-y)");
  o += obliqueView(r);
  o += trajectoryView(r, 0, 2, "side-xz", "Side view (x-z)");
  o += trajectoryView(r, 1, 2, "side-yz", "Side view (y-z)");
  o += "</div>\n";

  o += "<h2>Absolute error over time</h2>\n<div class=\"plots\">\n";
  {
    svg::LinePlot p;
    p.id = "pos-err";
    p.title = "Position error p_al - p_gt";
    p.xlabel = "t [s]";
    p.ylabel = "[m]";
    p.series.push_back(line(s.t, s.position_error_norm, "#000", "norm"));
    for (int k = 0; k < 3; ++k) {
      std::vector<double> y(s.t.size());
      for (std::size_t i = 0; i < y.size(); ++i) y[i] = s.position_error[i](k);
      p.series.push_back(line(s.t, y, kAxisColor[k], kAxisName[k]));
    }
    o += svg::renderLinePlot(p);
  }
  if (!s.rotation_error.empty()) {
    svg::LinePlot p;
    p.id = "rot-err";
    p.title = "Rotation error (angle of R_gt^T R_al, and ZYX Euler)";
    p.xlabel = "t [s]";
    p.ylabel = "[deg]";
    p.series.push_back(line(s.t, s.rotation_error, "#000", "angle"));
    for (int k = 0; k < 3; ++k) {
      std::vector<double> y(s.t.size());
      for (std::size_t i = 0; i < y.size(); ++i) y[i] = s.euler_error[i](k);
      p.series.push_back(line(s.t, y, kAxisColor[k], kEulerName[k]));
    }
    o += svg::renderLinePlot(p);
  }
  o += "</div>\n";

  if (r.consistency) {
    const ConsistencyResult& c = *r.consistency;
    o += "<h2>Consistency: 3&#963; envelopes vs absolute error (thesis Figs. 3.7b, 3.9b)</h2>\n<div class=\"plots\">\n";
    std::vector<double> t(c.matched);
    for (std::size_t m = 0; m < c.matched; ++m) t[m] = s.t[c.pose_index[m]];
    for (int k = 0; k < 3; ++k) {
      std::vector<double> err(c.matched), env(c.matched);
      for (std::size_t m = 0; m < c.matched; ++m) {
        err[m] = std::fabs(s.position_error[c.pose_index[m]](k));
        env[m] = 3.0 * c.sigma_position[m](k);
      }
      svg::LinePlot p;
      p.id = fmt::format("env-p{}", k);
      p.title = fmt::format("Position {}: |error| vs 3σ", kAxisName[k]);
      p.xlabel = "t [s]";
      p.ylabel = "[m]";
      p.y_from_zero = true;
      p.width = 390;
      p.height = 260;
      p.series.push_back(line(t, err, "#000", "|p_al - p_gt|"));
      p.series.push_back(line(t, env, "#d62728", "3σ"));
      o += svg::renderLinePlot(p);
    }
    if (!s.euler_error.empty()) {
      for (int k = 0; k < 3; ++k) {
        std::vector<double> err(c.matched), env(c.matched);
        for (std::size_t m = 0; m < c.matched; ++m) {
          err[m] = std::fabs(s.euler_error[c.pose_index[m]](k));
          env[m] = 3.0 * c.sigma_euler[m](k) * kRadToDeg;
        }
        svg::LinePlot p;
        p.id = fmt::format("env-r{}", k);
        p.title = fmt::format("{}: |error| vs 3σ", kEulerName[k]);
        p.xlabel = "t [s]";
        p.ylabel = "[deg]";
        p.y_from_zero = true;
        p.width = 390;
        p.height = 260;
        p.series.push_back(line(t, err, "#000", "|euler_al - euler_gt|"));
        p.series.push_back(line(t, env, "#d62728", "3σ"));
        o += svg::renderLinePlot(p);
      }
    }
    for (const auto* block : {&c.position, &c.yaw}) {
      if (block->count == 0) continue;
      svg::LinePlot p;
      p.id = fmt::format("nees{}", block->dof);
      p.title = fmt::format("NEES {} ({} DOF), mean {:.2f}", block == &c.position ? "position" : "yaw", block->dof,
                            block->mean);
      p.xlabel = "t [s]";
      p.ylabel = "NEES [-]";
      p.y_from_zero = true;
      // Keep early spikes (tiny initial covariance) from flattening the rest of the plot.
      std::vector<double> finite;
      for (double v : block->values) {
        if (std::isfinite(v)) finite.push_back(v);
      }
      const ErrorStats st = computeStats(finite);
      p.y_cap = std::max(2.5 * block->bound, 1.5 * st.q3 + 3.0 * (st.q3 - st.q1));
      p.series.push_back(line(t, block->values, "#000", "NEES"));
      p.series.push_back(line({t.front(), t.back()}, {block->bound, block->bound}, "#d62728",
                              fmt::format("χ² {:.0f} % bound", 100 * r.options.consistency.confidence), true, true));
      p.series.push_back(line({t.front(), t.back()}, {double(block->dof), double(block->dof)}, "#1f77b4", "DOF",
                              true, true));
      o += svg::renderLinePlot(p);
    }
    o += "</div>\n";
  }

  if (r.states) o += stateSection(*r.states);
  if (r.calibration) o += calibrationSection(*r.calibration);
  if (r.odometry) o += odometrySection(r);
  if (r.selection) o += selectionSection(r);

  o += "<h2>Relative pose error</h2>\n<div class=\"plots\">\n";
  {
    std::vector<svg::Box> bt, br, bm;
    for (const auto& seg : r.rpe) {
      if (seg.pairs == 0) continue;
      const std::string label = fmt::format("{:.2f} m", seg.length);
      const auto& a = seg.translation_percent;
      bt.push_back({label, a.min, a.q1, a.median, a.q3, a.max});
      const auto& m = seg.translation;
      bm.push_back({label, m.min, m.q1, m.median, m.q3, m.max});
      if (seg.rotation.count > 0) {
        const auto& b = seg.rotation_per_m;
        br.push_back({label, b.min, b.q1, b.median, b.q3, b.max});
      }
    }
    o += svg::renderBoxPlot("RPE translation", "[%] of length", bt);
    o += svg::renderBoxPlot("RPE translation", "[m]", bm);
    if (!br.empty()) o += svg::renderBoxPlot("RPE rotation", "[deg/m]", br);
  }
  o += "</div>\n";
  o += "<h2>Summary table</h2>\n<pre>" + svg::escapeXml(formatTable(r)) + "</pre>\n";
  o += "<p>Generated by msvio eval. Metrics and conventions: docs/eval.md (thesis Appendix H).</p>\n";
  o += "</body>\n</html>\n";
  return o;
}

}  // namespace msvio::eval
