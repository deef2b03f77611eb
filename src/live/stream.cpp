#include "azimuth/live/stream.hpp"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <thread>

#include "azimuth/core/status.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/io/output.hpp"
#include "azimuth/live/server.hpp"
#include "azimuth/run/sensor_files.hpp"
#include "azimuth/run/unit_check.hpp"

namespace azimuth::live {

namespace {
using Clock = std::chrono::steady_clock;

std::int64_t nowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
      .count();
}

LatencyStats stats(std::vector<float> ms) {
  LatencyStats s;
  s.count = static_cast<long>(ms.size());
  if (ms.empty()) return s;
  std::sort(ms.begin(), ms.end());
  const auto at = [&](double q) {
    return static_cast<double>(
        ms[std::min(ms.size() - 1, static_cast<std::size_t>(q * static_cast<double>(ms.size())))]);
  };
  s.p50_ms = at(0.5);
  s.p90_ms = at(0.9);
  s.p99_ms = at(0.99);
  s.max_ms = ms.back();
  double sum = 0;
  for (float v : ms) sum += v;
  s.mean_ms = sum / static_cast<double>(ms.size());
  return s;
}

// Opens the source, waiting for it while it is away (reconnectable sources); -1 when stopped or
// when it stayed away longer than the timeout.
int waitForSource(const Source& src, double timeout_s, std::FILE* log, bool first) {
  const auto start = Clock::now();
  bool said = false;
  for (;;) {
    std::string why;
    const int fd = openForReading(src, &why);
    if (fd >= 0) return fd;
    if (!src.reconnectable()) {
      std::fprintf(log, "azimuth: error: cannot open %s: %s\n", src.describe().c_str(),
                   why.c_str());
      return -1;
    }
    if (!said) {
      std::fprintf(log, "stream: %s %s (%s); waiting for it\n", src.describe().c_str(),
                   first ? "not available yet" : "is gone", why.c_str());
      said = true;
    }
    if (g_stop.load()) return -1;
    const double waited = std::chrono::duration<double>(Clock::now() - start).count();
    if (timeout_s > 0 && waited > timeout_s) {
      std::fprintf(log, "stream: %s stayed away for %.1f s: giving up\n", src.describe().c_str(),
                   waited);
      return -1;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

class RawRecorder {
 public:
  explicit RawRecorder(const std::string& path) {
    if (path.empty()) return;
    f_ = std::fopen(path.c_str(), "w");
    if (!f_) throw io::InputError(path, 0, "", "cannot write the recording");
  }
  ~RawRecorder() {
    if (f_) std::fclose(f_);
  }
  void line(const std::string& l) {
    if (!f_) return;
    // Written and flushed at once: nothing received is lost if the filter or a consumer fails.
    if (std::fwrite(l.data(), 1, l.size(), f_) != l.size() || std::fputc('\n', f_) == EOF ||
        std::fflush(f_) != 0)
      throw std::runtime_error("--record: write failed");
  }
  explicit operator bool() const { return f_ != nullptr; }

 private:
  std::FILE* f_ = nullptr;
};

/// Arrival-to-write latencies: a histogram of all of them for the summary (constant memory over
/// any length of session: bins 1 % wide from 1 us to 100 s, quantiles to 1 %, mean and maximum
/// exact), the last 1000 for the page.
class LatencyTracker {
 public:
  void add(float ms) {
    ++count_;
    sum_ += ms;
    max_ = std::max(max_, static_cast<double>(ms));
    ++bins_[bin(ms)];
    if (recent_.size() < 1000) {
      recent_.push_back(ms);
    } else {
      recent_[at_] = ms;
      at_ = (at_ + 1) % recent_.size();
    }
  }
  LatencyStats recent() const { return stats(recent_); }
  LatencyStats all() const {
    LatencyStats s;
    s.count = count_;
    if (count_ == 0) return s;
    s.p50_ms = quantile(0.5);
    s.p90_ms = quantile(0.9);
    s.p99_ms = quantile(0.99);
    s.max_ms = max_;
    s.mean_ms = sum_ / static_cast<double>(count_);
    return s;
  }

 private:
  static constexpr double kMinMs = 1e-3, kRatio = 1.01;
  static constexpr std::size_t kBins = 1854;  // 1 + ln(1e8) / ln(1.01)
  static std::size_t bin(double ms) {
    if (!(ms > kMinMs)) return 0;
    const double k = std::log(ms / kMinMs) / std::log(kRatio);
    return std::min(kBins - 1, static_cast<std::size_t>(k) + 1);
  }
  /// The upper edge of the bin holding the q-quantile (at most the maximum seen).
  double quantile(double q) const {
    const auto want = static_cast<long>(std::ceil(q * static_cast<double>(count_)));
    long seen = 0;
    for (std::size_t i = 0; i < kBins; ++i) {
      seen += bins_[i];
      if (seen >= want) return std::min(max_, kMinMs * std::pow(kRatio, static_cast<double>(i)));
    }
    return max_;
  }
  std::array<long, kBins> bins_{};
  long count_ = 0;
  double sum_ = 0, max_ = 0;
  std::vector<float> recent_;
  std::size_t at_ = 0;
};

/// The live page's state, published at most 100 times a second; rate and latency once a second.
class PagePublisher {
 public:
  PagePublisher(const StreamOptions& o, std::FILE* log, const std::string& name, bool true_north)
      : true_north_(true_north) {
    st_.source = name;
    st_.heading_true_deg = -1;
    if (o.serve.empty()) return;
    server_ = std::make_unique<LiveServer>(o.serve);
    std::fprintf(log, "stream: live page at %s\n", server_->url().c_str());
  }
  /// The device went away or came back (the page says so at once).
  void connected(bool c, long reconnects) {
    st_.connected = c;
    st_.reconnects = reconnects;
    if (server_) server_->publish(st_);
  }
  void started(std::int64_t ns) { rate_ns_ = ns; }
  /// The latest row: published if the last was more than 10 ms ago, held otherwise (until the
  /// next publication or the source pauses: flush()).
  void row(double t, const run::FusedRow& r, const StreamSummary& sum,
           const run::FuseSummary& fused, const LatencyTracker& lat, std::int64_t done) {
    if (!server_) return;
    if (done - last_publish_ns_ <= 10'000'000) {
      held_ = Held{t, r, &sum, &fused, &lat, done};
      return;
    }
    held_.reset();
    last_publish_ns_ = done;
    st_.t = t;
    st_.qw = r.q_nb.w;
    st_.qx = r.q_nb.x;
    st_.qy = r.q_nb.y;
    st_.qz = r.q_nb.z;
    st_.yaw_deg = rad2deg(r.euler.yaw);
    st_.pitch_deg = rad2deg(r.euler.pitch);
    st_.roll_deg = rad2deg(r.euler.roll);
    st_.heading_deg = rad2deg(r.heading);
    st_.heading_true_deg = true_north_ ? rad2deg(r.heading_true) : -1;
    for (int k = 0; k < 3; ++k) {
      st_.bias_dps[k] = rad2deg(r.gyr_bias_b(k));
      st_.gravity[k] = r.gravity_b(k);
      st_.lin_acc[k] = r.lin_acc_b(k);
      st_.lin_acc_n[k] = r.lin_acc_n(k);
      st_.bias_sigma_dps[k] = rad2deg(r.bias_sigma_b(k));
      st_.hard_iron[k] = r.hard_iron_b(k);
    }
    st_.tilt_sigma_deg = rad2deg(r.tilt_sigma);
    st_.heading_sigma_deg = rad2deg(r.heading_sigma);
    st_.mag_disturbed = (r.status & kStatusMagRejected) != 0;
    st_.acc_disturbed = (r.status & kStatusAccRejected) != 0;
    st_.status = r.status;
    if (done - rate_ns_ >= 1'000'000'000) {
      st_.rate_hz =
          static_cast<double>(sum.rows - rate_rows_) * 1e9 / static_cast<double>(done - rate_ns_);
      rate_ns_ = done;
      rate_rows_ = sum.rows;
      const LatencyStats ls = lat.recent();
      st_.latency_p50_ms = ls.p50_ms;
      st_.latency_p99_ms = ls.p99_ms;
    }
    st_.rows = sum.rows;
    st_.malformed = sum.malformed;
    st_.lost = fused.lost_rows;
    st_.reconnects = sum.reconnects;
    server_->publish(st_);
  }
  /// The source has nothing more for now: the held row is published.
  void flush() {
    if (!held_) return;
    const Held h = *held_;
    last_publish_ns_ = 0;
    row(h.t, h.r, *h.sum, *h.fused, *h.lat, h.done);
  }

 private:
  struct Held {
    double t;
    run::FusedRow r;
    const StreamSummary* sum;
    const run::FuseSummary* fused;
    const LatencyTracker* lat;
    std::int64_t done;
  };
  std::optional<Held> held_;
  bool true_north_;
  std::unique_ptr<LiveServer> server_;
  LiveState st_;
  std::int64_t last_publish_ns_ = 0, rate_ns_ = 0;
  long rate_rows_ = 0;
};

/// The unit check on the first 0.5 s (at least 50 rows) of the stream.
class UnitGate {
 public:
  explicit UnitGate(const StreamOptions& o) : o_(o), checked_(!o.fuse.unit_check) {}
  /// false when the window showed a mismatch (its message in sum).
  bool add(const io::ImuSample& s, bool has_mag, const std::string& name, StreamSummary& sum) {
    if (checked_) return true;
    window_.push_back(s);
    // Half a second (its stamps read in a plausible unit) and 50 rows, or kMaxRows whatever the
    // stamps say (stamps that do not advance must not grow the window for ever).
    if ((window_.size() < 50 || run::windowSpan(window_, o_.fuse.input.units.time) < 0.5) &&
        window_.size() < kMaxRows)
      return true;
    const auto r = run::checkUnits(window_, o_.fuse, has_mag);
    checked_ = true;
    if (!r.problems.empty()) {
      sum.unit_mismatch = true;
      sum.unit_message = run::mismatchMessage(name, window_.size(), r);
      return false;
    }
    window_.clear();
    return true;
  }

 private:
  static constexpr std::size_t kMaxRows = 5000;
  const StreamOptions& o_;
  bool checked_;
  std::vector<io::ImuSample> window_;
};

/// The fusion options of a stream: those it writes, and every output for the live page's /state.
run::FuseOptions withPageOutputs(const StreamOptions& o) {
  run::FuseOptions f = o.fuse;
  if (!o.serve.empty()) f.computed = run::kOutAll;
  return f;
}

/// One streaming session: the source, its reader and recorder, the output, the fuser, the page.
class Session {
 public:
  Session(const StreamOptions& o, run::AnyFilter& filter, std::FILE* log, int fd)
      : o_(o),
        log_(log),
        name_(o.source.describe()),
        true_north_(std::isfinite(o.fuse.declination_rad)),
        page_(o, log, name_, true_north_),
        rec_(o.record),
        in_(fd, name_, o.fuse.input, o.header, [] { return g_stop.load(); }),
        out_(o.output, io::CsvWriter::Mode::kDirect),
        fuser_(filter, withPageOutputs(o)),
        gate_(o),
        mag_scaled_(!run::magUnitIsAny(o.fuse.input.units, o.fuse.calibration)) {
    if (rec_) {
      std::string h = in_.csv().headerLine();
      if (h.empty())
        for (const auto& c : in_.csv().header()) h += (h.empty() ? "" : ",") + c;
      rec_.line(h);
      in_.csv().setLineSink([this](const std::string& l) { rec_.line(l); });
    }
    in_.csv().setBeforeWait([this] { page_.flush(); });  // the page shows the last row
    if (!merging() && o.fuse.clockCorrected())
      throw std::invalid_argument(
          "--offset-s: " + name_ +
          " sends every sensor on each line (one clock); the offsets are for one sensor per line "
          "or --merge");
    out_.writeHeader(run::fusedHeader(true_north_, o_.fuse.outputs));
    out_.flush();
  }

  StreamSummary run() {
    io::ImuSample s;
    for (;;) {
      const Read got = read(s);
      if (got == Read::kMalformed) continue;
      if (g_stop.load()) break;
      if (got == Read::kEnd) {
        if (!o_.source.reconnectable() || !reconnect()) break;
        continue;
      }
      if (!merging()) {
        if (!sample(s, in_.csv().arrivalNs())) break;
        continue;
      }
      // One sensor per line (or --merge rows): merged by time as fuse merges them
      // (run/sensor_files.hpp); a gyro row is fused when the next line shows it complete.
      merged_.clear();
      if (s.gyr_b.allFinite()) merger_.push('g', s.t, s.gyr_b, s.line, merged_);
      if (s.acc_b.allFinite()) merger_.push('a', clock(s.t, 0), s.acc_b, s.line, merged_);
      if (s.mag_b.allFinite()) merger_.push('m', clock(s.t, 1), s.mag_b, s.line, merged_);
      bool go = true;
      for (auto& row : merged_) go = go && sample(row, in_.csv().arrivalNs());
      if (!go) break;
    }
    if (merging() && !g_stop.load()) {
      merged_.clear();
      merger_.finish(merged_);
      for (auto& row : merged_) sample(row, in_.csv().arrivalNs());
    }
    if (held_ && !g_stop.load()) fuse(held_s_, held_arrival_);  // the last line: a real gap
    out_.close();
    sum_.lost = fuser_.summary().lost_rows;
    sum_.gaps = fuser_.summary().gaps;
    sum_.not_initialised = fuser_.summary().not_initialised;
    sum_.seconds = first_line_ns_ ? static_cast<double>(nowNs() - first_line_ns_) * 1e-9 : 0;
    sum_.latency = latency_.all();
    rusage ru{};
    if (::getrusage(RUSAGE_SELF, &ru) == 0) sum_.peak_rss_kb = ru.ru_maxrss;
    return sum_;
  }

 private:
  /// The accelerometer's (0) or magnetometer's (1) stamp on the gyro's clock: --offset-s, and
  /// its drift from the sensor's first stamp.
  double clock(double t, int k) {
    if (!std::isfinite(first_stamp_[k])) first_stamp_[k] = t;
    return o_.fuse.onGyroClock(k == 0 ? 'a' : 'm', t, first_stamp_[k]);
  }
  double first_stamp_[2] = {NAN, NAN};

  enum class Read { kSample, kMalformed, kEnd };
  bool merging() const { return in_.mixed() || o_.fuse.merge_rows; }

  Read read(io::ImuSample& s) {
    try {
      return in_.next(s) ? Read::kSample : Read::kEnd;
    } catch (const io::ReadError&) {
      return Read::kEnd;
    } catch (const io::InputError& e) {
      ++sum_.lines;
      ++sum_.malformed;
      if (static_cast<int>(sum_.malformed_examples.size()) < o_.shown_malformed)
        sum_.malformed_examples.push_back(e.what());
      return Read::kMalformed;
    }
  }

  /// The source went away: wait for it (false: it stayed away, or stop).
  bool reconnect() {
    page_.connected(false, sum_.reconnects);
    const int nfd = waitForSource(o_.source, o_.reconnect_timeout_s, log_, false);
    if (nfd < 0) return false;
    in_.csv().reattach(nfd);
    in_.restartClock();  // a device that was reset starts its clock again: not "backwards"
    first_stamp_[0] = first_stamp_[1] = NAN;  // and a drift (--offset-s S+Pppm) with it
    ++sum_.reconnects;
    page_.connected(true, sum_.reconnects);
    std::fprintf(log_, "stream: %s is back (reconnection %ld)\n", name_.c_str(), sum_.reconnects);
    return true;
  }

  /// A stamp more than kStampJump ahead of the last is held until the next line tells which it
  /// was: a next stamp before it means the held one was corrupt (dropped, counted malformed, the
  /// clock resumes from the stamp before it); one after it, a real gap (both fused). Only such a
  /// jump costs a line of latency. false: stop.
  static constexpr double kStampJump = 5.0;  ///< [s], the longest dt a filter integrates over
  bool sample(io::ImuSample& s, std::int64_t arrival) {
    if (held_) {
      held_ = false;
      if (s.t < held_s_.t) {
        ++sum_.lines;
        ++sum_.malformed;
        if (static_cast<int>(sum_.malformed_examples.size()) < o_.shown_malformed)
          sum_.malformed_examples.push_back(
              name_ + ":" + std::to_string(held_s_.line) + ": time stamp " +
              std::to_string(held_s_.t) + " s jumps ahead of its neighbours (" +
              std::to_string(last_t_) + ", " + std::to_string(s.t) + " s): dropped");
      } else if (!fuse(held_s_, held_arrival_)) {
        return false;
      }
    }
    if (!o_.host_time && std::isfinite(last_t_) && s.t - last_t_ > kStampJump) {
      held_ = true;
      held_s_ = s;
      held_arrival_ = arrival;
      in_.allowRewindTo(last_t_);
      return true;
    }
    return fuse(s, arrival);
  }

  /// One sample: checked, fused, written and flushed, timed, shown. false: stop (unit mismatch).
  bool fuse(io::ImuSample& s, std::int64_t arrival) {
    ++sum_.lines;
    last_t_ = s.t;
    if (first_line_ns_ == 0) {
      first_line_ns_ = t0_ns_ = arrival;
      page_.started(arrival);
    }
    if (o_.host_time) s.t = static_cast<double>(arrival - t0_ns_) * 1e-9;
    if (!gate_.add(s, in_.hasMag(), name_, sum_)) return false;
    if (!mag_scaled_ && s.mag_b.allFinite()) {
      Vec3<double> g = s.gyr_b, a = s.acc_b, m = s.mag_b;
      o_.fuse.calibration.apply(g, a, m);
      if (m.norm() > 0) {
        fuser_.setMagScale(o_.fuse.mag_scale * run::kNominalFieldUt / m.norm());
        mag_scaled_ = true;
      }
    }
    const run::FusedRow r = fuser_.next(s);
    run::writeFusedRow(out_, s.t, r, o_.fuse.digits, true_north_, o_.fuse.outputs);
    out_.flush();  // every row as computed, whatever the output is (docs/live.md)
    ++sum_.rows;
    const std::int64_t done = nowNs();
    latency_.add(static_cast<float>(static_cast<double>(done - arrival) * 1e-6));
    page_.row(s.t, r, sum_, fuser_.summary(), latency_, done);
    progress(r, done);
    return true;
  }

  /// Every progress_s: rows so far, their rate, and the last orientation [deg].
  void progress(const run::FusedRow& r, std::int64_t now) {
    if (!(o_.progress_s > 0)) return;
    if (progress_ns_ == 0) progress_ns_ = now, progress_rows_ = sum_.rows;
    const double dt = static_cast<double>(now - progress_ns_) * 1e-9;
    if (dt < o_.progress_s) return;
    std::fprintf(log_,
                 "stream: %ld rows (%.0f rows/s); heading %.1f deg, pitch %.1f, roll %.1f; status "
                 "%u\n",
                 sum_.rows, static_cast<double>(sum_.rows - progress_rows_) / dt,
                 rad2deg(r.heading), rad2deg(r.euler.pitch), rad2deg(r.euler.roll), r.status);
    progress_ns_ = now;
    progress_rows_ = sum_.rows;
  }
  std::int64_t progress_ns_ = 0;
  long progress_rows_ = 0;

  const StreamOptions& o_;
  std::FILE* log_;
  const std::string name_;
  const bool true_north_;
  PagePublisher page_;
  RawRecorder rec_;
  io::ImuCsvReader in_;
  io::CsvWriter out_;
  run::Fuser fuser_;
  UnitGate gate_;
  bool mag_scaled_;
  LatencyTracker latency_;
  StreamSummary sum_;
  std::int64_t t0_ns_ = 0, first_line_ns_ = 0;
  double last_t_ = std::nan("");  ///< the stamp of the last line fused [s]
  bool held_ = false;             ///< held_s_: a line whose stamp jumped ahead (sample())
  io::ImuSample held_s_;
  std::int64_t held_arrival_ = 0;
  run::SensorMerger merger_;  ///< a mixed input's lines, merged
  std::vector<io::ImuSample> merged_;
};

}  // namespace

StreamSummary runStream(const StreamOptions& o, run::AnyFilter& filter, std::FILE* log) {
  // An output or a recording that is the source would destroy what is being read.
  io::refuseSameFile({o.source.inputPath()}, o.output);
  if (!o.record.empty()) io::refuseSameFile({o.source.inputPath()}, o.record);
  const int fd = waitForSource(o.source, o.reconnect_timeout_s, log, true);
  if (fd < 0) throw std::runtime_error("stream: no input from " + o.source.describe());
  return Session(o, filter, log, fd).run();
}

}  // namespace azimuth::live
