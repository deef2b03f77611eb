#include "azimuth/calib/fits.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "azimuth/core/math/euler.hpp"

namespace azimuth::calib {

namespace {
using V = Vec3<double>;

// Solves the normal equations of rows [a^T] for several right-hand sides, with a rank check.
Eigen::MatrixXd solveNormal(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Y,
                            const std::string& what, Eigen::MatrixXd* ata_inv) {
  const Eigen::MatrixXd ata = A.transpose() * A;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(ata);
  const double lo = es.eigenvalues().minCoeff(), hi = es.eigenvalues().maxCoeff();
  if (!(hi > 0) || lo < 1e-10 * hi)
    throw CalibrationError(what +
                           ": the session does not determine the parameters (the "
                           "positions, rates or attitudes are too few or all alike)");
  const Eigen::MatrixXd inv = ata.inverse();
  if (ata_inv) *ata_inv = inv;
  return inv * (A.transpose() * Y);
}

Mat3<double> symmetricSqrt(const Mat3<double>& m) {
  Eigen::SelfAdjointEigenSolver<Mat3<double>> es(m);
  return es.eigenvectors() * es.eigenvalues().cwiseMax(0).cwiseSqrt().asDiagonal() *
         es.eigenvectors().transpose();
}

void checkSaturation(const std::vector<V>& raw, double limit, const std::string& what) {
  std::size_t n = 0;
  for (const auto& r : raw)
    if (r.cwiseAbs().maxCoeff() >= limit) ++n;
  if (n > 0)
    throw CalibrationError(what + ": " + std::to_string(n) + " saturated readings (|raw| >= " +
                           std::to_string(static_cast<long>(limit)) +
                           " LSB): reduce the range or rate");
}

double coverageOf(const std::vector<V>& h) {
  std::set<int> bins;
  for (const auto& v : h) {
    const V u = v.normalized();
    int code = 0;
    for (int i = 0; i < 3; ++i) code = code * 3 + (u(i) > 0.38 ? 2 : (u(i) < -0.38 ? 0 : 1));
    bins.insert(code);
  }
  return static_cast<double>(bins.size()) / 26.0;
}

void qualityOf(MagCalibration& c, const std::vector<V>& raw) {
  std::vector<V> h;
  for (const auto& r : raw) h.push_back(c.linear.apply(r));
  double mean = 0, sq = 0;
  for (const auto& v : h) mean += v.norm();
  mean /= static_cast<double>(h.size());
  for (const auto& v : h) sq += (v.norm() - mean) * (v.norm() - mean);
  c.norm_spread = std::sqrt(sq / static_cast<double>(h.size())) / mean;
  c.coverage = coverageOf(h);
}
}  // namespace

LinearFit fitLinear(const std::vector<V>& x, const std::vector<V>& y, const std::string& what) {
  const auto n = static_cast<Eigen::Index>(x.size());
  if (x.size() != y.size()) throw CalibrationError(what + ": inputs differ in length");
  if (n < 5)
    throw CalibrationError(what + ": " + std::to_string(n) + " equations, at least 5 needed");
  Eigen::MatrixXd P(n, 4), Y(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    P.row(i) << x[static_cast<size_t>(i)].transpose(), 1.0;  // eq. 15
    Y.row(i) = y[static_cast<size_t>(i)].transpose();        // eq. 16
  }
  Eigen::MatrixXd inv;
  const Eigen::MatrixXd K = solveNormal(P, Y, what, &inv);  // eq. 13
  LinearFit f;
  f.K = K;
  f.model.M = K.topRows(3).transpose();
  f.model.o = K.row(3).transpose();
  const Eigen::MatrixXd res = Y - P * K;
  f.residual_rms = std::sqrt(res.squaredNorm() / static_cast<double>(3 * n));
  for (int j = 0; j < 3; ++j) {
    const double var = res.col(j).squaredNorm() / std::max<double>(1.0, static_cast<double>(n - 4));
    for (int i = 0; i < 4; ++i) f.K_std(i, j) = std::sqrt(var * inv(i, i));
  }
  f.equations = static_cast<size_t>(n);
  return f;
}

std::vector<Segment> findSteadySegments(const std::vector<V>& x, std::size_t window,
                                        std::size_t min_len, double threshold) {
  std::vector<Segment> out;
  if (window < 2 || x.size() < window) return out;
  const std::size_t nw = x.size() / window;
  std::vector<double> sd(nw);
  for (std::size_t w = 0; w < nw; ++w) {
    V m = V::Zero(), s = V::Zero();
    for (std::size_t i = w * window; i < (w + 1) * window; ++i) m += x[i];
    m /= static_cast<double>(window);
    for (std::size_t i = w * window; i < (w + 1) * window; ++i) s += (x[i] - m).cwiseAbs2();
    sd[w] = std::sqrt(s.maxCoeff() / static_cast<double>(window - 1));
  }
  if (threshold <= 0) {
    std::vector<double> tmp = sd;
    std::nth_element(tmp.begin(), tmp.begin() + static_cast<long>(tmp.size() / 2), tmp.end());
    threshold = 4.0 * std::max(tmp[tmp.size() / 2], 1e-9);
  }
  std::size_t w = 0;
  while (w < nw) {
    if (sd[w] >= threshold) {
      ++w;
      continue;
    }
    std::size_t e = w;
    while (e < nw && sd[e] < threshold) ++e;
    // Drop the edge windows: they may hold the start or end of a movement.
    const std::size_t b = (w + 1 < e ? w + 1 : w) * window, end = (e - 1 > w ? e - 1 : e) * window;
    if (end > b && end - b >= min_len) {
      Segment s;
      s.begin = b;
      s.end = end;
      for (std::size_t i = b; i < end; ++i) s.mean += x[i];
      s.mean /= static_cast<double>(end - b);
      out.push_back(s);
    }
    w = e;
  }
  return out;
}

Vec3<double> positionSpecificForce(const std::string& name, double g) {
  // The named body axis points down; the specific force reads +g on the axis pointing up.
  static const std::map<std::string, V> dirs = {{"z_down", V(0, 0, -1)}, {"z_up", V(0, 0, 1)},
                                                {"y_down", V(0, -1, 0)}, {"y_up", V(0, 1, 0)},
                                                {"x_down", V(-1, 0, 0)}, {"x_up", V(1, 0, 0)}};
  auto it = dirs.find(name);
  if (it == dirs.end())
    throw CalibrationError("unknown position '" + name +
                           "' (positions: z_down, z_up, y_down, y_up, x_down, x_up)");
  return g * it->second;
}

AccelCalibration calibrateAccel(const AccelSession& s, const AccelOptions& o) {
  const std::string what = "accelerometer six-position calibration";
  std::map<std::string, std::vector<V>> groups;
  const bool labelled = std::any_of(s.position.begin(), s.position.end(),
                                    [](const std::string& p) { return !p.empty(); });
  if (labelled) {
    for (std::size_t i = 0; i < s.raw.size() && i < s.position.size(); ++i)
      if (!s.position[i].empty()) groups[s.position[i]].push_back(s.raw[i]);
  } else {
    const auto segs = findSteadySegments(s.raw, 20, o.min_samples);
    if (segs.size() != o.order.size())
      throw CalibrationError(
          what + ": found " + std::to_string(segs.size()) + " static intervals of at least " +
          std::to_string(o.min_samples) + " samples, expected " + std::to_string(o.order.size()) +
          " (label the rows with a 'position' column, or record the positions in the order " +
          "given by --positions)");
    for (std::size_t k = 0; k < segs.size(); ++k)
      for (std::size_t i = segs[k].begin; i < segs[k].end; ++i)
        groups[o.order[k]].push_back(s.raw[i]);
  }
  std::string found;
  for (const auto& [name, v] : groups) found += (found.empty() ? "" : ", ") + name;
  for (const char* need : {"z_down", "z_up", "y_down", "y_up", "x_down", "x_up"})
    if (!groups.count(need))
      throw CalibrationError(what + ": position '" + need + "' missing (found: " +
                             (found.empty() ? std::string("none") : found) + ")");
  AccelCalibration c;
  std::vector<V> x, y;
  for (const auto& [name, v] : groups) {
    if (v.size() < o.min_samples)
      throw CalibrationError(what + ": position '" + name + "' has " + std::to_string(v.size()) +
                             " samples, at least " + std::to_string(o.min_samples) + " needed");
    checkSaturation(v, o.saturation_lsb, what + ", position '" + name + "'");
    PositionMean p;
    p.name = name;
    p.samples = v.size();
    p.raw_mean = V::Zero();
    for (const auto& r : v) p.raw_mean += r;
    p.raw_mean /= static_cast<double>(v.size());
    p.expected = positionSpecificForce(name, o.gravity);
    c.positions.push_back(p);
    x.push_back(p.raw_mean);
    y.push_back(p.expected);
  }
  c.fit = fitLinear(x, y, what);
  double lo = 1e300, hi = -1e300;
  for (const auto& p : c.positions) {
    const double n = c.fit.model.apply(p.raw_mean).norm();
    lo = std::min(lo, n);
    hi = std::max(hi, n);
  }
  c.norm_spread = hi - lo;
  return c;
}

std::vector<std::pair<std::string, double>> GyroOptions::defaultGyroOrder() {
  std::vector<std::pair<std::string, double>> v;
  for (const char* a : {"x", "y", "z"})
    for (double r : {20.0, -20.0, 100.0, -100.0, 300.0, -300.0}) v.emplace_back(a, r);
  return v;
}

namespace {
// Labels a gyro session without rate_dps / axis columns: its steady intervals are rest (the
// largest group of intervals with one common mean) or constant-rate runs, assigned in order.
GyroSession labelGyroSession(const GyroSession& s, const GyroOptions& o) {
  const std::string what = "gyroscope calibration (automatic segmentation)";
  const auto segs = findSteadySegments(s.raw, 10, o.min_samples);
  if (segs.empty()) throw CalibrationError(what + ": no steady intervals found");
  double noise = 1e300;  // spread of the raw output within a steady interval
  for (const auto& g : segs) {
    V var = V::Zero();
    for (std::size_t i = g.begin; i < g.end; ++i) var += (s.raw[i] - g.mean).cwiseAbs2();
    noise = std::min(noise, std::sqrt(var.maxCoeff() / static_cast<double>(g.end - g.begin)));
  }
  const double tol = 10.0 * std::max(noise, 0.5);
  std::size_t best = 0, best_count = 0;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    std::size_t n = 0;
    for (const auto& g : segs) n += (g.mean - segs[i].mean).norm() < tol ? 1 : 0;
    if (n > best_count) best = i, best_count = n;
  }
  std::vector<const Segment*> runs;
  for (const auto& g : segs)
    if ((g.mean - segs[best].mean).norm() >= tol) runs.push_back(&g);
  if (runs.size() != o.order.size())
    throw CalibrationError(what + ": found " + std::to_string(runs.size()) +
                           " constant-rate intervals, expected " + std::to_string(o.order.size()) +
                           " (label the rows with rate_dps and axis columns, or give the order)");
  GyroSession out = s;
  out.rate_dps.assign(s.raw.size(), std::nan(""));
  out.axis.assign(s.raw.size(), "");
  for (std::size_t k = 0; k < runs.size(); ++k)
    for (std::size_t i = runs[k]->begin; i < runs[k]->end; ++i) {
      out.axis[i] = o.order[k].first;
      out.rate_dps[i] = o.order[k].second;
    }
  return out;
}
}  // namespace

