#include "azimuth/run/unit_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "azimuth/core/math/so3.hpp"
#include "azimuth/io/axes.hpp"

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

struct Segment {
  std::size_t begin, end;
};

/// The rotation dq_k over each segment from the gyro rates scaled by `c`: for a vector fixed in
/// the navigation frame, f_b(end) = dq^* f_b(begin) dq; returned as that conjugate, `back`.
std::vector<Quaternion<double>> segmentRotations(const std::vector<io::ImuSample>& s,
                                                 const std::vector<V>& gyr,
                                                 const std::vector<Segment>& segs, double c) {
  std::vector<Quaternion<double>> out;
  out.reserve(segs.size());
  for (const auto& g : segs) {
    Quaternion<double> dq = Quaternion<double>::identity();
    for (std::size_t k = g.begin + 1; k <= g.end; ++k) {
      const double dt = s[k].t - s[k - 1].t;
      if (!(dt > 0) || !gyr[k].allFinite()) continue;
      dq = dq * so3::exp(V(c * gyr[k] * dt));
    }
    out.push_back(dq.conjugate());
  }
  return out;
}

/// Sum and count of the angles [rad] between where the rotations carry each segment's start
/// direction `dir` (taken through the axes `r`: r dir) and its end direction.
struct AngleSum {
  double sum = 0;
  int n = 0;
  double mean() const { return n > 0 ? sum / n : std::nan(""); }
};
AngleSum directionErrors(const std::vector<Quaternion<double>>& back, const std::vector<V>& dir,
                         const std::vector<Segment>& segs, const Mat3<double>& r) {
  AngleSum a;
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const V& u = dir[segs[i].begin];
    const V& v = dir[segs[i].end];
    if (!u.allFinite() || !v.allFinite()) continue;
    a.sum += angleBetween(back[i].rotate(V(r * u)), V(r * v));
    ++a.n;
  }
  return a;
}
double directionError(const std::vector<Quaternion<double>>& back, const std::vector<V>& dir,
                      const std::vector<Segment>& segs, const Mat3<double>& r) {
  return directionErrors(back, dir, segs, r).mean();
}

// How well gyro rates scaled by `c` carry each segment's start direction to its end direction
// (mean angle error [rad] over the segments), for the acc and, if present, the mag directions.
double rotationError(const std::vector<io::ImuSample>& s, const std::vector<V>& gyr,
                     const std::vector<V>& acc, const std::vector<V>& mag,
                     const std::vector<Segment>& segs, double c) {
  const auto back = segmentRotations(s, gyr, segs, c);
  const Mat3<double> id = Mat3<double>::Identity();
  AngleSum a = directionErrors(back, acc, segs, id);
  if (!mag.empty()) {
    const AngleSum m = directionErrors(back, mag, segs, id);
    a.sum += m.sum;
    a.n += m.n;
  }
  return a.mean();
}

/// The signed permutation of a sensor's axes that best explains how its direction turned.
struct AxesFit {
  int best = 0;            ///< index into io::rightHandedPermutations() (0: as read)
  double as_read = 0;      ///< directionError as read [rad]
  double best_error = 0;   ///< and through the best permutation [rad]
  bool undecided = false;  ///< two axis orders explain the turning about equally well
  bool found() const { return best != 0; }
};

