#include "svg_plot.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace msvio::eval::svg {
namespace {

constexpr double kMarginLeft = 64;
constexpr double kMarginRight = 16;
constexpr double kMarginTop = 28;
constexpr double kMarginBottom = 44;
constexpr std::size_t kMaxPoints = 2000;

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool valid() const { return lo <= hi; }
  double span() const { return hi - lo; }
};

/// Pads a range and makes it non-degenerate.
Range finish(Range r) {
  if (!r.valid()) return Range{0.0, 1.0};
  if (r.span() <= 1e-12 * std::max(1.0, std::fabs(r.hi))) {
    const double d = std::max(1e-6, 0.05 * std::fabs(r.hi));
    return Range{r.lo - d, r.hi + d};
  }
  const double pad = 0.04 * r.span();
  return Range{r.lo - pad, r.hi + pad};
}

/// "Nice" tick positions (1, 2, 5 × 10^k) inside [lo, hi].
std::vector<double> ticks(double lo, double hi, int target = 6) {
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  std::vector<double> out;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * step; v += step) {
    out.push_back(std::fabs(v) < 1e-12 * step ? 0.0 : v);
  }
  return out;
}

std::string tickLabel(double v) {
  std::string s = fmt::format("{:.6g}", v);
  return s;
}

}  // namespace

Series line(std::vector<double> x, std::vector<double> y, const char* color, std::string label, bool monotone,
            bool dashed) {
  Series s;
  s.x = std::move(x);
  s.y = std::move(y);
  s.color = color;
  s.label = std::move(label);
  s.monotone_x = monotone;
  s.dashed = dashed;
  return s;
}

LinePlot envelopePlot(const EnvelopeSeries& s, const char* color, const std::string& estimate_label,
                      const std::string& truth_label) {
  const std::size_t n = s.t.size();
  std::vector<double> lo(n), hi(n);
  bool any_sigma = false;
  for (std::size_t i = 0; i < n; ++i) {
    const double s3 = std::isfinite(s.sigma[i]) ? 3.0 * s.sigma[i] : 0.0;
    any_sigma = any_sigma || s3 > 0;
    lo[i] = s.estimate[i] - s3;
    hi[i] = s.estimate[i] + s3;
  }
  LinePlot p;
  p.xlabel = "t [s]";
  p.width = 390;
  p.height = 260;
  p.series.push_back(line(s.t, s.truth, "#000", truth_label));
  p.series.push_back(line(s.t, s.estimate, color, estimate_label));
  if (any_sigma) {
    p.series.push_back(line(s.t, std::move(lo), color, "±3σ", true, true));
    p.series.push_back(line(s.t, std::move(hi), color, "", true, true));
  }
  return p;
}

std::string escapeXml(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out.push_back(c);
    }
  }
  return out;
}

Series decimate(const Series& s, std::size_t max_points) {
  const std::size_t n = std::min(s.x.size(), s.y.size());
  if (n <= max_points || max_points < 4) return s;
  Series out = s;
  out.x.clear();
  out.y.clear();
  if (!s.monotone_x) {
    const std::size_t stride = (n + max_points - 1) / max_points;
    for (std::size_t i = 0; i < n; i += stride) {
      out.x.push_back(s.x[i]);
      out.y.push_back(s.y[i]);
    }
    out.x.push_back(s.x[n - 1]);
    out.y.push_back(s.y[n - 1]);
    return out;
  }
  // Keep the min and the max of each bucket, in order, so that peaks survive.
  const std::size_t buckets = max_points / 2;
  for (std::size_t b = 0; b < buckets; ++b) {
    const std::size_t i0 = b * n / buckets;
    const std::size_t i1 = std::max(i0 + 1, (b + 1) * n / buckets);
    std::size_t imin = i0, imax = i0;
    for (std::size_t i = i0; i < i1; ++i) {
      if (s.y[i] < s.y[imin]) imin = i;
      if (s.y[i] > s.y[imax]) imax = i;
    }
    const std::size_t first = std::min(imin, imax), second = std::max(imin, imax);
    out.x.push_back(s.x[first]);
    out.y.push_back(s.y[first]);
    if (second != first) {
      out.x.push_back(s.x[second]);
      out.y.push_back(s.y[second]);
    }
  }
  return out;
}

