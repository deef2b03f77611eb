#include "azimuth/live/stream.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "azimuth/core/status.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/live/server.hpp"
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
}  // namespace

StreamSummary runStream(const StreamOptions& o, run::AnyFilter& filter, std::FILE* log) {
  StreamSummary sum;
  int fd = waitForSource(o.source, o.reconnect_timeout_s, log, true);
  if (fd < 0) throw std::runtime_error("stream: no input from " + o.source.describe());
  std::unique_ptr<LiveServer> server;
  if (!o.serve.empty()) {
    server = std::make_unique<LiveServer>(o.serve);
    std::fprintf(log, "stream: live page at %s\n", server->url().c_str());
  }
  RawRecorder rec(o.record);
  const std::string name = o.source.describe();
  io::ImuCsvReader in(fd, name, o.fuse.input, o.header);
  in.csv().setInterrupt([] { return g_stop.load(); });
  if (rec) {
    std::string h = in.csv().headerLine();
    if (h.empty())
      for (const auto& c : in.csv().header()) h += (h.empty() ? "" : ",") + c;
    rec.line(h);
    in.csv().setLineSink([&rec](const std::string& l) { rec.line(l); });
  }
  io::CsvWriter out(o.output);
  const bool live_out = out.live();
  const bool true_north = std::isfinite(o.fuse.declination_rad);
  out.writeHeader(run::fusedHeader(true_north));
  out.flush();

  run::Fuser fuser(filter, o.fuse);
  bool mag_scaled = !run::magUnitIsAny(o.fuse.input.units, o.fuse.calibration);
  std::vector<io::ImuSample> window;  // the first 0.5 s (at least 50 rows), for the unit check
  bool checked = !o.fuse.unit_check;
  std::vector<float> latencies;
  std::vector<float> recent;  // the last 1000, for the page
  std::size_t recent_at = 0;
  LiveState st;
  st.source = name;
  st.heading_true_deg = -1;
  std::int64_t t0_ns = 0, first_line_ns = 0, last_publish_ns = 0, rate_ns = 0;
  long rate_rows = 0;
  io::ImuSample s;
  for (;;) {
    bool got = false, gone = false;
    try {
      got = in.next(s);
    } catch (const io::ReadError& e) {
      gone = true;
    } catch (const io::InputError& e) {
      ++sum.lines;
      ++sum.malformed;
      if (static_cast<int>(sum.malformed_examples.size()) < o.shown_malformed)
        sum.malformed_examples.push_back(e.what());
      continue;
    }
    if (g_stop.load()) break;
    if (!got || gone) {
      if (!o.source.reconnectable()) break;
      st.connected = false;
      if (server) server->publish(st);
      const int nfd = waitForSource(o.source, o.reconnect_timeout_s, log, false);
      if (nfd < 0) break;
      in.csv().reattach(nfd);
      in.restartClock();  // a device that was reset starts its clock again: not "backwards"
      ++sum.reconnects;
      st.connected = true;
      std::fprintf(log, "stream: %s is back (reconnection %ld)\n", name.c_str(), sum.reconnects);
      continue;
    }
    ++sum.lines;
    const std::int64_t arrival = in.csv().arrivalNs();
    if (first_line_ns == 0) first_line_ns = t0_ns = rate_ns = arrival;
    if (o.host_time) s.t = static_cast<double>(arrival - t0_ns) * 1e-9;
    if (!checked) {
      window.push_back(s);
      if (window.back().t - window.front().t >= 0.5 && window.size() >= 50) {
        const auto r = run::checkUnits(window, o.fuse, in.hasMag());
        checked = true;
        if (!r.problems.empty()) {
          sum.unit_mismatch = true;
          sum.unit_message = run::mismatchMessage(name, window.size(), r);
          break;
        }
        window.clear();
      }
    }
    if (!mag_scaled && s.mag_b.allFinite()) {
      Vec3<double> g = s.gyr_b, a = s.acc_b, m = s.mag_b;
      o.fuse.calibration.apply(g, a, m);
      if (m.norm() > 0) {
        fuser.setMagScale(o.fuse.mag_scale * run::kNominalFieldUt / m.norm());
        mag_scaled = true;
      }
    }
    const run::FusedRow r = fuser.next(s);
    run::writeFusedRow(out, s.t, r, o.fuse.digits, true_north);
    if (live_out) out.flush();
    ++sum.rows;
    const std::int64_t done = nowNs();
    const auto ms = static_cast<float>(static_cast<double>(done - arrival) * 1e-6);
    latencies.push_back(ms);
    if (recent.size() < 1000) {
      recent.push_back(ms);
    } else {
      recent[recent_at] = ms;
      recent_at = (recent_at + 1) % recent.size();
    }
    if (server && done - last_publish_ns > 10'000'000) {  // the page: at most 100 states a second
      last_publish_ns = done;
      st.t = s.t;
      st.qw = r.q_nb.w;
      st.qx = r.q_nb.x;
      st.qy = r.q_nb.y;
      st.qz = r.q_nb.z;
      st.yaw_deg = rad2deg(r.euler.yaw);
      st.pitch_deg = rad2deg(r.euler.pitch);
      st.roll_deg = rad2deg(r.euler.roll);
      st.heading_deg = rad2deg(r.heading);
      st.heading_true_deg = true_north ? rad2deg(r.heading_true) : -1;
      for (int k = 0; k < 3; ++k) st.bias_dps[k] = rad2deg(r.gyr_bias_b(k));
      st.status = r.status;
      if (done - rate_ns >= 1'000'000'000) {  // rate and latency: once a second
        st.rate_hz =
            static_cast<double>(sum.rows - rate_rows) * 1e9 / static_cast<double>(done - rate_ns);
        rate_ns = done;
        rate_rows = sum.rows;
        const LatencyStats ls = stats(recent);
        st.latency_p50_ms = ls.p50_ms;
        st.latency_p99_ms = ls.p99_ms;
      }
      st.rows = sum.rows;
      st.malformed = sum.malformed;
      st.lost = fuser.summary().lost_rows;
      st.reconnects = sum.reconnects;
      server->publish(st);
    }
  }
  out.close();
  sum.lost = fuser.summary().lost_rows;
  sum.gaps = fuser.summary().gaps;
  sum.seconds = first_line_ns ? static_cast<double>(nowNs() - first_line_ns) * 1e-9 : 0;
  sum.latency = stats(std::move(latencies));
  return sum;
}