/// A permutation is named only when it explains the motion clearly: under half the error as
/// read, a mean error below 8 deg, the axes as read off by more than 1.5 deg and 15 % of the
/// segments' mean turn, and no other order within 1.5 times its error (a turn about one axis
/// leaves the others open: then the fit is undecided, and a longer window is looked at).
AxesFit fitAxes(const std::vector<Quaternion<double>>& back, const std::vector<V>& dir,
                const std::vector<Segment>& segs) {
  const auto& perms = io::rightHandedPermutations();
  AxesFit f;
  f.as_read = directionError(back, dir, segs, perms[0]);
  f.best_error = f.as_read;
  if (!std::isfinite(f.as_read)) return f;
  double best = f.as_read, second = 1e300;
  int best_i = 0;
  for (std::size_t i = 1; i < perms.size(); ++i) {
    const double e = directionError(back, dir, segs, perms[i]);
    if (e < best) {
      second = best;
      best = e;
      best_i = static_cast<int>(i);
    } else if (e < second) {
      second = e;
    }
  }
  // The mean turn of the segments by the gyro: a wrong order's error grows with it.
  double turn = 0;
  for (const auto& q : back) turn += 2 * std::acos(std::min(1.0, std::abs(q.w)));
  turn /= static_cast<double>(back.size());
  const double deg = kPi<double> / 180;
  const bool clear =
      best < 0.5 * f.as_read && best < 8 * deg && f.as_read > std::max(1.5 * deg, 0.15 * turn);
  f.undecided = second < 1.5 * best && (best_i != 0 ? clear : second < 8 * deg);
  if (best_i != 0 && clear && !f.undecided) {
    f.best = best_i;
    f.best_error = best;
  }
  return f;
}

}  // namespace

bool magUnitIsAny(const io::InputUnits& units, const SensorCalibration<double>& cal) {
  return units.mag == io::MagUnit::kAny || (cal.has_mag && cal.mag_unit_any);
}