GyroCalibration calibrateGyro(const GyroSession& input, const GyroOptions& o) {
  const std::string what = "gyroscope calibration";
  const bool labelled = std::any_of(input.rate_dps.begin(), input.rate_dps.end(),
                                    [](double r) { return std::isfinite(r); });
  const GyroSession s = labelled ? input : labelGyroSession(input, o);
  struct Run {
    std::string axis;
    double rate = 0;
    std::vector<V> raw;
  };
  std::vector<Run> runs;
  for (std::size_t i = 0; i < s.raw.size(); ++i) {
    if (i >= s.rate_dps.size() || i >= s.axis.size() || !std::isfinite(s.rate_dps[i]) ||
        s.axis[i].empty())
      continue;
    if (s.axis[i] != "x" && s.axis[i] != "y" && s.axis[i] != "z")
      throw CalibrationError(what + ": axis '" + s.axis[i] + "' is not x, y or z");
    if (runs.empty() || runs.back().axis != s.axis[i] || runs.back().rate != s.rate_dps[i] ||
        (i > 0 && !std::isfinite(s.rate_dps[i - 1])))
      runs.push_back({s.axis[i], s.rate_dps[i], {}});
    runs.back().raw.push_back(s.raw[i]);
  }
  if (runs.empty())
    throw CalibrationError(what + ": no rows with a table rate (columns 'rate_dps' and 'axis')");
  for (const char* a : {"x", "y", "z"}) {
    std::set<double> rates;
    for (const auto& r : runs)
      if (r.axis == a) rates.insert(r.rate);
    if (rates.empty())
      throw CalibrationError(what + ": no spin about the " + std::string(a) +
                             " axis: three positions are needed");
    if (rates.size() < 2)
      throw CalibrationError(what + ": only one rate about the " + std::string(a) +
                             " axis: at least two (the paper uses six) are needed");
  }
  std::vector<V> x, y_dps, y_rad;
  for (const auto& r : runs) {
    if (r.raw.size() < o.min_samples)
      throw CalibrationError(what + ": the run at " + std::to_string(r.rate) + " deg/s about " +
                             r.axis + " has " + std::to_string(r.raw.size()) +
                             " samples, at least " + std::to_string(o.min_samples) + " needed");
    checkSaturation(r.raw, o.saturation_lsb,
                    what + ", " + std::to_string(r.rate) + " deg/s about " + r.axis);
    V m = V::Zero();
    for (const auto& v : r.raw) m += v;
    x.push_back(m / static_cast<double>(r.raw.size()));
    V e = V::Zero();
    e(r.axis[0] - 'x') = r.rate;
    y_dps.push_back(e);
    y_rad.push_back(deg2rad(1.0) * e);
  }
  GyroCalibration c;
  c.fit_dps = fitLinear(x, y_dps, what);
  c.fit = fitLinear(x, y_rad, what);
  c.runs = runs.size();
  return c;
}

