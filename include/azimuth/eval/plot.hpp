// Minimal SVG charts (host side) for evaluation and paper reports: line charts with several
// series (a NaN leaves a gap) and grouped bar charts, written as standalone .svg files a browser
// opens. Every text is escaped (escapeXml).
#pragma once

#include <string>
#include <vector>

namespace azimuth::eval {

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::string color;  ///< empty: picked from a palette
  bool dashed = false;
  bool markers = false;  ///< points as markers, no line (measured data)
};

struct LineChart {
  std::string title, x_label, y_label;
  std::vector<Series> series;
  double width = 900, height = 360;
  bool log_x = false, log_y = false;  ///< logarithmic axes (ticks at powers of ten)
};

struct BarChart {
  std::string title, y_label;
  std::vector<std::string> categories;  ///< groups along x
  std::vector<Series> series;           ///< one bar per series in each category (y per category)
  double width = 900, height = 380;
};

std::string toSvg(const LineChart& c);
std::string toSvg(const BarChart& c);
/// Writes text to a file; throws std::runtime_error naming the file on failure.
void writeFile(const std::string& path, const std::string& text);

}  // namespace azimuth::eval
