#include "azimuth/calib/allan.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "azimuth/core/math/types.hpp"

namespace azimuth::calib {

std::vector<AllanPoint> allanDeviation(const std::vector<double>& x, double tau0, int per_decade) {
  std::vector<AllanPoint> out;
  const long n = static_cast<long>(x.size());
  if (n < 8 || !(tau0 > 0) || per_decade < 1) return out;
  // Cumulative sums of the signal less its mean (long double: a long record's sums must not
  // swamp the differences between neighbouring cluster averages).
  long double mean = 0;
  for (double v : x) mean += v;
  mean /= n;
  std::vector<long double> s(static_cast<std::size_t>(n) + 1, 0.0L);
  for (long k = 0; k < n; ++k)
    s[static_cast<std::size_t>(k) + 1] =
        s[static_cast<std::size_t>(k)] + (x[static_cast<std::size_t>(k)] - mean);
  const long m_max = (n - 1) / 4;
  long last = 0;
  for (int j = 0;; ++j) {
    const long m = std::lround(std::pow(10.0, static_cast<double>(j) / per_decade));
    if (m > m_max) break;
    if (m == last) continue;
    last = m;
    // sigma^2(m tau0) = 1 / (2 (n - 2m + 1)) sum_k (ybar_{k+m} - ybar_k)^2, ybar_k the average of
    // x_k .. x_{k+m-1}: the overlapping estimator.
    long double sum = 0;
    const long terms = n - 2 * m + 1;
    for (long k = 0; k < terms; ++k) {
      const auto i = static_cast<std::size_t>(k), mm = static_cast<std::size_t>(m);
      const long double d = (s[i + 2 * mm] - 2 * s[i + mm] + s[i]) / static_cast<long double>(m);
      sum += d * d;
    }
    AllanPoint p;
    p.tau = static_cast<double>(m) * tau0;
    p.adev = static_cast<double>(std::sqrt(sum / (2.0L * static_cast<long double>(terms))));
    p.clusters = m;
    out.push_back(p);
  }
  return out;
}

double AllanFit::model(double tau) const {
  const double c2 = 2 * std::log(2.0) / kPi<double>;
  return std::sqrt(white * white / tau + c2 * instability * instability +
                   rate_random_walk * rate_random_walk * tau / 3);
}

namespace {
/// The weighted fit of sigma^2 = c0 / tau + c1 + c2 tau with the terms of `subset` (bits 0..2),
/// each point weighted by its independent clusters over var^2 (var the model's variance there:
/// the measured one would favour the points that happen to fall low). Returns the weighted
/// residual, INFINITY when a coefficient comes out negative.
double fitSubset(const std::vector<AllanPoint>& points, long n, int subset,
                 const std::vector<double>& var_model, Eigen::Vector3d& c) {
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    const double var = p.adev * p.adev, vm = var_model[i];
    const double w = static_cast<double>(n) / static_cast<double>(p.clusters) / (vm * vm);
    const Eigen::Vector3d f((subset & 1) ? 1 / p.tau : 0, (subset & 2) ? 1.0 : 0,
                            (subset & 4) ? p.tau : 0);
    a += w * f * f.transpose();
    b += w * var * f;
  }
  for (int i = 0; i < 3; ++i)
    if (!((subset >> i) & 1)) a(i, i) = 1;  // a term left out: its coefficient stays 0
  c = a.ldlt().solve(b);
  if (!c.allFinite() || c.minCoeff() < 0) return INFINITY;
  double r = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto& p = points[i];
    const double vm = var_model[i];
    const double w = static_cast<double>(n) / static_cast<double>(p.clusters) / (vm * vm);
    const double e = p.adev * p.adev - (c(0) / p.tau + c(1) + c(2) * p.tau);
    r += w * e * e;
  }
  return r;
}
}  // namespace

AllanFit fitAllan(const std::vector<AllanPoint>& all, long n) {
  std::vector<AllanPoint> points;
  for (const auto& p : all)
    if (p.adev > 0 && p.tau > 0 && p.clusters > 0) points.push_back(p);
  // Every non-empty subset of the three terms; the feasible (non-negative) fit with the smallest
  // weighted residual wins. The weights start from the measured variances and are then taken from
  // the fitted model (iteratively reweighted, 5 rounds).
  std::vector<double> var_model(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) var_model[i] = points[i].adev * points[i].adev;
  Eigen::Vector3d best_c = Eigen::Vector3d::Zero();
  for (int round = 0; round < 6; ++round) {
    double best = INFINITY;
    for (int subset = 1; subset < 8; ++subset) {
      Eigen::Vector3d c;
      const double r = fitSubset(points, n, subset, var_model, c);
      if (r < best) best = r, best_c = c;
    }
    if (!std::isfinite(best)) break;
    for (std::size_t i = 0; i < points.size(); ++i)
      var_model[i] =
          std::max(best_c(0) / points[i].tau + best_c(1) + best_c(2) * points[i].tau, 1e-300);
  }
  AllanFit f;
  f.white = std::sqrt(best_c(0));
  f.instability = std::sqrt(best_c(1) * kPi<double> / (2 * std::log(2.0)));
  f.rate_random_walk = std::sqrt(3 * best_c(2));
  return f;
}

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double rms(const std::vector<AxisNoise>& axes, const char* sensor, double AllanFit::*term) {
  double s = 0;
  int k = 0;
  for (const auto& a : axes)
    if (a.sensor == sensor) s += a.fit.*term * (a.fit.*term), ++k;
  return k ? std::sqrt(s / k) : 0;
}