const char* magMethodName(MagMethod m) {
  switch (m) {
    case MagMethod::kErrorSeparation:
      return "error-separation";
    case MagMethod::kEllipsoid:
      return "ellipsoid";
    case MagMethod::kTraditional:
      return "traditional";
  }
  return "?";
}

MagMethod magMethodFromName(const std::string& n) {
  if (n == "error-separation") return MagMethod::kErrorSeparation;
  if (n == "ellipsoid") return MagMethod::kEllipsoid;
  if (n == "traditional") return MagMethod::kTraditional;
  throw CalibrationError("unknown magnetometer method '" + n +
                         "' (methods: error-separation, ellipsoid, traditional)");
}

namespace {
struct Attitude {
  V platform_deg, raw;
  std::size_t samples = 0;
};

std::vector<Attitude> heldAttitudes(const MagSession& s) {
  std::vector<Attitude> out;
  for (std::size_t i = 0; i < s.raw.size() && i < s.platform_deg.size(); ++i) {
    const V& p = s.platform_deg[i];
    if (!p.allFinite()) continue;
    if (out.empty() || (out.back().platform_deg - p).norm() > 1e-9 ||
        (i > 0 && !s.platform_deg[i - 1].allFinite())) {
      out.push_back({p, V::Zero(), 0});
    }
    out.back().raw += s.raw[i];
    ++out.back().samples;
  }
  for (auto& a : out) a.raw /= static_cast<double>(a.samples);
  return out;
}

// Per-axis least squares of eq. 6 for a given dip: raw_i = s_i . u + b_i, u = R^T (cos, 0, sin).
struct SepFit {
  Eigen::Matrix<double, 4, 3> X;  // column i: (s_i, b_i)
  Eigen::Matrix4d inv;
  double ssr = 0;
  std::vector<V> u;
};
SepFit separationFit(const std::vector<Attitude>& att, double dip) {
  const V h_n(std::cos(dip), 0, std::sin(dip));
  const auto n = static_cast<Eigen::Index>(att.size());
  Eigen::MatrixXd A(n, 4), Y(n, 3);
  SepFit f;
  for (Eigen::Index i = 0; i < n; ++i) {
    const V& p = att[static_cast<size_t>(i)].platform_deg;
    const V u = quatFromEuler(deg2rad(p(0)), deg2rad(p(1)), deg2rad(p(2))).conjugate().rotate(h_n);
    f.u.push_back(u);
    A.row(i) << u.transpose(), 1.0;
    Y.row(i) = att[static_cast<size_t>(i)].raw.transpose();
  }
  Eigen::MatrixXd inv;
  f.X = solveNormal(A, Y, "magnetometer error-separation calibration", &inv);
  f.inv = inv;
  f.ssr = (Y - A * f.X).squaredNorm();
  return f;
}
}  // namespace

