#include "azimuth/run/unit_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "azimuth/core/math/so3.hpp"

namespace azimuth::run {

namespace {
using V = Vec3<double>;

double median(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  if (v.empty()) return std::nan("");
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), f, a, b, c);
  return buf;
}

double angleBetween(const V& a, const V& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// How well gyro rates scaled by `c` carry each segment's start direction to its end direction
// (mean angle error [rad] over the segments), for the acc and, if present, the mag directions.
struct Segment {
  std::size_t begin, end;
};
double rotationError(const std::vector<io::ImuSample>& s, const std::vector<V>& gyr,
                     const std::vector<V>& acc, const std::vector<V>& mag,
                     const std::vector<Segment>& segs, double c) {
  double sum = 0;
  int n = 0;
  for (const auto& g : segs) {
    Quaternion<double> dq = Quaternion<double>::identity();
    for (std::size_t k = g.begin + 1; k <= g.end; ++k) {
      const double dt = s[k].t - s[k - 1].t;
      if (!(dt > 0) || !gyr[k].allFinite()) continue;
      dq = dq * so3::exp(V(c * gyr[k] * dt));
    }
    // f_b(end) = dq^* f_b(begin) dq for a vector fixed in the navigation frame.
    const Quaternion<double> back = dq.conjugate();
    sum += angleBetween(back.rotate(acc[g.begin]), acc[g.end]);
    ++n;
    if (!mag.empty() && mag[g.begin].allFinite() && mag[g.end].allFinite()) {
      sum += angleBetween(back.rotate(mag[g.begin]), mag[g.end]);
      ++n;
    }
  }
  return n > 0 ? sum / n : std::nan("");
}
}  // namespace

bool magUnitIsAny(const io::InputUnits& units, const SensorCalibration<double>& cal) {
  return units.mag == io::MagUnit::kAny || (cal.has_mag && cal.mag_unit_any);
}

UnitCheckResult checkUnits(const std::vector<io::ImuSample>& window, const FuseOptions& o,
                           bool has_mag) {
  UnitCheckInput ci;
  ci.samples = &window;
  ci.units = o.input.units;
  ci.calibration = &o.calibration;
  ci.has_mag = has_mag && !o.ignore_mag;
  ci.time_used = o.rate_hz <= 0;
  return checkUnits(ci);
}

std::string mismatchMessage(const std::string& source, std::size_t rows, const UnitCheckResult& r) {
  std::string msg = source + ": the first " + std::to_string(rows) +
                    " rows do not fit the units they are read in:";
  for (const auto& p : r.problems) msg += "\n  " + p;
  return msg + "\n(--no-unit-check fuses anyway)";
}

