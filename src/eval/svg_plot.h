#pragma once
// Internal: minimal inline-SVG line and box plots for the HTML report (no scripts, no fonts
// beyond the browser default), so that the report opens offline.

#include <string>
#include <utility>
#include <vector>

namespace msvio::eval::svg {

struct Series {
  std::vector<double> x;
  std::vector<double> y;
  std::string color = "#000";
  std::string label;
  double width = 1.2;
  bool dashed = false;
  bool monotone_x = true;  ///< time series: decimate by min/max buckets; else by stride
  /// > 0: a dot of this radius [px] per point, no line and no decimation (scatter plots).
  double marker_radius = 0.0;
};

struct LinePlot {
  std::string id = "plot";  ///< unique within a report (names the SVG clip path)
  std::string title;
  std::string xlabel;
  std::string ylabel;
  bool equal_aspect = false;  ///< same metres per pixel on both axes (trajectory views)
  bool y_from_zero = false;   ///< include y = 0 in the range
  double y_cap = 0.0;         ///< > 0: clip the y range at this value (outliers leave the frame)
  /// Non-empty: categorical y axis, a tick and a label at each (value, name) instead of numbers.
  std::vector<std::pair<double, std::string>> y_categories;
  bool y_down = false;  ///< y grows downwards (image rows)
  /// hi > lo: fixed axis ranges instead of the data's (e.g. the image size).
  double x_lo = 0.0, x_hi = 0.0, y_lo = 0.0, y_hi = 0.0;
  double width = 560;
  double height = 340;
  std::vector<Series> series;
};

struct Box {
  std::string label;
  double min = 0, q1 = 0, median = 0, q3 = 0, max = 0;
};

/// A series of points (x, y) drawn in `color`, named `label` in the legend (empty: not listed).
Series line(std::vector<double> x, std::vector<double> y, const char* color, std::string label, bool monotone = true,
            bool dashed = false);

/// One axis of an estimate over time with its σ, and the truth at the same times.
struct EnvelopeSeries {
  std::vector<double> t, estimate, truth, sigma;
};

/// The report's "estimate (±3σ) vs truth" plot (IMU biases, online calibration): the truth in
/// black, the estimate in `color` with its ±3σ band dashed (no band where σ is not finite; none
/// at all when no σ is positive). The caller sets id, title and axis labels.
LinePlot envelopePlot(const EnvelopeSeries& s, const char* color, const std::string& estimate_label,
                      const std::string& truth_label);

/// Renders a line plot as an <svg> element.
std::string renderLinePlot(const LinePlot& plot);

/// Renders box plots (whiskers at min/max) as an <svg> element.
std::string renderBoxPlot(const std::string& title, const std::string& ylabel, const std::vector<Box>& boxes,
                          double width = 560, double height = 300);

/// Escapes &, <, > and quotes for HTML/SVG text.
std::string escapeXml(const std::string& s);

/// Reduces a series to at most ~max_points points (min/max per bucket for monotone x).
Series decimate(const Series& s, std::size_t max_points);

}  // namespace msvio::eval::svg