namespace {

/// The dip [rad] that minimises the residual of eq. 6: a coarse scan over +-89 deg (the residual
/// need not be unimodal over the whole range), then a golden-section search within 5 deg.
double bestDip(const std::vector<Attitude>& att) {
  double a = deg2rad(-89.0), b = deg2rad(89.0);
  const double gr = (std::sqrt(5.0) - 1) / 2;
  double best = a, best_ssr = 1e300;
  for (int i = 0; i <= 36; ++i) {
    const double d = a + (b - a) * i / 36.0;
    const double r = separationFit(att, d).ssr;
    if (r < best_ssr) best_ssr = r, best = d;
  }
  a = std::max(a, best - deg2rad(5.0));
  b = std::min(b, best + deg2rad(5.0));
  double c1 = b - gr * (b - a), c2 = a + gr * (b - a);
  double f1 = separationFit(att, c1).ssr, f2 = separationFit(att, c2).ssr;
  for (int it = 0; it < 60; ++it) {
    if (f1 < f2) {
      b = c2, c2 = c1, f2 = f1, c1 = b - gr * (b - a), f1 = separationFit(att, c1).ssr;
    } else {
      a = c1, c1 = c2, f1 = f2, c2 = a + gr * (b - a), f2 = separationFit(att, c2).ssr;
    }
  }
  return 0.5 * (a + b);
}

/// The error-separation method (eqs. 6-7) on the platform's held attitudes.
void errorSeparation(const MagSession& s, const MagOptions& o, const std::string& what, double unit,
                     MagCalibration& c) {
  const auto att = heldAttitudes(s);
  std::set<std::tuple<long, long, long>> distinct;
  for (const auto& a : att)
    distinct.insert({std::lround(a.platform_deg(0) * 100), std::lround(a.platform_deg(1) * 100),
                     std::lround(a.platform_deg(2) * 100)});
  if (distinct.size() < o.min_attitudes)
    throw CalibrationError(
        what + ": " + std::to_string(distinct.size()) +
        " distinct platform attitudes with encoder readings, at least " +
        std::to_string(o.min_attitudes) +
        " needed (columns platform_yaw_deg, platform_pitch_deg, platform_roll_deg)");
  const double dip = o.dip_deg ? deg2rad(*o.dip_deg) : bestDip(att);
  const SepFit f = separationFit(att, dip);
  c.dip_deg = rad2deg(dip);
  const double n = static_cast<double>(att.size());
  c.residual_rms_lsb = std::sqrt(f.ssr / (3 * n));
  for (int i = 0; i < 3; ++i) {
    const V si = f.X.col(i).head<3>();
    c.model.k(i) = si.norm() / unit;
    c.model.C.row(i) = si.normalized().transpose();
    c.model.b(i) = f.X(3, i);
    // Standard errors from the residual variance of axis i.
    double ssr_i = 0;
    for (std::size_t k = 0; k < att.size(); ++k) {
      const double e = att[k].raw(i) - (si.dot(f.u[k]) + f.X(3, i));
      ssr_i += e * e;
    }
    const double var = ssr_i / std::max(1.0, n - 4);
    const Mat3<double> cov_s = var * f.inv.topLeftCorner<3, 3>();
    const V dir = si.normalized();
    c.k_std(i) = std::sqrt(std::max(0.0, dir.dot(cov_s * dir))) / unit;
    c.b_std(i) = std::sqrt(var * f.inv(3, 3));
    const double transverse = std::sqrt(std::max(0.0, cov_s.trace() - dir.dot(cov_s * dir)));
    c.angle_std_deg.row(i).setConstant(rad2deg(transverse / si.norm()));
    for (std::size_t k = 0; k < att.size(); ++k)
      c.curves.push_back({i, dir.dot(f.u[k]), att[k].raw(i), si.dot(f.u[k]) + f.X(3, i)});
  }
  c.linear = toLinear(c.model);
  std::vector<V> raws;
  for (const auto& a : att) raws.push_back(a.raw);
  qualityOf(c, raws);
}

/// Free-rotation methods use every sample; they need the samples to spread over many
/// directions: per axis, far more than the noise (estimated from successive differences).
void requireSpread(const MagSession& s, const std::string& what) {
  if (s.raw.size() < 50)
    throw CalibrationError(what + ": " + std::to_string(s.raw.size()) +
                           " samples, at least 50 needed");
  V mean = V::Zero(), var = V::Zero(), dvar = V::Zero();
  for (const auto& r : s.raw) mean += r;
  mean /= static_cast<double>(s.raw.size());
  for (std::size_t i = 0; i < s.raw.size(); ++i) {
    var += (s.raw[i] - mean).cwiseAbs2();
    if (i > 0) dvar += (s.raw[i] - s.raw[i - 1]).cwiseAbs2();
  }
  const V spread = (var / static_cast<double>(s.raw.size())).cwiseSqrt();
  const V noise = (dvar / (2.0 * static_cast<double>(s.raw.size() - 1))).cwiseSqrt();
  for (int i = 0; i < 3; ++i)
    if (spread(i) < 10.0 * std::max(noise(i), 0.5))
      throw CalibrationError(what + ": axis " + std::string(1, "xyz"[i]) +
                             " barely changes (all samples at one attitude?): rotate the sensor "
                             "through all directions");
}

/// Ref. [7]: hard iron = the mid-range of each axis, soft iron = its half range.
void traditionalFit(const MagSession& s, const std::string& what, double unit, MagCalibration& c) {
  V lo = V::Constant(1e300), hi = V::Constant(-1e300);
  for (const auto& r : s.raw) lo = lo.cwiseMin(r), hi = hi.cwiseMax(r);
  const V half = 0.5 * (hi - lo);
  if (half.minCoeff() <= 0)
    throw CalibrationError(what +
                           ": an axis never changes: rotate the sensor through all directions");
  c.model.b = 0.5 * (hi + lo);
  c.model.k = half / unit;
  c.model.C.setIdentity();
  c.linear = toLinear(c.model);
}

/// Ref. [5]: algebraic ellipsoid fit x^T A x + 2 v^T x = 1 (9 parameters), then h = W (x - x0)
/// with W the symmetric square root of the normalised shape matrix.
void ellipsoidFit(const MagSession& s, const std::string& what, double unit, MagCalibration& c) {
  const auto n = static_cast<Eigen::Index>(s.raw.size());
  V centre0 = V::Zero();
  for (const auto& r : s.raw) centre0 += r;
  centre0 /= static_cast<double>(n);
  double scale = 0;
  for (const auto& r : s.raw) scale = std::max(scale, (r - centre0).norm());
  if (!(scale > 0)) throw CalibrationError(what + ": all samples are equal");
  Eigen::MatrixXd D(n, 9);
  for (Eigen::Index i = 0; i < n; ++i) {
    const V x = (s.raw[static_cast<size_t>(i)] - centre0) / scale;  // conditioning
    D.row(i) << x(0) * x(0), x(1) * x(1), x(2) * x(2), 2 * x(0) * x(1), 2 * x(0) * x(2),
        2 * x(1) * x(2), 2 * x(0), 2 * x(1), 2 * x(2);
  }
  const Eigen::VectorXd p = solveNormal(D, Eigen::VectorXd::Ones(n), what, nullptr);
  Mat3<double> A;
  A << p(0), p(3), p(4), p(3), p(1), p(5), p(4), p(5), p(2);
  const V v(p(6), p(7), p(8));
  Eigen::SelfAdjointEigenSolver<Mat3<double>> es(A);
  if (es.eigenvalues().minCoeff() <= 0)
    throw CalibrationError(what + ": the samples do not lie on an ellipsoid (too few directions)");
  const V x0 = -A.inverse() * v;
  const double r = 1.0 + x0.dot(A * x0);
  const Mat3<double> E = A / r;
  const Mat3<double> W = symmetricSqrt(E) / scale;  // maps raw - centre to the unit sphere
  c.model.b = centre0 + scale * x0;
  c.linear.M = W * unit;
  c.linear.o = -c.linear.M * c.model.b;
  // For reporting, k and C from M^-1 = diag(k) C (rows normalised).
  const Mat3<double> Minv = c.linear.M.inverse();
  for (int i = 0; i < 3; ++i) {
    c.model.k(i) = Minv.row(i).norm();
    c.model.C.row(i) = Minv.row(i) / c.model.k(i);
  }
}

}  // namespace

MagCalibration calibrateMag(const MagSession& s, MagMethod method, const MagOptions& o) {
  const std::string what = std::string("magnetometer ") + magMethodName(method) + " calibration";
  MagCalibration c;
  c.method = method;
  checkSaturation(s.raw, o.saturation_lsb, what);
  const double unit = o.field_uT > 0 ? o.field_uT : 1.0;
  c.field_unit = o.field_uT > 0 ? "uT" : "any";
  if (method == MagMethod::kErrorSeparation) {
    errorSeparation(s, o, what, unit, c);
    return c;
  }
  requireSpread(s, what);
  if (method == MagMethod::kTraditional)
    traditionalFit(s, what, unit, c);
  else
    ellipsoidFit(s, what, unit, c);
  // Residual: departure of |h| from the field magnitude, expressed in LSB.
  double ssr = 0;
  for (const auto& r : s.raw) {
    const double e = c.linear.apply(r).norm() / unit - 1.0;
    ssr += e * e;
  }
  c.residual_rms_lsb = std::sqrt(ssr / static_cast<double>(s.raw.size())) * c.model.k.mean() * unit;
  qualityOf(c, s.raw);
  return c;
}

}  // namespace azimuth::calib