namespace {

/// The window's readings after the calibration, their norms, and the time steps.
struct Readings {
  std::vector<V> gyr, acc, mag;
  std::vector<double> acc_n, acc_raw_n, mag_n, mag_raw_n, gyr_n, dts;
};

Readings gather(const std::vector<io::ImuSample>& s, const SensorCalibration<double>& cal) {
  Readings d;
  for (std::size_t k = 0; k < s.size(); ++k) {
    V g = s[k].gyr_b, a = s[k].acc_b, m = s[k].mag_b;
    d.acc_raw_n.push_back(a.norm());
    d.mag_raw_n.push_back(m.norm());
    cal.apply(g, a, m);
    d.gyr.push_back(g);
    d.acc.push_back(a);
    d.mag.push_back(m);
    d.acc_n.push_back(a.norm());
    d.mag_n.push_back(m.norm());
    d.gyr_n.push_back(g.norm());
    if (k > 0) d.dts.push_back(s[k].t - s[k - 1].t);
  }
  return d;
}

/// The time stamps' unit. Returns the factor that makes the stamps plausible: 1 when they are,
/// that of the unit suggested when they are not, 0 when no unit makes them so.
/// The unit, of s, ms, us and ns, in which stamps read at `rate_hz` in `stated` have a plausible
/// rate (1 Hz to 20 kHz): `stated` itself when they do. False when none gives one.
bool plausibleTimeUnit(double rate_hz, io::TimeUnit stated, io::TimeUnit& unit) {
  const auto plausible = [](double r) { return r >= 1.0 && r <= 20000.0; };
  unit = stated;
  if (plausible(rate_hz)) return true;
  for (io::TimeUnit u : {io::TimeUnit::kS, io::TimeUnit::kMs, io::TimeUnit::kUs, io::TimeUnit::kNs})
    if (u != stated && plausible(rate_hz * io::toSi(stated) / io::toSi(u))) {
      unit = u;
      return true;
    }
  return false;
}

/// The time stamps' unit. Returns the factor that makes the stamps plausible: 1 when they are,
/// that of the unit suggested when they are not, 0 when no unit makes them so.
double checkTime(const UnitCheckInput& in, UnitCheckResult& r) {
  if (!in.time_used || !std::isfinite(r.dt)) return 1.0;
  const double rate = 1.0 / r.dt;
  io::TimeUnit u;
  const bool found = plausibleTimeUnit(rate, in.units.time, u);
  if (found && u == in.units.time) return 1.0;
  std::string msg = fmt("time: the rows are %.3g s apart (%.3g Hz) read in ", r.dt, rate) +
                    io::name(in.units.time);
  if (found)
    msg += std::string("; in ") + io::name(u) +
           fmt(" it would be %.4g Hz: add --time-unit ",
               rate * io::toSi(in.units.time) / io::toSi(u)) +
           io::name(u);
  r.problems.push_back(msg + " (or --rate HZ)");
  return found ? io::toSi(u) / io::toSi(in.units.time) : 0.0;
}

void checkAccelerometer(const UnitCheckInput& in, const SensorCalibration<double>& cal,
                        const Readings& d, UnitCheckResult& r) {
  const double raw = median(d.acc_raw_n);         // as read, in m/s^2 by the stated unit
  const double v = raw / io::toSi(in.units.acc);  // the numbers in the file
  std::string msg =
      fmt("accelerometer: |acc| at the start is %.4g m/s^2, not about 9.8", r.acc_norm);
  if (cal.has_acc) {
    if (raw >= 3.0 && raw <= 30.0)
      msg +=
          fmt(" after the calibration, but %.4g m/s^2 before it: the columns look calibrated "
              "already (drop --calibration, or use a file without an accelerometer section)",
              raw);
    else
      msg += ": the calibration does not fit these readings (is it this sensor's?)";
  } else if (in.units.acc == io::AccUnit::kMPerS2 && v >= 0.3 && v <= 3.0) {
    msg += fmt(": the numbers (%.4g) look like g; add --acc-unit g", v);
  } else if (in.units.acc == io::AccUnit::kG && v >= 3.0 && v <= 30.0) {
    msg += fmt(": the numbers (%.4g) look like m/s^2; use --acc-unit m/s2", v);
  } else if (v > 100.0) {
    msg +=
        fmt(": the numbers (%.4g) look like raw counts (LSB); give --calibration FILE "
            "(azimuth calibrate accel) or convert them to m/s^2",
            v);
  } else {
    msg +=
        ": check --acc-unit and the columns (" + std::string(io::name(in.units.acc)) + " assumed)";
  }
  r.problems.push_back(msg);
}

void checkMagnetometer(const UnitCheckInput& in, const SensorCalibration<double>& cal,
                       const Readings& d, UnitCheckResult& r) {
  if (in.has_mag && std::isfinite(r.mag_norm)) {
    const bool any = magUnitIsAny(in.units, cal);
    if (!any && (r.mag_norm < 15.0 || r.mag_norm > 120.0)) {
      const double raw = median(d.mag_raw_n);
      const double v = raw / io::toSi(in.units.mag);
      std::string msg = fmt(
          "magnetometer: |mag| at the start is %.4g uT, outside the Earth's 20-65 uT", r.mag_norm);
      if (cal.has_mag) {
        if (raw >= 15.0 && raw <= 120.0)
          msg +=
              fmt(" after the calibration, but %.4g uT before it: the columns look calibrated "
                  "already (drop --calibration)",
                  raw);
        else
          msg += ": the calibration does not fit these readings (is it this sensor's?)";
      } else if (v >= 0.1 && v < 0.8) {
        msg += fmt(": the numbers (%.4g) look like gauss; add --mag-unit G", v);
      } else if (v >= 0.8 && v <= 1.25) {
        msg += fmt(": the numbers (%.4g) look normalised (|m| = 1); add --mag-unit any", v);
      } else if (v >= 100.0 && v <= 800.0) {
        msg +=
            fmt(": the numbers (%.4g) look like mG (--mag-unit mG) or raw counts (--calibration "
                "FILE, azimuth calibrate mag)",
                v);
      } else if (v >= 10000.0 && v <= 150000.0) {
        msg += fmt(": the numbers (%.4g) look like nT; add --mag-unit nT", v);
      } else {
        msg +=
            fmt(": the numbers (%.4g) look like raw counts or an unknown unit; give "
                "--calibration FILE (azimuth calibrate mag) or --mag-unit any",
                v);
      }
      r.problems.push_back(msg);
    }
  }
}

/// Segments of 0.2 s in which the acc or mag direction turned by more than 3 deg.
std::vector<Segment> rotationSegments(const std::vector<io::ImuSample>& s,
                                      const std::vector<V>& acc_dir,
                                      const std::vector<V>& mag_dir) {
  const double seg_s = 0.2;
  std::vector<Segment> segs;
  std::size_t b = 0;
  for (std::size_t k = 1; k < s.size(); ++k) {
    if (s[k].t - s[b].t < seg_s) continue;
    const double turned = std::max(angleBetween(acc_dir[b], acc_dir[k]),
                                   mag_dir.empty() ? 0.0 : angleBetween(mag_dir[b], mag_dir[k]));
    if (acc_dir[b].allFinite() && acc_dir[k].allFinite() && turned > 3.0 * kPi<double> / 180)
      segs.push_back({b, k});
    b = k;
  }
  return segs;
}

/// The gyro scale that explains how the acc and mag directions turned over the segments.
void checkGyroscopeByRotation(const UnitCheckInput& in, const SensorCalibration<double>& cal,
                              const Readings& d, const std::vector<V>& acc_dir,
                              const std::vector<V>& mag_dir, const std::vector<Segment>& segs,
                              UnitCheckResult& r) {
  const auto& s = *in.samples;
  const auto& gyr = d.gyr;
  const double e1 = rotationError(s, gyr, acc_dir, mag_dir, segs, 1.0);
  double best = e1, best_c = 1.0;
  // The unit mistakes (pi/180 and 180/pi) exactly, and raw-count scales on a grid of half
  // decades from 1e-4 to 1e4, refined by quarter decades around the best.
  const auto tryScale = [&](double c) {
    const double e = rotationError(s, gyr, acc_dir, mag_dir, segs, c);
    if (e < best) best = e, best_c = c;
  };
  tryScale(kPi<double> / 180);
  tryScale(180 / kPi<double>);
  for (int k = -8; k <= 8; ++k)
    if (k != 0) tryScale(std::pow(10.0, k / 2.0));
  const double coarse = best_c;
  for (double f : {std::pow(10.0, -0.25), std::pow(10.0, 0.25)}) tryScale(coarse * f);
  r.gyr_scale_fit = best_c;
  if ((best_c < 0.5 || best_c > 2.0) && best < 0.5 * e1) {
    const double deg = kPi<double> / 180;
    std::string msg =
        fmt("gyroscope: the rates would have to be scaled by %.3g to turn the "
            "accelerometer and magnetometer directions as they turned",
            best_c);
    if (!cal.has_gyr && in.units.gyr == io::GyrUnit::kRadPerS && best_c > deg / 1.6 &&
        best_c < deg * 1.6)
      msg += ": the numbers look like deg/s; add --gyr-unit deg/s";
    else if (!cal.has_gyr && in.units.gyr == io::GyrUnit::kDegPerS && best_c > 1.6 / deg / 2.56 &&
             best_c < 1.6 / deg)
      msg += ": the numbers look like rad/s; use --gyr-unit rad/s";
    else if (cal.has_gyr)
      msg +=
          ": the calibration does not fit these readings (or the columns are calibrated "
          "already)";
    else
      msg +=
          ": raw counts? give --calibration FILE (azimuth calibrate gyro) or convert them "
          "to rad/s";
    r.problems.push_back(msg);
  }
}

/// Too still to judge by rotation: only a rate no gyro has at rest is flagged.
void checkGyroscopeAtRest(const UnitCheckInput& in, const SensorCalibration<double>& cal,
                          const Readings& d, const std::vector<V>& acc_dir,
                          const std::vector<V>& mag_dir, UnitCheckResult& r) {
  const auto& acc_n = d.acc_n;
  // Too still to judge by rotation: a gyro at rest reads near zero in either unit, so only a
  // rate no MEMS gyro has at rest (> 0.5 rad/s) is flagged, and only when the sensor is
  // known to be at rest: |acc| steady and neither the acc nor the mag direction turning by
  // more than 2 deg (without a magnetometer a turn about the vertical cannot be seen).
  double acc_lo = 1e300, acc_hi = -1e300, turned = 0;
  for (std::size_t k = 0; k < acc_n.size(); ++k) {
    if (!std::isfinite(acc_n[k])) continue;
    acc_lo = std::min(acc_lo, acc_n[k]);
    acc_hi = std::max(acc_hi, acc_n[k]);
    turned = std::max(turned, angleBetween(acc_dir.front(), acc_dir[k]));
    if (!mag_dir.empty() && mag_dir[k].allFinite() && mag_dir.front().allFinite())
      turned = std::max(turned, angleBetween(mag_dir.front(), mag_dir[k]));
  }
  const bool at_rest = in.has_mag && acc_hi - acc_lo < 0.5 && turned < 2 * kPi<double> / 180;
  if (at_rest && r.gyr_norm > 0.5) {
    std::string msg =
        fmt("gyroscope: at rest (the accelerometer steady) it reads %.3g rad/s "
            "(%.3g deg/s)",
            r.gyr_norm, r.gyr_norm * 180 / kPi<double>);
    msg += cal.has_gyr ? ": the calibration does not fit these readings"
           : in.units.gyr == io::GyrUnit::kRadPerS
               ? ": the numbers look like deg/s (add --gyr-unit deg/s) or raw counts"
               : ": raw counts? give --calibration FILE or convert them";
    r.problems.push_back(msg);
  }
}

}  // namespace