UnitCheckResult checkUnits(const std::vector<io::ImuSample>& window, const FuseOptions& o,
                           bool has_mag, bool motion_only) {
  UnitCheckInput ci;
  ci.samples = &window;
  ci.units = o.input.units;
  ci.calibration = &o.calibration;
  ci.has_mag = has_mag && !o.ignore_mag;
  ci.time_used = o.rate_hz <= 0;
  ci.motion_only = motion_only;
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

/// The axes flag that gives `sensor` the mounting `total` (its axes in the body frame), as the
/// message says it: the flag alone, or, past a mounting already given, what it would have to be.
std::string axesAdvice(const char* flag, const Mat3<double>& total, const Mat3<double>& given,
                       bool has_mount) {
  const std::string name = io::describeAxes(total);
  if (!has_mount || given.isIdentity(1e-12)) return std::string(": add ") + flag + " " + name;
  return std::string(": its axes would be ") + name + " of the body's, not " +
         io::describeAxes(given) + " as the mounting given (" + flag + ", --axes) makes them";
}

/// The accelerometer's and magnetometer's axes against the gyroscope's: the signed permutation
/// that explains how each direction turned with the gyro rates scaled by `c`. A permutation found
/// is applied to the directions (so that the gyro's scale is judged on them); true if one was.
bool checkAxes(const UnitCheckInput& in, const Readings& d, std::vector<V>& acc_dir,
               std::vector<V>& mag_dir, const std::vector<Segment>& segs, double c,
               UnitCheckResult& r) {
  const auto back = segmentRotations(*in.samples, d.gyr, segs, c);
  const AxesFit fa = fitAxes(back, acc_dir, segs);
  const AxesFit fm = mag_dir.empty() ? AxesFit{} : fitAxes(back, mag_dir, segs);
  r.axes_undecided = fa.undecided || fm.undecided;
  if (!fa.found() && !fm.found()) return false;
  const auto& perms = io::rightHandedPermutations();
  const SensorCalibration<double> none;
  const SensorCalibration<double>& cal = in.calibration ? *in.calibration : none;
  const double deg = 180 / kPi<double>;
  const auto off = [&](const AxesFit& f) {
    return fmt(" (its direction off by %.2g deg on average that way, %.3g deg as read)",
               f.best_error * deg, f.as_read * deg);
  };
  if (fa.found() && fm.found() && fa.best == fm.best) {
    // Both turn the same wrong way: the gyroscope is the odd one. With the accelerometer's axes
    // as the body's, the gyroscope's are P^T of them.
    const Mat3<double>& p = perms[static_cast<std::size_t>(fa.best)];
    r.problems.push_back(
        "gyroscope: the accelerometer and the magnetometer both turn as if their axes were " +
        io::axesName(p) + " of the gyroscope's" + off(fm) +
        axesAdvice("--gyr-axes", p.transpose() * cal.gyr_mount, cal.gyr_mount, cal.has_mount));
  } else {
    const auto report = [&](const AxesFit& f, const char* sensor, const char* flag,
                            const Mat3<double>& given) {
      if (!f.found()) return;
      const Mat3<double>& p = perms[static_cast<std::size_t>(f.best)];
      r.problems.push_back(std::string(sensor) + ": it turns as if its axes were " +
                           io::axesName(p) + " of the gyroscope's" + off(f) +
                           axesAdvice(flag, p * given, given, cal.has_mount));
    };
    report(fa, "accelerometer", "--acc-axes", cal.acc_mount);
    report(fm, "magnetometer", "--mag-axes", cal.mag_mount);
  }
  for (auto* dirs : {&acc_dir, &mag_dir}) {
    const AxesFit& f = dirs == &acc_dir ? fa : fm;
    if (f.found())
      for (auto& v : *dirs) v = perms[static_cast<std::size_t>(f.best)] * v;
  }
  return true;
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
  // The directions are compared with the first finite one of each sensor (a sensor that
  // starts later, one file per sensor, has NaN rows first).
  const auto firstFinite = [](const std::vector<V>& dirs) {
    for (const auto& v : dirs)
      if (v.allFinite()) return v;
    return V(V::Constant(std::nan("")));
  };
  const V acc0 = firstFinite(acc_dir), mag0 = mag_dir.empty() ? V::Zero() : firstFinite(mag_dir);
  double acc_lo = 1e300, acc_hi = -1e300, turned = 0;
  int acc_seen = 0, mag_seen = 0;
  for (std::size_t k = 0; k < acc_n.size(); ++k) {
    if (!std::isfinite(acc_n[k])) continue;
    ++acc_seen;
    acc_lo = std::min(acc_lo, acc_n[k]);
    acc_hi = std::max(acc_hi, acc_n[k]);
    turned = std::max(turned, angleBetween(acc0, acc_dir[k]));
    if (!mag_dir.empty() && mag_dir[k].allFinite() && mag0.allFinite()) {
      ++mag_seen;
      turned = std::max(turned, angleBetween(mag0, mag_dir[k]));
    }
  }
  // At rest only on the evidence of enough of both sensors' samples.
  const bool at_rest = in.has_mag && acc_seen >= 10 && mag_seen >= 3 && acc_hi - acc_lo < 0.5 &&
                       turned < 2 * kPi<double> / 180;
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
  if (!acc_directions_ok || !(time_scale > 0) || (s.back().t - s.front().t) * time_scale < 0.5) {
    if (in.motion_only) r.problems.clear();
    return r;
  }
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
  if (in.motion_only) r.problems.clear();  // the first window's checks say those
  if (segs.size() >= kMinRotationSegments) {
    // The axes first, so that a magnetometer mounted another way does not pass for a gyro scale;
    // a gyro scale found (deg/s read as rad/s) is then used to look at the axes once more.
    const std::vector<V> acc_read = acc_dir, mag_read = mag_dir;
    const bool axes = checkAxes(timed, d, acc_dir, mag_dir, segs, 1.0, r);
    const std::size_t gyr_flagged = r.problems.size();
    checkGyroscopeByRotation(timed, cal, d, acc_dir, mag_dir, segs, r);
    if (!axes && gyr_flagged < r.problems.size()) {  // the gyro's scale was wrong
      acc_dir = acc_read;
      mag_dir = mag_read;
      const bool undecided = r.axes_undecided;
      checkAxes(timed, d, acc_dir, mag_dir, segs, r.gyr_scale_fit, r);
      r.axes_undecided = r.axes_undecided || undecided;
    }
  } else if (!in.motion_only) {
    checkGyroscopeAtRest(timed, cal, d, acc_dir, mag_dir, r);
  }
  return r;
}

}  // namespace azimuth::run
