#include "azimuth/eval/plot.hpp"

#include "azimuth/eval/html.hpp"
#include "azimuth/io/output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace azimuth::eval {

namespace {
const char* kPalette[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                          "#8c564b", "#e377c2", "#7f7f7f", "#17becf", "#bcbd22"};

std::string esc(const std::string& s) {
  return escapeXml(s);
}
std::string num(double v) {
  if (std::fabs(v) < 1e-9) v = 0.0;  // no "-0" tick labels
  char b[32];
  std::snprintf(b, sizeof(b), "%.4g", v);
  return b;
}
// "Nice" tick step for a range.
double tickStep(double range, int target) {
  const double raw = range / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * mag) return m * mag;
  return 10 * mag;
}
struct Frame {
  double l = 70, r = 215, t = 40, b = 50;
};

// The SVG element, its white background and the chart's title.
void openSvg(std::ostringstream& o, double width, double height, const std::string& title) {
  o << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << height
    << "' font-family='sans-serif' font-size='12'>\n<rect width='100%' height='100%' "
       "fill='white'/>\n";
  o << "<text x='" << width / 2 << "' y='20' text-anchor='middle' font-size='14'>" << esc(title)
    << "</text>\n";
}
}  // namespace

namespace {
/// The chart's series with a log axis taken as log10 of its values (a value <= 0 leaves a gap).
LineChart logTransformed(const LineChart& in) {
  LineChart c = in;
  const auto lg = [](std::vector<double>& v) {
    for (double& x : v) x = x > 0 ? std::log10(x) : std::nan("");
  };
  for (auto& s : c.series) {
    if (in.log_x) lg(s.x);
    if (in.log_y) lg(s.y);
  }
  return c;
}

/// Grid lines with their labels (powers of ten on a log axis), the frame and the axis labels.
void drawAxes(std::ostringstream& o, const LineChart& c, const Frame& f, double x0, double x1,
              double y0, double y1) {
  const double pw = c.width - f.l - f.r, ph = c.height - f.t - f.b;
  auto X = [&](double x) { return f.l + (x - x0) / (x1 - x0) * pw; };
  auto Y = [&](double y) { return f.t + (1 - (y - y0) / (y1 - y0)) * ph; };
  const auto label = [](double v, bool log) { return log ? num(std::pow(10.0, v)) : num(v); };
  const double xs =
      c.log_x ? std::max(1.0, std::round(tickStep(x1 - x0, 8))) : tickStep(x1 - x0, 8);
  const double ys =
      c.log_y ? std::max(1.0, std::round(tickStep(y1 - y0, 6))) : tickStep(y1 - y0, 6);
  for (double v = std::ceil(x0 / xs) * xs; v <= x1 + 1e-9; v += xs)
    o << "<line x1='" << X(v) << "' y1='" << f.t << "' x2='" << X(v) << "' y2='" << f.t + ph
      << "' stroke='#eee'/><text x='" << X(v) << "' y='" << f.t + ph + 15
      << "' text-anchor='middle'>" << label(v, c.log_x) << "</text>\n";
  for (double v = std::ceil(y0 / ys) * ys; v <= y1 + 1e-9; v += ys)
    o << "<line x1='" << f.l << "' y1='" << Y(v) << "' x2='" << f.l + pw << "' y2='" << Y(v)
      << "' stroke='#eee'/><text x='" << f.l - 5 << "' y='" << Y(v) + 4 << "' text-anchor='end'>"
      << label(v, c.log_y) << "</text>\n";
  o << "<rect x='" << f.l << "' y='" << f.t << "' width='" << pw << "' height='" << ph
    << "' fill='none' stroke='#444'/>\n";
  o << "<text x='" << f.l + pw / 2 << "' y='" << c.height - 12 << "' text-anchor='middle'>"
    << esc(c.x_label) << "</text>\n";
  o << "<text transform='translate(16," << f.t + ph / 2 << ") rotate(-90)' text-anchor='middle'>"
    << esc(c.y_label) << "</text>\n";
}
}  // namespace