/// The recording is fit for it: long enough, evenly sampled, at rest.
double checkRest(const std::vector<io::ImuSample>& s) {
  if (s.size() < 1000)
    throw std::invalid_argument("calibrate noise: " + std::to_string(s.size()) +
                                " samples: a recording at rest of at least 1000 samples and 60 s "
                                "is needed (minutes to hours give the slower terms)");
  std::vector<double> dts;
  for (std::size_t k = 1; k < s.size(); ++k) dts.push_back(s[k].t - s[k - 1].t);
  const double dt = median(dts);
  const double span = s.back().t - s.front().t;
  if (!(dt > 0) || span < 60)
    throw std::invalid_argument("calibrate noise: the recording lasts " + std::to_string(span) +
                                " s: at least 60 s at rest is needed");
  for (std::size_t k = 0; k < dts.size(); ++k)
    if (dts[k] > 3 * dt)
      throw std::invalid_argument(
          "calibrate noise: a gap of " + std::to_string(dts[k]) +
          " s after t = " + std::to_string(s[k].t) +
          " s (the Allan deviation needs even sampling): record again, or cut the file there");
  Vec3<double> mean_dir = Vec3<double>::Zero(), mean_gyr = Vec3<double>::Zero();
  for (const auto& x : s) {
    mean_dir += x.acc_b.normalized();
    mean_gyr += x.gyr_b;
  }
  mean_dir.normalize();
  mean_gyr /= static_cast<double>(s.size());
  std::vector<double> ang;
  for (const auto& x : s)
    ang.push_back(std::acos(std::min(1.0, x.acc_b.normalized().dot(mean_dir))));
  const double typical = median(ang);
  if (typical > 2 * kPi<double> / 180 || mean_gyr.norm() > 0.1)
    throw std::invalid_argument(
        "calibrate noise: the sensor is not at rest (the accelerometer's direction is " +
        std::to_string(typical * 180 / kPi<double>) + " deg from its mean, the mean rate " +
        std::to_string(mean_gyr.norm()) + " rad/s): record it lying still");
  return dt;
}
}  // namespace

NoiseCalibration calibrateNoise(const std::vector<io::ImuSample>& s, bool has_mag) {
  for (const auto& x : s)
    if (!x.gyr_b.allFinite() || !x.acc_b.allFinite() || (has_mag && !x.mag_b.allFinite()))
      throw std::invalid_argument("calibrate noise: line " + std::to_string(x.line) +
                                  " has a missing reading: the Allan deviation needs every sample");
  const double dt = checkRest(s);
  NoiseCalibration nc;
  nc.samples = static_cast<long>(s.size());
  nc.rate_hz = 1 / dt;
  nc.duration_s = s.back().t - s.front().t;
  nc.has_mag = has_mag;
  std::vector<double> x(s.size()), norms;
  const std::pair<const char*, Vec3<double> io::ImuSample::*> sensors[] = {
      {"gyr", &io::ImuSample::gyr_b},
      {"acc", &io::ImuSample::acc_b},
      {"mag", &io::ImuSample::mag_b}};
  for (const auto& [name, member] : sensors) {
    if (std::string(name) == "mag" && !has_mag) break;
    for (int i = 0; i < 3; ++i) {
      for (std::size_t k = 0; k < s.size(); ++k) x[k] = (s[k].*member)(i);
      AxisNoise a;
      a.sensor = name;
      a.axis = i;
      a.points = allanDeviation(x, dt);
      a.fit = fitAllan(a.points, nc.samples);
      nc.axes.push_back(a);
    }
  }
  if (has_mag) {
    for (const auto& v : s) norms.push_back(v.mag_b.norm());
    nc.mag_norm = median(norms);
  }
  const double deg = 180 / kPi<double>;
  nc.filter_params.push_back({"gyr_noise_deg", deg * rms(nc.axes, "gyr", &AllanFit::white)});
  nc.filter_params.push_back({"acc_noise", rms(nc.axes, "acc", &AllanFit::white)});
  if (has_mag && nc.mag_norm > 0)
    nc.filter_params.push_back({"mag_noise", rms(nc.axes, "mag", &AllanFit::white) / nc.mag_norm});
  const double k = rms(nc.axes, "gyr", &AllanFit::rate_random_walk);
  if (k > 0) nc.filter_params.push_back({"bias_drift_deg", deg * k});
  return nc;
}

}  // namespace azimuth::calib
