#include "azimuth/run/sensor_files.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include "azimuth/core/math/so3.hpp"
#include "azimuth/io/csv.hpp"

namespace azimuth::run {

namespace {
using V = Vec3<double>;

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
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
    std::vector<double> d;
    for (std::size_t j = 1; j < s->t.size(); ++j) d.push_back(s->t[j] - s->t[j - 1]);
    s->period = median(d);
  }
  return (integer ? std::to_string(origin_i) : io::shortestDecimal(origin)) + " " + io::name(unit);
}

namespace {
/// The latest sample of one slow sensor, carried along the gyro's rotation.
struct Held {
  const SensorSeries* s = nullptr;
  std::size_t next = 0;  ///< the next sample not yet taken
  V v_b = V::Constant(std::nan(""));
  double t_at = 0;      ///< the time v_b is expressed at [s]
  double t_sample = 0;  ///< the time of the sample held [s]
  bool any = false;

  /// The value at gyro time t, the gyro rate w holding over the interval that ends at t.
  V at(double t, const V& w, long& used, long& stale) {
    if (!s) return V::Constant(std::nan(""));
    while (next < s->t.size() && s->t[next] <= t) {  // the newest sample up to t
      v_b = s->v[next];
      t_at = t_sample = s->t[next];
      any = true;
      ++used;
      ++next;
    }
    if (!any) return V::Constant(std::nan(""));
    // v_b(t) = dq^* v_b(t_at) dq, dq = exp(w (t - t_at)): fixed in n, seen from the turned body.
    if (t > t_at && w.allFinite()) v_b = so3::exp(V(w * (t - t_at))).conjugate().rotate(v_b);
    t_at = t;
    if (t - t_sample > 3 * std::max(s->period, 1e-9)) {
      ++stale;
      return V::Constant(std::nan(""));
    }
    return v_b;
  }
};
}  // namespace

std::vector<io::ImuSample> mergeSensors(const SensorSeries& gyr, const SensorSeries* acc,
                                        const SensorSeries* mag, MergeSummary* summary) {
  MergeSummary sum;
  Held ha{acc}, hm{mag};
  // Samples before the first gyro sample have no rotation to be carried by: they are dropped.
  for (Held* h : {&ha, &hm})
    if (h->s)
      while (h->next < h->s->t.size() && h->s->t[h->next] < gyr.t.front()) {
        ++h->next;
        ++(h == &ha ? sum.acc_before : sum.mag_before);
      }
  std::vector<io::ImuSample> out(gyr.t.size());
  for (std::size_t k = 0; k < gyr.t.size(); ++k) {
    io::ImuSample& x = out[k];
    x.t = gyr.t[k];
    x.gyr_b = gyr.v[k];
    x.line = static_cast<long>(k) + 2;
    x.acc_b = ha.at(x.t, x.gyr_b, sum.acc_used, sum.acc_stale);
    x.mag_b = hm.at(x.t, x.gyr_b, sum.mag_used, sum.mag_stale);
  }
  sum.rows = static_cast<long>(out.size());
  if (summary) *summary = sum;
  return out;
}

}  // namespace azimuth::run
