#include "azimuth/run/fuse.hpp"

#include "azimuth/io/output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <stdexcept>
#include <vector>

#include "azimuth/core/status.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/run/offline.hpp"
#include "azimuth/run/sensor_files.hpp"
#include "azimuth/run/unit_check.hpp"

namespace azimuth::run {

namespace {
/// The unit check's first window is complete: 50 rows and window_s (the stamps read in `unit`),
/// or 20 000 rows.
bool windowFull(const std::vector<io::ImuSample>& first, io::TimeUnit unit, double window_s) {
  return (first.size() >= 50 && windowSpan(first, unit) >= window_s) || first.size() >= 20000;
}

/// A magnetometer in an arbitrary unit is scaled so that the first window's median |mag| is
/// kNominalFieldUt.
void scaleAnyUnitMag(FuseOptions& opt, const UnitCheckResult& check, bool has_mag) {
  if (has_mag && magUnitIsAny(opt.input.units, opt.calibration) && std::isfinite(check.mag_norm) &&
      check.mag_norm > 0)
    opt.mag_scale *= kNominalFieldUt / check.mag_norm;
}

std::string windowNote(double from_s, double to_s) {
  char b[128];
  std::snprintf(b, sizeof(b), " [seen in %.1f .. %.1f s, where the recording turns]", from_s, to_s);
  return b;
}

/// A file that begins at rest (a logger started, then the sensor picked up) shows neither its
/// axes nor its gyro scale there, and a turn about one axis leaves axis orders open: reads on
/// (the rows are kept in `first`, to be fused) to the first window that turns, then doubles it
/// from there until the axes are decided, within kMotionSearchS. What that window shows is added
/// to `check`. Returns whether the input has more rows.
template <typename Next>
bool judgeLaterMotion(std::vector<io::ImuSample>& first, Next& next, const FuseOptions& opt,
                      bool has_mag, UnitCheckResult& check) {
  const std::size_t n = first.size();
  const bool moving_at_start = check.rotation_segments >= kMinRotationSegments;
  std::size_t from = moving_at_start ? 0 : first.size();  // where the turning window begins
  std::size_t due = moving_at_start ? 2 * n : first.size() + n / 2;
  bool found_motion = moving_at_start, more = true;
  UnitCheckResult last;
  double last_end = 0;  // the end of that window [s]
  bool have_last = false;
  io::ImuSample s;
  while ((more = next(s))) {
    first.push_back(s);
    if (windowSpan(first, opt.input.units.time) > kMotionSearchS || first.size() > 200000) break;
    if (first.size() < due) continue;
    if (!found_motion) from = first.size() - n;
    const std::vector<io::ImuSample> w(first.begin() + static_cast<std::ptrdiff_t>(from),
                                       first.end());
    const UnitCheckResult moving = checkUnits(w, opt, has_mag, true);
    if (!found_motion && moving.rotation_segments < kMinRotationSegments) {
      due = first.size() + n / 2;
      continue;
    }
    found_motion = true;
    last = moving;
    last_end = w.back().t;
    have_last = true;
    if (!moving.axes_undecided) break;
    due = from + 2 * (first.size() - from);
  }
  if (have_last)
    for (const auto& p : last.problems)
      check.problems.push_back(
          p + windowNote(first[from].t - first.front().t, last_end - first.front().t));
  return more;
}
}  // namespace

Fuser::Fuser(AnyFilter& filter, const FuseOptions& options)
    : filter_(filter), options_(options), wanted_(options.outputs | options.computed) {
  filter_.reset();
}

void prepareReadings(const FuseOptions& o, Vec3<double>& gyr_b, Vec3<double>& acc_b,
                     Vec3<double>& mag_b) {
  o.calibration.apply(gyr_b, acc_b, mag_b);
  if (o.mag_scale != 1.0) mag_b *= o.mag_scale;
  if (o.ignore_mag) mag_b.setConstant(std::nan(""));
}

void fillAttitude(FusedRow& row, const Quaternion<double>& q_ned, const Vec3<double>& acc_b,
                  const FuseOptions& o, unsigned wanted) {
  const double nan = std::nan("");
  if (!q_ned.allFinite()) {
    row.q_nb = Quaternion<double>(nan, nan, nan, nan);
    row.euler = {nan, nan, nan};
    row.heading = nan;
    row.heading_true = nan;
    return;
  }
  row.q_nb = nedToFrame(q_ned, o.frame);
  row.euler = eulerFromQuat(row.q_nb);
  const double yaw_ned = o.frame == NavFrame::kNed ? row.euler.yaw : eulerFromQuat(q_ned).yaw;
  row.heading = wrapTwoPi(yaw_ned);
  row.heading_true =
      std::isfinite(o.declination_rad) ? wrapTwoPi(yaw_ned + o.declination_rad) : nan;
  // Gravity as the accelerometer reads it at rest, from the NED attitude; the output frame's
  // linear acceleration through the output quaternion. Only when an output uses them (NaN,
  // FusedRow's default, otherwise and before initialisation).
  if (wanted & (kOutGravity | kOutLinAcc | kOutLinAccN)) {
    row.gravity_b = q_ned.conjugate().rotate(Vec3<double>(0, 0, -kStandardGravity<double>));
    row.lin_acc_b = acc_b - row.gravity_b;
    row.lin_acc_n = row.q_nb.rotate(row.lin_acc_b);
  }
}

void countStatus(FuseSummary& sum, std::uint32_t status) {
  ++sum.rows;
  if (status & kStatusNotInitialised) ++sum.not_initialised;
  if (status & kStatusGyrMissing) ++sum.gyr_missing;
  if (status & kStatusAccMissing) ++sum.acc_missing;
  if (status & kStatusMagMissing) ++sum.mag_missing;
  if (status & kStatusTiltUpdate) ++sum.tilt_updates;
  if (status & kStatusHeadingUpdate) ++sum.heading_updates;
}

FusedRow Fuser::update(Vec3<double> gyr_b, Vec3<double> acc_b, Vec3<double> mag_b, double dt) {
  FusedRow row;
  prepareReadings(options_, gyr_b, acc_b, mag_b);
  row.status = filter_.update(gyr_b, acc_b, mag_b, dt);
  countStatus(sum_, row.status);
  const double nan = std::nan("");
  fillAttitude(row,
               row.status & kStatusNotInitialised ? Quaternion<double>(nan, nan, nan, nan)
                                                  : filter_.quaternion(),
               acc_b, options_, wanted_);
  row.gyr_bias_b = filter_.gyroBias();
  if (wanted_ & kOutSigma) {
    const auto u = filter_.uncertainty();
    row.tilt_sigma = u.tilt;
    row.heading_sigma = u.heading;
    row.bias_sigma_b = u.bias;
  }
  if (wanted_ & kOutHardIron) row.hard_iron_b = filter_.hardIron() / options_.mag_scale;
  return row;
}

FusedRow Fuser::next(const io::ImuSample& s) {
  const double dt = first_ ? 0.0 : (options_.rate_hz > 0 ? 1.0 / options_.rate_hz : s.t - t_prev_);
  // Gaps in the time stamps (dt well above the running period), for every filter: a filter with
  // its own sample clock flags them itself; for the others one clock runs here.
  const parts::SampleClock<double>::State* own = filter_.sampleClock();
  bool gap = false;
  double nominal = own ? own->nominal : clock_.nominal;
  if (!own && !first_ && options_.rate_hz <= 0) {
    const auto d = parts::SampleClock<double>::update(clock_, dt);
    gap = d.gap || (dt > DtLimits<double>::kMax && nominal > 0);
  }
  first_ = false;
  t_prev_ = s.t;
  FusedRow row = update(s.gyr_b, s.acc_b, s.mag_b, dt);
  if (own) gap = (row.status & kStatusGap) != 0;
  if (gap) {
    row.status |= kStatusGap;
    ++sum_.gaps;
    // A filter's own clock knows the gap's length (it may be reported a sample late, once the
    // samples after a stall showed it was not a burst of delayed ones).
    // A dt over DtLimits::kMax is no sample period at all: the clock did not take it, and
    // the gap is the stamps' difference.
    const double lost = own && dt <= DtLimits<double>::kMax ? own->last_gap : dt - nominal;
    sum_.gap_s += lost;
    if (nominal > 0) sum_.lost_rows += std::max(0L, std::lround(lost / nominal));
  }
  sum_.period_s =
      options_.rate_hz > 0 ? 1.0 / options_.rate_hz : (own ? own->nominal : clock_.nominal);
  row.in = &s;
  return row;
}

FuseSummary fuseStream(io::ImuCsvReader& in, AnyFilter& filter, const FuseOptions& options,
                       const std::function<void(const FusedRow&)>& sink) {
  Fuser fuser(filter, options);
  io::ImuSample s;
  while (in.next(s)) sink(fuser.next(s));
  FuseSummary sum = fuser.summary();
  sum.has_mag = in.hasMag() && !options.ignore_mag;
  sum.mag_scale = options.mag_scale;
  return sum;
}

namespace {
const char* const kGroupNames[] = {"quaternion", "euler",       "heading",  "bias",
                                   "status",     "gravity",     "lin_acc",  "lin_acc_n",
                                   "sigma",      "disturbance", "hard_iron"};
}  // namespace

unsigned parseOutputs(const std::string& list) {
  if (list == "default") return kOutDefault;
  if (list == "all") return kOutAll;
  unsigned out = 0;
  std::string item;
  const auto take = [&] {
    if (item.empty()) return;
    if (item == "default" || item == "all") {
      out |= item == "all" ? kOutAll : kOutDefault;
      item.clear();
      return;
    }
    const auto* it = std::find(std::begin(kGroupNames), std::end(kGroupNames), item);
    if (it == std::end(kGroupNames)) {
      std::string names;
      for (const char* n : kGroupNames) names += std::string(names.empty() ? "" : ", ") + n;
      throw std::invalid_argument("--outputs: '" + item + "' is not an output (" + names +
                                  "; or default, all)");
    }
    out |= 1u << (it - std::begin(kGroupNames));
    item.clear();
  };
  for (char c : list) {
    if (c == ',')
      take();
    else if (c != ' ')
      item += c;
  }
  take();
  if (out == 0) throw std::invalid_argument("--outputs: name at least one output");
  return out;
}

std::vector<std::string> fusedHeader(bool true_north, unsigned o) {
  std::vector<std::string> h = {"t_s"};
  const auto add = [&](unsigned bit, std::initializer_list<const char*> names) {
    if (o & bit) h.insert(h.end(), names.begin(), names.end());
  };
  add(kOutQuaternion, {"qw", "qx", "qy", "qz"});
  add(kOutEuler, {"yaw_deg", "pitch_deg", "roll_deg"});
  add(kOutHeading, {"heading_deg"});
  if ((o & kOutHeading) && true_north) h.push_back("heading_true_deg");
  add(kOutBias, {"bias_x", "bias_y", "bias_z"});
  add(kOutStatus, {"status"});
  add(kOutGravity, {"gravity_x", "gravity_y", "gravity_z"});
  add(kOutLinAcc, {"lin_acc_x", "lin_acc_y", "lin_acc_z"});
  add(kOutLinAccN, {"lin_acc_n_x", "lin_acc_n_y", "lin_acc_n_z"});
  add(kOutSigma,
      {"tilt_sigma_deg", "heading_sigma_deg", "bias_sigma_x", "bias_sigma_y", "bias_sigma_z"});
  add(kOutDisturbance, {"mag_disturbed", "acc_disturbed"});
  add(kOutHardIron, {"hard_iron_x", "hard_iron_y", "hard_iron_z"});
  return h;
}

void writeFusedRow(io::CsvWriter& out, double t, const FusedRow& r, int digits, bool true_north,
                   unsigned o) {
  const auto vec = [&](const Vec3<double>& v, int d) {
    for (int i = 0; i < 3; ++i) out.field(v(i), d);
  };
  out.fieldTime(t);
  if (o & kOutQuaternion) {
    out.field(r.q_nb.w, digits);
    out.field(r.q_nb.x, digits);
    out.field(r.q_nb.y, digits);
    out.field(r.q_nb.z, digits);
  }
  if (o & kOutEuler) {
    out.field(rad2deg(r.euler.yaw), 8);
    out.field(rad2deg(r.euler.pitch), 8);
    out.field(rad2deg(r.euler.roll), 8);
  }
  if (o & kOutHeading) {
    out.field(rad2deg(r.heading), 8);
    if (true_north) out.field(rad2deg(r.heading_true), 8);
  }
  if (o & kOutBias) vec(r.gyr_bias_b, 6);
  if (o & kOutStatus) out.field(static_cast<long>(r.status));
  if (o & kOutGravity) vec(r.gravity_b, 7);
  if (o & kOutLinAcc) vec(r.lin_acc_b, 7);
  if (o & kOutLinAccN) vec(r.lin_acc_n, 7);
  if (o & kOutSigma) {
    out.field(rad2deg(r.tilt_sigma), 6);
    out.field(rad2deg(r.heading_sigma), 6);
    vec(Vec3<double>(r.bias_sigma_b * (180 / kPi<double>)), 6);
  }
  if (o & kOutDisturbance) {
    out.field(static_cast<long>((r.status & kStatusMagRejected) != 0));
    out.field(static_cast<long>((r.status & kStatusAccRejected) != 0));
  }
  if (o & kOutHardIron) vec(r.hard_iron_b, 7);
  out.endRow();
}

namespace {
/// One row per sensor reading (empty cells for the others) in the first rows: the gyro's empty
/// cells would be fused as a missing gyro. Said, with the option that merges such rows by time,
/// when at least 20 rows and a fifth of those filled have another reading and no gyro reading
/// (a gyro that drops out now and then is not that).
std::string layoutProblem(const std::vector<io::ImuSample>& first, bool has_mag) {
  long no_gyr = 0, filled = 0;
  for (const auto& x : first) {
    const bool other = x.acc_b.allFinite() || (has_mag && x.mag_b.allFinite());
    if (other && !x.gyr_b.allFinite()) ++no_gyr;
    if (other || x.gyr_b.allFinite()) ++filled;
  }
  if (no_gyr < 20 || no_gyr * 5 < filled) return "";
  return "layout: " + std::to_string(no_gyr) + " of the first " + std::to_string(filled) +
         " rows have an accelerometer or magnetometer reading and no gyro reading: one row per "
         "sensor reading? add --merge (merged by time, one row per gyro sample)";
}

/// One sensor per line: split by sensor, then merged by time as files are, the gyro driving
/// (run/sensor_files.hpp).
FuseSummary fuseMixed(io::ImuCsvReader& in, const std::string& out_path, AnyFilter& filter,
                      const FuseOptions& options) {
  SensorSeries g, a, m;
  g.kind = "gyr";
  a.kind = "acc";
  m.kind = "mag";
  io::ImuSample x;
  while (in.next(x)) {
    // A mixed line holds one sensor; a --merge row each sensor whose cells are filled.
    for (auto [series, v] : {std::pair<SensorSeries*, const Vec3<double>*>{&g, &x.gyr_b},
                             {&a, &x.acc_b},
                             {&m, &x.mag_b}})
      if (v->allFinite()) {
        series->t.push_back(x.t);
        series->v.push_back(*v);
      }
  }
  if (g.t.empty() || a.t.empty())
    throw io::InputError(in.path(), 0, in.mixed() ? "sensor" : "gyr_x",
                         in.mixed() ? "one sensor per line, but no gyroscope or no accelerometer "
                                      "lines"
                                    : "--merge, but no row with a gyroscope or an accelerometer "
                                      "reading");
  long before = 0;
  const auto rows = mergeChecked(g, a, m.t.empty() ? nullptr : &m, options, in.path(), &before);
  FuseSummary sum = fuseSamplesToCsv(rows, !m.t.empty(), in.path(), out_path, filter, options);
  sum.skipped_lines = in.skippedLines();
  sum.unused_before_gyro = before;
  sum.merged = true;
  return sum;
}
}  // namespace

namespace {
/// The smoothed rows of `sm` written to `out_path` (fuse --offline).
FuseSummary smoothToCsv(Smoother& sm, const std::string& out_path, const FuseOptions& opt) {
  io::CsvWriter out(out_path);
  const bool true_north = std::isfinite(opt.declination_rad);
  out.writeHeader(fusedHeader(true_north, opt.outputs));
  FuseSummary sum = sm.run([&](std::size_t, const FusedRow& r) {
    writeFusedRow(out, r.in->t, r, opt.digits, true_north, opt.outputs);
  });
  out.close();
  sum.mag_scale = opt.mag_scale;
  return sum;
}
}  // namespace

FuseSummary fuseToCsv(const std::string& in_path, const std::string& out_path, AnyFilter& filter,
                      const FuseOptions& options) {
  io::refuseSameFile({in_path}, out_path);  // before anything is opened
  io::ImuCsvOptions input = options.input;
  input.read_reference = false;  // the output does not use the reference or movement columns
  io::ImuCsvReader in(in_path, input);
  if (in.mixed() || options.merge_rows) return fuseMixed(in, out_path, filter, options);
  if (options.clockCorrected())
    throw std::invalid_argument(
        "--offset-s: " + in.path() +
        " has every sensor on each row (one clock); the offsets are for one file per sensor, "
        "one sensor per line or --merge");
  FuseOptions opt = options;
  // The first seconds: checked against the units, and the scale of a magnetometer in any unit.
  const bool live_in = in.live();
  const double window_s = live_in ? std::min(0.5, opt.unit_check_s) : opt.unit_check_s;
  std::vector<io::ImuSample> first;
  io::ImuSample s;
  bool more = true;
  // A file cut while it was written (a logger that lost power) ends in a partial line: the rows
  // before it are fused and kept, and the line is reported. Any other bad line stops the run.
  std::string cut;
  const auto next = [&](io::ImuSample& x) {
    try {
      return in.next(x);
    } catch (const io::InputError& e) {
      if (!in.csv().lastLineCut()) throw;
      cut = e.what();
      return false;
    }
  };
  while ((more = next(s))) {
    first.push_back(s);
    if (windowFull(first, opt.input.units.time, window_s)) break;
  }
  const bool has_mag = in.hasMag() && !opt.ignore_mag;
  UnitCheckResult check = checkUnits(first, opt, has_mag);
  const std::string layout = layoutProblem(first, has_mag);
  if (!layout.empty()) check.problems.push_back(layout);
  if (opt.unit_check && !live_in && more && check.problems.empty() &&
      (check.rotation_segments < kMinRotationSegments || check.axes_undecided))
    more = judgeLaterMotion(first, next, opt, has_mag, check);
  if (opt.unit_check && !check.problems.empty())
    throw UnitMismatch(mismatchMessage(in.path(), first.size(), check));
  scaleAnyUnitMag(opt, check, has_mag);

  if (filter.offline()) {
    // The whole input first (it is smoothed over), then the rows.
    Smoother sm(filter, opt);
    for (const auto& x : first) sm.add(x);
    if (more)
      while (next(s)) sm.add(s);
    FuseSummary sum = smoothToCsv(sm, out_path, opt);
    sum.cut_last_line = cut;
    sum.has_mag = has_mag;
    return sum;
  }
  io::CsvWriter out(out_path);
  const bool live = live_in && out.live();
  const bool true_north = std::isfinite(opt.declination_rad);
  out.writeHeader(fusedHeader(true_north, opt.outputs));
  if (live) out.flush();
  Fuser fuser(filter, opt);
  const auto sink = [&](const FusedRow& r) {
    writeFusedRow(out, r.in->t, r, opt.digits, true_north, opt.outputs);
    if (live) out.flush();
  };
  for (const auto& x : first) sink(fuser.next(x));
  if (more)
    while (next(s)) sink(fuser.next(s));
  out.close();
  FuseSummary sum = fuser.summary();
  sum.cut_last_line = cut;
  sum.has_mag = has_mag;
  sum.mag_scale = opt.mag_scale;
  sum.live = live;
  return sum;
}

std::vector<io::ImuSample> mergeChecked(SensorSeries& gyr, SensorSeries& acc, SensorSeries* mag,
                                        const FuseOptions& options, const std::string& source,
                                        long* unused_before_gyro) {
  for (SensorSeries* s : {&gyr, &acc, mag}) {
    if (!s) continue;
    if (s != &gyr && !s->t.empty()) {
      const double first = s->t.front();
      for (double& t : s->t) t = options.onGyroClock(s == &acc ? 'a' : 'm', t, first);
    }
    if (!(s->period > 0)) s->period = medianPeriod(s->t);  // alignSeries sets it for files
  }
  if (options.unit_check) {
    std::vector<std::string> problems;
    for (const SensorSeries* s :
         {static_cast<const SensorSeries*>(&acc), static_cast<const SensorSeries*>(mag)}) {
      if (!s) continue;
      const std::string p = clockOffsetProblem(gyr, *s);
      if (!p.empty()) problems.push_back(p);
    }
    if (!problems.empty()) {
      std::string msg = source + ": the sensors' clocks do not agree:";
      for (const auto& p : problems) msg += "\n  " + p;
      throw UnitMismatch(msg + "\n(--no-unit-check fuses anyway)");
    }
  }
  MergeSummary ms;
  auto rows = mergeSensors(gyr, &acc, mag, &ms);
  if (unused_before_gyro) *unused_before_gyro = ms.acc_before + ms.mag_before;
  return rows;
}

FuseSummary fuseSamplesToCsv(const std::vector<io::ImuSample>& samples, bool has_mag_in,
                             const std::string& source, const std::string& out_path,
                             AnyFilter& filter, const FuseOptions& options) {
  FuseOptions opt = options;
  std::vector<io::ImuSample> first;
  for (const auto& x : samples) {
    first.push_back(x);
    if (windowFull(first, io::TimeUnit::kS, opt.unit_check_s)) break;
  }
  const bool has_mag = has_mag_in && !opt.ignore_mag;
  const UnitCheckResult check = checkUnits(first, opt, has_mag);
  if (opt.unit_check && !check.problems.empty())
    throw UnitMismatch(mismatchMessage(source, first.size(), check));
  scaleAnyUnitMag(opt, check, has_mag);
  if (filter.offline()) {
    Smoother sm(filter, opt);
    for (const auto& x : samples) sm.add(x);
    FuseSummary sum = smoothToCsv(sm, out_path, opt);
    sum.has_mag = has_mag;
    return sum;
  }
  io::CsvWriter out(out_path);
  const bool true_north = std::isfinite(opt.declination_rad);
  out.writeHeader(fusedHeader(true_north, opt.outputs));
  Fuser fuser(filter, opt);
  for (const auto& x : samples)
    writeFusedRow(out, x.t, fuser.next(x), opt.digits, true_north, opt.outputs);
  out.close();
  FuseSummary sum = fuser.summary();
  sum.has_mag = has_mag;
  sum.mag_scale = opt.mag_scale;
  return sum;
}

}  // namespace azimuth::run
