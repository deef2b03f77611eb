#include "azimuth/run/sensor_files.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "azimuth/core/math/so3.hpp"
#include "azimuth/io/csv.hpp"

namespace azimuth::run {

namespace {
using V = Vec3<double>;

std::string lower(std::string s) {
  return io::lowerCase(std::move(s));
}

/// The value column for axis `a` (x, y, z) of sensor `kind`.
int valueColumn(const std::vector<std::string>& header, const std::string& kind, char a) {
  const std::string canonical = kind + "_" + a;
  for (const std::string& want : {canonical, std::string(1, a)})
    for (std::size_t i = 0; i < header.size(); ++i)
      if (lower(header[i]) == want) return static_cast<int>(i);
  for (std::size_t i = 0; i < header.size(); ++i) {
    const std::string h = lower(header[i]);
    if (h.size() > 2 && h[0] == a && (h[1] == ' ' || h[1] == '(')) return static_cast<int>(i);
  }
  // phyphox: "Gyroscope x (rad/s)", "Acceleration x (m/s^2)", "Magnetic field x (µT)".
  const std::string word = std::string(" ") + a + " (";
  for (std::size_t i = 0; i < header.size(); ++i)
    if (lower(header[i]).find(word) != std::string::npos) return static_cast<int>(i);
  return -1;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}
}  // namespace

SensorSeries readSensorFile(const std::string& path, const std::string& kind,
                            const io::InputUnits& units, const std::string& columns) {
  SensorSeries s;
  s.path = path;
  s.kind = kind;
  io::CsvReader csv(path);
  const auto& header = csv.header();
  int tc = -1, vc[3] = {-1, -1, -1};
  if (!columns.empty()) {
    std::vector<std::string> names(1);
    for (char c : columns) {
      if (c == ',')
        names.emplace_back();
      else
        names.back().push_back(c);
    }
    if (names.size() != 4)
      throw std::invalid_argument("--columns " + kind + ":" + columns +
                                  ": name four columns, TIME,X,Y,Z");
    const int found[4] = {csv.findColumn({names[0]}), csv.findColumn({names[1]}),
                          csv.findColumn({names[2]}), csv.findColumn({names[3]})};
    for (int i = 0; i < 4; ++i)
      if (found[i] < 0)
        throw io::InputError(path, 1, names[static_cast<std::size_t>(i)],
                             "no such column (--columns " + kind + ":...)");
    tc = found[0];
    for (int i = 0; i < 3; ++i) vc[i] = found[i + 1];
  } else {
    tc = csv.findColumn({"t_s", "t", "time", "timestamp", "time_ns", "time_s", "time (s)",
                         "timestamp_ns", "seconds_elapsed"});
    for (int i = 0; i < 3; ++i) vc[i] = valueColumn(header, kind, "xyz"[i]);
    if (tc < 0)
      throw io::InputError(path, 1, "t",
                           "no time column (t_s, t, time, timestamp, time_ns, ...): name it with "
                           "--columns " +
                               kind + ":TIME,X,Y,Z");
    for (int i = 0; i < 3; ++i)
      if (vc[i] < 0)
        throw io::InputError(path, 1, std::string(1, "xyz"[i]),
                             "no " + std::string(1, "xyz"[i]) + " column for the " + kind + " (" +
                                 kind + "_x, x, or 'X (unit)'): name them with --columns " + kind +
                                 ":TIME,X,Y,Z");
  }
  s.columns =
      header[static_cast<std::size_t>(tc)] + ", " + header[static_cast<std::size_t>(vc[0])] + ", " +
      header[static_cast<std::size_t>(vc[1])] + ", " + header[static_cast<std::size_t>(vc[2])];
  const double scale = kind == "gyr"   ? io::toSi(units.gyr)
                       : kind == "acc" ? io::toSi(units.acc)
                                       : io::toSi(units.mag);
  while (csv.next()) {
    const std::string_view f = csv.field(tc);
    std::int64_t iv = 0;
    const auto r = std::from_chars(f.data(), f.data() + f.size(), iv);
    const bool is_int = r.ec == std::errc() && r.ptr == f.data() + f.size() && !f.empty();
    s.integer_stamps = s.integer_stamps && is_int;
    const double tv = csv.number(tc);
    if (!std::isfinite(tv))
      throw io::InputError(path, csv.lineNumber(), header[static_cast<std::size_t>(tc)],
                           "the time stamp is missing");
    if (!s.stamp.empty() && tv < s.stamp.back())
      throw io::InputError(path, csv.lineNumber(), header[static_cast<std::size_t>(tc)],
                           "time goes backwards");
    s.stamp_int.push_back(is_int ? iv : 0);
    s.stamp.push_back(tv);
    s.v.emplace_back(csv.number(vc[0]) * scale, csv.number(vc[1]) * scale,
                     csv.number(vc[2]) * scale);
  }
  if (s.stamp.empty()) throw io::InputError(path, csv.lineNumber(), "", "no data rows");
  return s;
}

SensorSeries addGravity(const SensorSeries& user, const SensorSeries& gravity, double sign,
                        long& left_out) {
  SensorSeries out = user;
  out.stamp.clear();
  out.stamp_int.clear();
  out.v.clear();
  out.columns = user.columns + " + gravity (" + gravity.columns + ")";
  const double half = 0.5 * medianPeriod(gravity.stamp);
  left_out = 0;
  std::size_t j = 0;
  for (std::size_t i = 0; i < user.stamp.size(); ++i) {
    const double t = user.stamp[i];
    while (j + 1 < gravity.stamp.size() &&
           std::abs(gravity.stamp[j + 1] - t) <= std::abs(gravity.stamp[j] - t))
      ++j;
    if (gravity.stamp.empty() || std::abs(gravity.stamp[j] - t) > half) {
      ++left_out;
      continue;
    }
    out.stamp.push_back(t);
    out.stamp_int.push_back(user.stamp_int[i]);
    out.v.push_back(sign * (user.v[i] + gravity.v[j]));
  }
  if (out.stamp.empty())
    throw std::invalid_argument(user.path + " and " + gravity.path +
                                ": no sample of the one has a sample of the other at its time");
  return out;
}

double medianPeriod(const std::vector<double>& t) {
  std::vector<double> d;
  for (std::size_t j = 1; j < t.size(); ++j) d.push_back(t[j] - t[j - 1]);
  return median(d);
}

std::string alignSeries(std::vector<SensorSeries*> series, io::TimeUnit unit) {
  bool integer = true;
  for (const auto* s : series) integer = integer && s->integer_stamps;
  const double k = io::toSi(unit);
  std::int64_t origin_i = 0;
  double origin = 0;
  for (std::size_t i = 0; i < series.size(); ++i) {
    const auto* s = series[i];
    if (i == 0 || s->stamp_int.front() < origin_i) origin_i = s->stamp_int.front();
    if (i == 0 || s->stamp.front() < origin) origin = s->stamp.front();
  }
  for (auto* s : series) {
    s->t.resize(s->stamp.size());
    for (std::size_t j = 0; j < s->stamp.size(); ++j)
      s->t[j] = integer ? static_cast<double>(s->stamp_int[j] - origin_i) * k
                        : (s->stamp[j] - origin) * k;
    s->period = medianPeriod(s->t);
  }
  return (integer ? std::to_string(origin_i) : io::shortestDecimal(origin)) + " " + io::name(unit);
}

double SensorMerger::Slot::period() const {
  if (n_intervals == 0) return 0;
  const int n = std::min(n_intervals, 16);
  double sum = 0;
  for (int i = 0; i < n; ++i) sum += intervals[i];
  return sum / n;
}

Vec3<double> SensorMerger::carry(Slot& s, double t, const V& w, long& used, long& stale,
                                 long& before) {
  for (const auto& [ts, v] : s.queue) {
    if (!started_ && ts < t) {  // before the first gyro sample: no rotation to carry it by
      ++before;
      continue;
    }
    if (std::isfinite(s.last) && ts > s.last) s.intervals[s.n_intervals++ % 16] = ts - s.last;
    s.last = ts;
    s.v_b = v;
    s.t_at = s.t_sample = ts;
    s.any = true;
    ++used;
  }
  s.queue.clear();
  if (!s.any) return V::Constant(std::nan(""));
  // v_b(t) = dq^* v_b(t_at) dq, dq = exp(w (t - t_at)): fixed in n, seen from the turned body.
  if (t > s.t_at && w.allFinite()) s.v_b = so3::exp(V(w * (t - s.t_at))).conjugate().rotate(s.v_b);
  s.t_at = t;
  const double p = s.period();
  if (p > 0 && t - s.t_sample > 3 * p) {
    ++stale;
    return V::Constant(std::nan(""));
  }
  return s.v_b;
}

void SensorMerger::emit(std::vector<io::ImuSample>& out) {
  io::ImuSample x = pending_;
  x.acc_b = carry(acc_, x.t, x.gyr_b, sum_.acc_used, sum_.acc_stale, sum_.acc_before);
  x.mag_b = carry(mag_, x.t, x.gyr_b, sum_.mag_used, sum_.mag_stale, sum_.mag_before);
  started_ = true;
  has_pending_ = false;
  ++sum_.rows;
  out.push_back(x);
}

void SensorMerger::push(char sensor, double t, const V& v, long line,
                        std::vector<io::ImuSample>& out) {
  if (has_pending_ && t > pending_.t) emit(out);
  if (sensor == 'g') {
    if (has_pending_) emit(out);  // a second gyro sample at the same stamp
    pending_ = io::ImuSample();
    pending_.t = t;
    pending_.gyr_b = v;
    pending_.line = line;
    has_pending_ = true;
  } else {
    (sensor == 'a' ? acc_ : mag_).queue.emplace_back(t, v);
  }
}

void SensorMerger::finish(std::vector<io::ImuSample>& out) {
  if (has_pending_) emit(out);
}

std::vector<io::ImuSample> mergeSensors(const SensorSeries& gyr, const SensorSeries* acc,
                                        const SensorSeries* mag, MergeSummary* summary) {
  // The three series in time order, the gyro first on a tie (the merger's result is the same
  // either way).
  SensorMerger m;
  std::vector<io::ImuSample> out;
  out.reserve(gyr.t.size());
  std::size_t ig = 0, ia = 0, im = 0;
  const auto at = [](const SensorSeries* s, std::size_t i) {
    return s && i < s->t.size() ? s->t[i] : INFINITY;
  };
  while (ig < gyr.t.size() || at(acc, ia) < INFINITY || at(mag, im) < INFINITY) {
    const double tg = at(&gyr, ig), ta = at(acc, ia), tm = at(mag, im);
    if (tg <= ta && tg <= tm) {
      m.push('g', tg, gyr.v[ig], static_cast<long>(ig) + 2, out);
      ++ig;
    } else if (ta <= tm) {
      m.push('a', ta, acc->v[ia], static_cast<long>(ia) + 2, out);
      ++ia;
    } else {
      m.push('m', tm, mag->v[im], static_cast<long>(im) + 2, out);
      ++im;
    }
  }
  m.finish(out);
  if (summary) *summary = m.summary();
  return out;
}

bool ClockOffset::significant(double period) const {
  return segments >= 5 && std::abs(offset_s) >= std::max(0.25 * period, 0.01) &&
         error_best < 0.7 * error_zero;
}

namespace {
/// The gyro's rotation over (a, b] [s], the rate of each gyro interval held over it:
/// dq = prod exp(w dt); returned as its conjugate (a vector fixed in n: v_b(b) = back(v_b(a))).
Quaternion<double> gyroBack(const SensorSeries& g, double a, double b) {
  Quaternion<double> dq = Quaternion<double>::identity();
  auto it = std::upper_bound(g.t.begin(), g.t.end(), a);
  double t = a;
  for (; it != g.t.end() && t < b; ++it) {
    const double end = std::min(*it, b);
    const V& w = g.v[static_cast<std::size_t>(it - g.t.begin())];
    if (end > t && w.allFinite()) dq = dq * so3::exp(V(w * (end - t)));
    t = end;
  }
  return dq.conjugate();
}
double angle(const V& a, const V& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}
}  // namespace

ClockOffset estimateClockOffset(const SensorSeries& gyr, const SensorSeries& s, double from_t) {
  ClockOffset r;
  // Segments of ~0.2 s of the sensor's own samples in which its direction turned by 3 deg.
  std::vector<std::pair<std::size_t, std::size_t>> segs;
  std::size_t b =
      static_cast<std::size_t>(std::lower_bound(s.t.begin(), s.t.end(), from_t) - s.t.begin());
  for (std::size_t k = b + 1; k < s.t.size() && segs.size() < 400; ++k) {
    if (s.t[k] - s.t[b] < 0.2) continue;
    if (!segs.empty() && s.t[k] - s.t[segs.front().first] > 60) break;
    if (s.v[b].allFinite() && s.v[k].allFinite() && angle(s.v[b], s.v[k]) > 3 * kPi<double> / 180 &&
        s.t[b] - 0.5 > gyr.t.front() && s.t[k] + 0.5 < gyr.t.back())
      segs.emplace_back(b, k);
    b = k;
  }
  r.segments = static_cast<int>(segs.size());
  if (segs.size() < 5) return r;
  for (const auto& [i, j] : segs)
    r.t_mean += 0.5 * (s.t[i] + s.t[j]) / static_cast<double>(segs.size());
  const auto error = [&](double d) {
    double sum = 0;
    for (const auto& [i, j] : segs) {
      const V u = s.v[i].normalized(), v = s.v[j].normalized();
      sum += angle(gyroBack(gyr, s.t[i] + d, s.t[j] + d).rotate(u), v);
    }
    return sum / static_cast<double>(segs.size());
  };
  r.error_zero = error(0);
  r.error_best = r.error_zero;
  for (int k = -100; k <= 100; ++k) {
    const double d = 0.005 * k, e = error(d);
    if (e < r.error_best) r.error_best = e, r.offset_s = d;
  }
  return r;
}

bool ClockDrift::significant(double period) const {
  const auto fits = [](const ClockOffset& c) {
    return c.segments >= 5 && (c.offset_s == 0 || c.error_best < 0.7 * c.error_zero);
  };
  return fits(start) && fits(end) && t_end - t_start >= 60 &&
         std::abs(end.offset_s - start.offset_s) >= std::max(0.25 * period, 0.01);
}

ClockDrift estimateClockDrift(const SensorSeries& gyr, const SensorSeries& s) {
  ClockDrift d;
  if (s.t.empty()) return d;
  d.start = estimateClockOffset(gyr, s);
  d.end = estimateClockOffset(gyr, s, s.t.back() - 90);
  d.t_start = d.start.t_mean;
  d.t_end = d.end.t_mean;
  if (d.start.segments < 5 || d.end.segments < 5 || !(d.t_end > d.t_start)) return d;
  const double rate = (d.end.offset_s - d.start.offset_s) / (d.t_end - d.t_start);
  d.ppm = rate * 1e6;
  d.offset_s = d.start.offset_s + rate * (s.t.front() - d.t_start);
  return d;
}

std::string clockOffsetProblem(const SensorSeries& gyr, const SensorSeries& s) {
  const char* name = s.kind == "acc" ? "accelerometer" : "magnetometer";
  const ClockDrift drift = estimateClockDrift(gyr, s);
  if (drift.significant(s.period)) {
    char b[400];
    std::snprintf(b, sizeof(b),
                  "%s: its clock drifts against the gyroscope's: its stamps are %.0f ms %s at "
                  "%.0f s and %.0f ms %s at %.0f s (%.0f ppm %s): add --offset-s %s=%.3f%+.0fppm",
                  name, std::abs(drift.start.offset_s) * 1e3,
                  drift.start.offset_s > 0 ? "early" : "late", drift.t_start,
                  std::abs(drift.end.offset_s) * 1e3, drift.end.offset_s > 0 ? "early" : "late",
                  drift.t_end, std::abs(drift.ppm), drift.ppm > 0 ? "slow" : "fast", s.kind.c_str(),
                  drift.offset_s, drift.ppm);
    return b;
  }
  const ClockOffset& c = drift.start;  // the offset over the first 60 s that turn
  if (!c.significant(s.period)) return "";
  char b[320];
  std::snprintf(b, sizeof(b),
                "%s: its stamps are %.0f ms %s against the gyroscope's (its turning fits best "
                "shifted by %+.3f s: %.2g deg off on average there, %.2g deg as stamped): add "
                "--offset-s %s=%.3f",
                name, std::abs(c.offset_s) * 1e3, c.offset_s > 0 ? "early" : "late", c.offset_s,
                c.error_best * 180 / kPi<double>, c.error_zero * 180 / kPi<double>, s.kind.c_str(),
                c.offset_s);
  return b;
}

}  // namespace azimuth::run