ReplaySummary runReplay(const ReplayOptions& o, std::FILE* log) {
  ReplaySummary sum;
  io::CsvReader in(o.recording);
  const int tc = in.findColumn({"t_s", "t", "time_s", "time"});
  if (tc < 0) throw io::InputError(o.recording, 1, "t_s", "missing column (replay needs the time)");
  std::string header;
  for (const auto& h : in.header()) header += (header.empty() ? "" : ",") + h;
  header += '\n';
  std::string why;
  int fd = openForWriting(o.to, &why, &g_stop);
  if (fd < 0) throw std::runtime_error("replay: cannot open " + o.to.describe() + ": " + why);
  const auto writeAll = [&](const std::string& text) {
    std::size_t done = 0;
    while (done < text.size()) {
      const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
      } else if (n < 0 && errno == EINTR && !g_stop.load()) {
        continue;
      } else {
        return false;
      }
    }
    return true;
  };
  if (!writeAll(header)) throw std::runtime_error("replay: cannot write to " + o.to.describe());
  const auto start = Clock::now();
  double t0 = std::nan("");
  bool connected = true;
  while (!g_stop.load() && in.next()) {
    const double t = in.number(tc);
    if (!std::isfinite(t)) continue;
    if (std::isnan(t0)) t0 = t;
    if (o.seconds > 0 && t - t0 > o.seconds) break;
    ++sum.lines;
    if (o.speed > 0)
      std::this_thread::sleep_until(start + std::chrono::duration_cast<Clock::duration>(
                                                std::chrono::duration<double>((t - t0) / o.speed)));
    if (!connected) {
      // The target went away: try again at each line; when it is back, the header first.
      const int nfd = o.to.kind == Source::Kind::kDevice ? openForWriting(o.to, &why, &g_stop) : -1;
      if (nfd >= 0) {
        fd = nfd;
        connected = true;
        ++sum.reconnects;
        std::fprintf(log, "replay: %s is back after %ld dropped lines\n", o.to.describe().c_str(),
                     sum.dropped);
        if (!writeAll(header)) connected = false;
      }
    }
    if (connected && writeAll(in.lineText() + "\n")) {
      ++sum.sent;
    } else {
      if (connected) {
        std::fprintf(log, "replay: %s is gone (%s)\n", o.to.describe().c_str(),
                     std::strerror(errno));
        ::close(fd);
        fd = -1;
        connected = false;
        if (o.to.kind != Source::Kind::kDevice) break;  // a closed connection or pipe ends it
      }
      ++sum.dropped;
    }
  }
  if (fd >= 0) ::close(fd);
  return sum;
}

}  // namespace azimuth::live