double windowSpan(const std::vector<io::ImuSample>& w, io::TimeUnit stated) {
  if (w.size() < 2) return 0;
  const double span = w.back().t - w.front().t;
  if (!(span > 0)) return span;
  io::TimeUnit u;
  if (!plausibleTimeUnit(static_cast<double>(w.size() - 1) / span, stated, u)) return span;
  return span * io::toSi(u) / io::toSi(stated);
}

UnitCheckResult checkUnits(const UnitCheckInput& in) {
  UnitCheckResult r;
  const auto& s = *in.samples;
  const SensorCalibration<double> none;
  const SensorCalibration<double>& cal = in.calibration ? *in.calibration : none;
  const Readings d = gather(s, cal);
  r.acc_norm = median(d.acc_n);
  r.mag_norm = in.has_mag ? median(d.mag_n) : std::nan("");
  r.gyr_norm = median(d.gyr_n);
  std::vector<double> pos;
  for (double dt : d.dts)
    if (dt > 0) pos.push_back(dt);
  r.dt = median(pos);
  if (s.size() < 2) return r;
  if (in.time_used && pos.empty())  // equal stamps, or stamps too large to tell apart (1e300 + t)
    r.problems.push_back("time: the time stamps do not advance (" + std::to_string(s.size()) +
                         fmt(" rows, every one at t = %.6g s)", s.front().t) +
                         ": give --rate HZ (a fixed rate), or name the time column with --columns");
  const double time_scale = checkTime(in, r);
  const bool acc_ok = r.acc_norm >= 3.0 && r.acc_norm <= 30.0;
  if (std::isfinite(r.acc_norm) && !acc_ok) checkAccelerometer(in, cal, d, r);
  checkMagnetometer(in, cal, d, r);
  // The gyroscope is judged on the same window, so that one attempt reports every mismatch: its
  // rates are integrated over the stamps, read in the time unit suggested when the stated one
  // does not fit, and compared with the turning of the accelerometer's direction, which a g /
  // m/s^2 mix-up leaves as it is (raw counts, with their offsets, do not).
  const double g = kStandardGravity<double>;
  const bool acc_directions_ok = acc_ok || (r.acc_norm * g >= 3.0 && r.acc_norm * g <= 30.0) ||
                                 (r.acc_norm / g >= 3.0 && r.acc_norm / g <= 30.0);
  if (!acc_directions_ok || !(time_scale > 0) || (s.back().t - s.front().t) * time_scale < 0.5)
    return r;
  std::vector<io::ImuSample> rescaled;
  UnitCheckInput timed = in;
  if (time_scale != 1.0) {
    rescaled = s;
    for (auto& x : rescaled) x.t = s.front().t + (x.t - s.front().t) * time_scale;
    timed.samples = &rescaled;
  }
  std::vector<V> acc_dir(d.acc.size()), mag_dir;
  for (std::size_t k = 0; k < d.acc.size(); ++k) acc_dir[k] = d.acc[k].normalized();
  if (in.has_mag) {
    mag_dir.resize(d.mag.size());
    for (std::size_t k = 0; k < d.mag.size(); ++k) mag_dir[k] = d.mag[k].normalized();
  }
  const std::vector<Segment> segs = rotationSegments(*timed.samples, acc_dir, mag_dir);
  r.rotation_segments = static_cast<int>(segs.size());
  if (segs.size() >= 5)
    checkGyroscopeByRotation(timed, cal, d, acc_dir, mag_dir, segs, r);
  else
    checkGyroscopeAtRest(timed, cal, d, acc_dir, mag_dir, r);
  return r;
}

}  // namespace azimuth::run