std::string renderLinePlot(const LinePlot& plot) {
  std::vector<Series> series;
  for (const auto& s : plot.series) series.push_back(s.marker_radius > 0.0 ? s : decimate(s, kMaxPoints));
  Range rx, ry;
  for (const auto& s : series) {
    for (double v : s.x) rx.add(v);
    for (double v : s.y) ry.add(v);
  }
  if (plot.y_from_zero) ry.add(0.0);
  for (const auto& [v, name] : plot.y_categories) {
    ry.add(v - 0.3);
    ry.add(v + 0.3);
  }
  if (plot.y_cap > 0.0 && ry.valid() && ry.hi > plot.y_cap) ry.hi = std::max(ry.lo, plot.y_cap);
  rx = plot.x_hi > plot.x_lo ? Range{plot.x_lo, plot.x_hi} : finish(rx);
  ry = plot.y_hi > plot.y_lo ? Range{plot.y_lo, plot.y_hi} : finish(ry);
  const double pw = plot.width - kMarginLeft - kMarginRight;
  const double ph = plot.height - kMarginTop - kMarginBottom;
  if (plot.equal_aspect) {
    // Grow the tighter axis so one metre is the same number of pixels on both.
    const double scale = std::max(rx.span() / pw, ry.span() / ph);
    const double cx = 0.5 * (rx.lo + rx.hi), cy = 0.5 * (ry.lo + ry.hi);
    rx = Range{cx - 0.5 * scale * pw, cx + 0.5 * scale * pw};
    ry = Range{cy - 0.5 * scale * ph, cy + 0.5 * scale * ph};
  }
  auto X = [&](double v) { return kMarginLeft + (v - rx.lo) / rx.span() * pw; };
  auto Y = [&](double v) {
    return plot.y_down ? kMarginTop + (v - ry.lo) / ry.span() * ph : kMarginTop + (ry.hi - v) / ry.span() * ph;
  };

  std::string o = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0:.0f}\" height=\"{1:.0f}\" viewBox=\"0 0 {0:.0f} {1:.0f}\" "
      "font-family=\"sans-serif\" font-size=\"11\">\n",
      plot.width, plot.height);
  o += fmt::format("<rect x=\"0\" y=\"0\" width=\"{:.0f}\" height=\"{:.0f}\" fill=\"#fff\"/>\n", plot.width, plot.height);
  o += fmt::format("<text x=\"{:.1f}\" y=\"16\" text-anchor=\"middle\" font-size=\"13\" font-weight=\"bold\">{}</text>\n",
                   plot.width / 2, escapeXml(plot.title));
  // Grid and ticks.
  for (double t : ticks(rx.lo, rx.hi)) {
    o += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"#e3e3e3\"/>"
                     "<text x=\"{0:.1f}\" y=\"{3:.1f}\" text-anchor=\"middle\">{4}</text>\n",
                     X(t), kMarginTop, kMarginTop + ph, kMarginTop + ph + 14, tickLabel(t));
  }
  for (const auto& [v, name] : plot.y_categories) {
    o += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"#e3e3e3\"/>"
                     "<text x=\"{3:.1f}\" y=\"{4:.1f}\" text-anchor=\"end\" font-size=\"9\">{5}</text>\n",
                     kMarginLeft, Y(v), kMarginLeft + pw, kMarginLeft - 4, Y(v) + 3, escapeXml(name));
  }
  for (double t : plot.y_categories.empty() ? ticks(ry.lo, ry.hi) : std::vector<double>()) {
    o += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"#e3e3e3\"/>"
                     "<text x=\"{3:.1f}\" y=\"{4:.1f}\" text-anchor=\"end\">{5}</text>\n",
                     kMarginLeft, Y(t), kMarginLeft + pw, kMarginLeft - 4, Y(t) + 4, tickLabel(t));
  }
  o += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#444\"/>\n",
                   kMarginLeft, kMarginTop, pw, ph);
  o += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", kMarginLeft + pw / 2,
                   plot.height - 8, escapeXml(plot.xlabel));
  o += fmt::format("<text transform=\"translate(14 {:.1f}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                   kMarginTop + ph / 2, escapeXml(plot.ylabel));
  // Data, clipped to the plot area.
  const std::string clip = "clip-" + plot.id;
  o += fmt::format("<clipPath id=\"{}\"><rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\"/></clipPath>\n",
                   clip, kMarginLeft, kMarginTop, pw, ph);
  for (const auto& s : series) {
    if (s.x.empty()) continue;
    if (s.marker_radius > 0.0) {
      fmt::memory_buffer buf;
      fmt::format_to(std::back_inserter(buf), "<g clip-path=\"url(#{})\" fill=\"{}\">", clip, s.color);
      for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
        if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
        fmt::format_to(std::back_inserter(buf), "<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"{:.1f}\"/>", X(s.x[i]),
                       Y(s.y[i]), s.marker_radius);
      }
      o.append(buf.data(), buf.size());
      o += "</g>\n";
      continue;
    }
    o += fmt::format("<polyline clip-path=\"url(#{})\" fill=\"none\" stroke=\"{}\" stroke-width=\"{:.1f}\"{} points=\"",
                     clip, s.color, s.width, s.dashed ? " stroke-dasharray=\"5 3\"" : "");
    fmt::memory_buffer buf;
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      fmt::format_to(std::back_inserter(buf), "{:.1f},{:.1f} ", X(s.x[i]), Y(s.y[i]));
    }
    o.append(buf.data(), buf.size());
    o += "\"/>\n";
  }
  // Legend.
  double ly = kMarginTop + 12;
  for (const auto& s : series) {
    if (s.label.empty()) continue;
    o += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"{3}\" stroke-width=\"2\"{4}/>"
                     "<text x=\"{5:.1f}\" y=\"{6:.1f}\">{7}</text>\n",
                     kMarginLeft + pw - 150, ly, kMarginLeft + pw - 128, s.color,
                     s.dashed ? " stroke-dasharray=\"5 3\"" : "", kMarginLeft + pw - 124, ly + 4, escapeXml(s.label));
    ly += 14;
  }
  o += "</svg>\n";
  return o;
}