std::string toSvg(const LineChart& chart) {
  const LineChart c = chart.log_x || chart.log_y ? logTransformed(chart) : chart;
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const auto& s : c.series)
    for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
  if (!std::isfinite(x0)) x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  if (x1 <= x0) x1 = x0 + 1;
  if (y1 <= y0) y1 = y0 + 1;
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad;
  y1 += pad;
  const Frame f;
  const double pw = c.width - f.l - f.r, ph = c.height - f.t - f.b;
  auto X = [&](double x) { return f.l + (x - x0) / (x1 - x0) * pw; };
  auto Y = [&](double y) { return f.t + (1 - (y - y0) / (y1 - y0)) * ph; };
  std::ostringstream o;
  openSvg(o, c.width, c.height, c.title);
  drawAxes(o, c, f, x0, x1, y0, y1);
  for (size_t k = 0; k < c.series.size(); ++k) {
    const auto& s = c.series[k];
    const std::string col = s.color.empty() ? kPalette[k % 10] : s.color;
    const double ly = f.t + 15 + 18.0 * static_cast<double>(k);
    if (s.markers) {
      // Points as small circles (measured data); no line between them.
      o << "<g fill='" << col << "'>";
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i)
        if (std::isfinite(s.x[i]) && std::isfinite(s.y[i]))
          o << "<circle cx='" << num(X(s.x[i])) << "' cy='" << num(Y(s.y[i])) << "' r='2.2'/>";
      o << "</g>\n<circle cx='" << f.l + pw + 20 << "' cy='" << ly << "' r='3' fill='" << col
        << "'/>";
    } else {
      // A NaN (a sample not scored, a missing value) leaves a gap: the path moves without drawing.
      o << "<path fill='none' stroke='" << col << "' stroke-width='1.2'"
        << (s.dashed ? " stroke-dasharray='5,3'" : "") << " d='";
      bool pen = false;
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (!(std::isfinite(s.x[i]) && std::isfinite(s.y[i]))) {
          pen = false;
          continue;
        }
        o << (pen ? "L" : "M") << num(X(s.x[i])) << "," << num(Y(s.y[i])) << " ";
        pen = true;
      }
      o << "'/>\n<line x1='" << f.l + pw + 10 << "' y1='" << ly << "' x2='" << f.l + pw + 30
        << "' y2='" << ly << "' stroke='" << col << "' stroke-width='2'"
        << (s.dashed ? " stroke-dasharray='5,3'" : "") << "/>";
    }
    o << "<text x='" << f.l + pw + 35 << "' y='" << ly + 4 << "'>" << esc(s.label) << "</text>\n";
  }
  o << "</svg>\n";
  return o.str();
}

std::string toSvg(const BarChart& c) {
  double y1 = 0;
  for (const auto& s : c.series)
    for (double v : s.y)
      if (std::isfinite(v)) y1 = std::max(y1, v);
  if (y1 <= 0) y1 = 1;
  y1 *= 1.1;
  const Frame f;
  const double pw = c.width - f.l - f.r, ph = c.height - f.t - f.b - 30;
  auto Y = [&](double y) { return f.t + (1 - y / y1) * ph; };
  std::ostringstream o;
  openSvg(o, c.width, c.height, c.title);
  const double ys = tickStep(y1, 6);
  for (double v = 0; v <= y1 + 1e-9; v += ys)
    o << "<line x1='" << f.l << "' y1='" << Y(v) << "' x2='" << f.l + pw << "' y2='" << Y(v)
      << "' stroke='#eee'/><text x='" << f.l - 5 << "' y='" << Y(v) + 4 << "' text-anchor='end'>"
      << num(v) << "</text>\n";
  o << "<text transform='translate(16," << f.t + ph / 2 << ") rotate(-90)' text-anchor='middle'>"
    << esc(c.y_label) << "</text>\n";
  const size_t nc = std::max<size_t>(1, c.categories.size()),
               ns = std::max<size_t>(1, c.series.size());
  const double cw = pw / static_cast<double>(nc), bw = 0.8 * cw / static_cast<double>(ns);
  for (size_t i = 0; i < c.categories.size(); ++i) {
    const double cx = f.l + cw * static_cast<double>(i);
    o << "<text transform='translate(" << cx + cw / 2 << "," << f.t + ph + 12
      << ") rotate(20)' font-size='10'>" << esc(c.categories[i]) << "</text>\n";
    for (size_t k = 0; k < c.series.size(); ++k) {
      if (i >= c.series[k].y.size() || !std::isfinite(c.series[k].y[i])) continue;
      const std::string col = c.series[k].color.empty() ? kPalette[k % 10] : c.series[k].color;
      const double v = c.series[k].y[i];
      o << "<rect x='" << cx + 0.1 * cw + bw * static_cast<double>(k) << "' y='" << Y(v)
        << "' width='" << bw << "' height='" << Y(0) - Y(v) << "' fill='" << col << "'><title>"
        << esc(c.series[k].label) << ": " << num(v) << "</title></rect>\n";
    }
  }
  o << "<rect x='" << f.l << "' y='" << f.t << "' width='" << pw << "' height='" << ph
    << "' fill='none' stroke='#444'/>\n";
  for (size_t k = 0; k < c.series.size(); ++k) {
    const std::string col = c.series[k].color.empty() ? kPalette[k % 10] : c.series[k].color;
    const double ly = f.t + 15 + 18.0 * static_cast<double>(k);
    o << "<rect x='" << f.l + pw + 10 << "' y='" << ly - 8 << "' width='14' height='10' fill='"
      << col << "'/><text x='" << f.l + pw + 30 << "' y='" << ly + 1 << "'>"
      << esc(c.series[k].label) << "</text>\n";
  }
  o << "</svg>\n";
  return o.str();
}

void writeFile(const std::string& path, const std::string& text) {
  io::writeFileAtomic(path, text);
}

}  // namespace azimuth::eval
