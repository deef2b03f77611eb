#include "azimuth/eval/noise_page.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "azimuth/eval/html.hpp"
#include "azimuth/eval/plot.hpp"

namespace azimuth::eval {

namespace {
std::string g4(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.4g", v);
  return b;
}

struct SensorText {
  const char* key;
  const char* title;
  const char* unit;  ///< of the Allan deviation
};
constexpr SensorText kSensors[] = {{"gyr", "Gyroscope", "rad/s"},
                                   {"acc", "Accelerometer", "m/s^2"},
                                   {"mag", "Magnetometer", "its unit"}};

/// One sensor's chart: the measured deviation of each axis (points), the fitted model (lines),
/// and the three terms of the axes' RMS fit (dashed): N / sqrt(tau), 0.664 B, K sqrt(tau / 3).
std::string sensorChart(const calib::NoiseCalibration& c, const SensorText& st) {
  LineChart ch;
  ch.title = std::string(st.title) + ": Allan deviation";
  ch.x_label = "tau [s]";
  ch.y_label = std::string("Allan deviation [") + st.unit + "]";
  ch.log_x = ch.log_y = true;
  double n2 = 0, b2 = 0, k2 = 0;
  int axes = 0;
  std::vector<double> taus;
  for (const auto& a : c.axes) {
    if (a.sensor != st.key) continue;
    Series pts, model;
    pts.label = std::string(1, static_cast<char>('x' + a.axis)) + " measured";
    pts.markers = true;
    model.label = std::string(1, static_cast<char>('x' + a.axis)) + " fit";
    for (const auto& p : a.points) {
      pts.x.push_back(p.tau);
      pts.y.push_back(p.adev);
      model.x.push_back(p.tau);
      model.y.push_back(a.fit.model(p.tau));
    }
    if (taus.empty())
      for (const auto& p : a.points) taus.push_back(p.tau);
    ch.series.push_back(pts);
    ch.series.push_back(model);
    n2 += a.fit.white * a.fit.white;
    b2 += a.fit.instability * a.fit.instability;
    k2 += a.fit.rate_random_walk * a.fit.rate_random_walk;
    ++axes;
  }
  if (axes == 0) return "";
  const double n = std::sqrt(n2 / axes), b = std::sqrt(b2 / axes), k = std::sqrt(k2 / axes);
  // The terms' asymptotes, drawn only down to half the lowest point measured (the axis stays on
  // the data).
  Series white{"white N/sqrt(tau)", {}, {}, "#888", true, false};
  Series flat{"instability 0.664 B", {}, {}, "#aaa", true, false};
  Series walk{"rate walk K sqrt(tau/3)", {}, {}, "#555", true, false};
  double lowest = INFINITY;
  for (const auto& a : c.axes)
    if (a.sensor == st.key)
      for (const auto& p : a.points) lowest = std::min(lowest, p.adev);
  const auto shown = [&](double v) { return v > 0.5 * lowest ? v : std::nan(""); };
  for (double t : taus) {
    white.x.push_back(t);
    white.y.push_back(shown(n / std::sqrt(t)));
    flat.x.push_back(t);
    flat.y.push_back(shown(0.664 * b));
    walk.x.push_back(t);
    walk.y.push_back(shown(k * std::sqrt(t / 3)));
  }
  for (auto* s : {&white, &flat, &walk}) ch.series.push_back(*s);
  return toSvg(ch);
}
}  // namespace

std::string noisePage(const calib::NoiseCalibration& c, const std::string& source) {
  HtmlPage page;
  page.title = "Noise of " + source;
  page.paragraph(g4(c.duration_s) + " s at rest, " + std::to_string(c.samples) + " samples at " +
                 g4(c.rate_hz) +
                 " Hz. Overlapping Allan deviation of each axis and the weighted fit of "
                 "sigma^2(tau) = N^2/tau + (2 ln 2/pi) B^2 + K^2 tau/3 (IEEE Std 952): N the "
                 "white-noise density (angle or velocity random walk), B the bias instability, "
                 "K the rate random walk; a term the data do not support is 0.");
  for (const auto& st : kSensors) {
    const std::string svg = sensorChart(c, st);
    if (!svg.empty()) page.raw("<figure>" + svg + "</figure>\n");
  }
  HtmlTable t;
  t.caption = "Fits per axis";
  t.header = {"sensor", "axis", "N [unit sqrt(s)]", "B [unit]", "K [unit/sqrt(s)]"};
  for (const auto& a : c.axes)
    t.rows.push_back({{a.sensor},
                      {std::string(1, static_cast<char>('x' + a.axis))},
                      {g4(a.fit.white), false, true},
                      {g4(a.fit.instability), false, true},
                      {g4(a.fit.rate_random_walk), false, true}});
  page.raw(toHtml(t));
  HtmlTable p;
  p.caption = "The default filter's noise parameters written to the calibration file";
  p.header = {"parameter", "value"};
  for (const auto& [k, v] : c.filter_params) p.rows.push_back({{k}, {g4(v), false, true}});
  page.raw(toHtml(p));
  return page.str();
}

}  // namespace azimuth::eval