std::string renderBoxPlot(const std::string& title, const std::string& ylabel, const std::vector<Box>& boxes,
                          double width, double height) {
  Range ry;
  ry.add(0.0);
  for (const auto& b : boxes) {
    ry.add(b.min);
    ry.add(b.max);
  }
  ry = finish(ry);
  const double pw = width - kMarginLeft - kMarginRight;
  const double ph = height - kMarginTop - kMarginBottom;
  auto Y = [&](double v) { return kMarginTop + (ry.hi - v) / ry.span() * ph; };
  std::string o = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0:.0f}\" height=\"{1:.0f}\" viewBox=\"0 0 {0:.0f} {1:.0f}\" "
      "font-family=\"sans-serif\" font-size=\"11\">\n",
      width, height);
  o += fmt::format("<rect x=\"0\" y=\"0\" width=\"{:.0f}\" height=\"{:.0f}\" fill=\"#fff\"/>\n", width, height);
  o += fmt::format("<text x=\"{:.1f}\" y=\"16\" text-anchor=\"middle\" font-size=\"13\" font-weight=\"bold\">{}</text>\n",
                   width / 2, escapeXml(title));
  for (double t : ticks(ry.lo, ry.hi)) {
    o += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{2:.1f}\" y2=\"{1:.1f}\" stroke=\"#e3e3e3\"/>"
                     "<text x=\"{3:.1f}\" y=\"{4:.1f}\" text-anchor=\"end\">{5}</text>\n",
                     kMarginLeft, Y(t), kMarginLeft + pw, kMarginLeft - 4, Y(t) + 4, tickLabel(t));
  }
  o += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"none\" stroke=\"#444\"/>\n",
                   kMarginLeft, kMarginTop, pw, ph);
  o += fmt::format("<text transform=\"translate(14 {:.1f}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
                   kMarginTop + ph / 2, escapeXml(ylabel));
  const double slot = boxes.empty() ? pw : pw / static_cast<double>(boxes.size());
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const Box& b = boxes[i];
    const double cx = kMarginLeft + (static_cast<double>(i) + 0.5) * slot;
    const double hw = std::min(30.0, 0.3 * slot);
    o += fmt::format("<line x1=\"{0:.1f}\" y1=\"{1:.1f}\" x2=\"{0:.1f}\" y2=\"{2:.1f}\" stroke=\"#333\"/>\n", cx, Y(b.max),
                     Y(b.min));
    o += fmt::format("<rect x=\"{:.1f}\" y=\"{:.1f}\" width=\"{:.1f}\" height=\"{:.1f}\" fill=\"#9ecae1\" stroke=\"#333\"/>\n",
                     cx - hw, Y(b.q3), 2 * hw, std::max(0.5, Y(b.q1) - Y(b.q3)));
    o += fmt::format("<line x1=\"{:.1f}\" y1=\"{:.1f}\" x2=\"{:.1f}\" y2=\"{:.1f}\" stroke=\"#c00\" stroke-width=\"2\"/>\n",
                     cx - hw, Y(b.median), cx + hw, Y(b.median));
    o += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n", cx, kMarginTop + ph + 14,
                     escapeXml(b.label));
  }
  o += "</svg>\n";
  return o;
}

}  // namespace msvio::eval::svg
