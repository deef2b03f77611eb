// The soak tier (issue 26): `azimuth stream` fed at full speed from a pseudo-terminal with hours'
// worth of rows (100 Hz stamps) laced with NUL bytes, garbage, corrupt stamps that jump ahead
// or back, and device disconnects, while 100 readers follow the live page's events (10 of them
// slow) and /state is asked every 50 ms. It checks what a week-long session needs: constant
// memory, no stalled reader, every line accounted for (rows + lost + malformed = lines sent),
// and a page that stays live and quick.
//
// Size: AZIMUTH_SOAK_HOURS (default 4, the full tier's size); scripts/test-soak.sh --hours H runs
// a longer one. Needs socat (skipped, saying so, without it).
#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "live/live_support.hpp"
#include "support/scratch_dir.hpp"

namespace {
using namespace livetest;
using std::chrono::milliseconds;

constexpr double kRateHz = 100;
constexpr int kReaders = 100, kSlowReaders = 10;
constexpr long kOutageLines = 3000;  ///< lines a device sends while unplugged (30 s of stamps)
constexpr long kBadEvery = 997;      ///< one bad line among this many

fs::path dir() {
  static const fs::path d = testsupport::scratchDir("azimuth_soak_");
  return d;
}

std::string readText(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

double rssMb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}

std::string request(int port, const std::string& path) {
  return "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
         "\r\nConnection: close\r\n\r\n";
}

/// GET /state on a fresh connection: the body ("" on failure) and the time it took [ms].
std::string state(int port, double& ms) {
  const auto t0 = Clock::now();
  const int fd = dial(port);
  std::string got;
  if (fd >= 0) {
    const std::string r = request(port, "/state");
    if (::send(fd, r.data(), r.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(r.size())) {
      char buf[8192];
      for (;;) {
        pollfd p{fd, POLLIN, 0};
        if (::poll(&p, 1, 2000) <= 0) break;
        const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
        if (n <= 0) break;
        got.append(buf, static_cast<std::size_t>(n));
      }
    }
    ::close(fd);
  }
  ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  const auto body = got.find("\r\n\r\n");
  return got.rfind("HTTP/1.1 200", 0) == 0 && body != std::string::npos ? got.substr(body + 4) : "";
}

std::string state(int port) {
  double ms = 0;
  return state(port, ms);
}

/// A number from the state's JSON ("rows":123 -> 123); NaN when absent.
double field(const std::string& json, const std::string& name) {
  const auto at = json.find("\"" + name + "\":");
  return at == std::string::npos ? NAN : std::atof(json.c_str() + at + name.size() + 3);
}

/// "stream: 2556 lines" -> 2556: the number before `word` in the summary line.
long summaryNumber(const std::string& log, const std::string& word) {
  for (std::size_t at = log.find("stream: "); at != std::string::npos;
       at = log.find("stream: ", at + 1)) {
    const std::string line = log.substr(at, log.find('\n', at) - at);
    const auto w = line.find(" " + word);
    if (w == std::string::npos) continue;
    const auto b = line.rfind(' ', w - 1);
    return std::atol(line.c_str() + b + 1);
  }
  return -1;
}

/// The 100 readers of /events, on one thread: the fast ones read as data comes, the slow ones
/// 256 bytes every 250 ms. For each: the longest time without an event, and the last state's t.
struct Readers {
  std::vector<int> fds;
  std::vector<double> longest_gap_s, last_t;
  std::vector<Clock::time_point> last_event;
  std::vector<std::string> pending;
  std::atomic<bool> done{false};
  std::mutex m;
  std::thread thread;

  explicit Readers(int port) {
    for (int i = 0; i < kReaders; ++i) {
      const int fd = dial(port);
      if (fd < 0) continue;
      const std::string r = request(port, "/events");
      ::send(fd, r.data(), r.size(), MSG_NOSIGNAL);
      fds.push_back(fd);
    }
    longest_gap_s.assign(fds.size(), 0);
    last_t.assign(fds.size(), -1);
    last_event.assign(fds.size(), Clock::now());
    pending.assign(fds.size(), "");
    thread = std::thread([this] { run(); });
  }
  ~Readers() {
    done = true;
    if (thread.joinable()) thread.join();
    for (int fd : fds) ::close(fd);
  }
  bool slow(std::size_t i) const { return i >= fds.size() - kSlowReaders; }

  void run() {
    auto slow_due = Clock::now();
    char buf[65536];
    while (!done) {
      const bool slow_turn = Clock::now() >= slow_due;
      if (slow_turn) slow_due = Clock::now() + milliseconds(250);
      std::vector<pollfd> ps;
      for (int fd : fds) ps.push_back({fd, POLLIN, 0});
      ::poll(ps.data(), ps.size(), 20);
      const auto now = Clock::now();
      std::lock_guard<std::mutex> lock(m);
      for (std::size_t i = 0; i < fds.size(); ++i) {
        if (slow(i) && !slow_turn) continue;
        if (!(ps[i].revents & POLLIN)) continue;
        const ssize_t n = ::recv(fds[i], buf, slow(i) ? 256 : sizeof buf, 0);
        if (n <= 0) continue;
        pending[i].append(buf, static_cast<std::size_t>(n));
        for (std::size_t end; (end = pending[i].find("\n\n")) != std::string::npos;) {
          const auto data = pending[i].rfind("data: ", end);
          if (data != std::string::npos) {
            last_t[i] = field(pending[i].substr(data, end - data), "t");
            longest_gap_s[i] = std::max(longest_gap_s[i],
                                        std::chrono::duration<double>(now - last_event[i]).count());
            last_event[i] = now;
          }
          pending[i].erase(0, end + 2);
        }
      }
    }
  }
};

/// The device: lines written to the pseudo-terminal's other end at full speed, the bad ones
/// counted apart.
struct Device {
  int fd = -1;
  long next_row = 0;  ///< the stamp index of the next good line
  long sent = 0;      ///< every line, good or bad, sent or dropped while unplugged
  long bad = 0, dropped = 0, written_rows = 0;
  std::string buffer;

  static const char* header() {
    return "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z\n";
  }
  bool open(const fs::path& feed) {
    fd = ::open(feed.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (fd < 0) return false;
    buffer += header();  // a device prints its header when it starts
    return flush();
  }
  void close() {
    if (fd >= 0) ::close(fd);
    fd = -1;
  }
  void row(double t) {
    char b[160];
    const double w = 0.3 * std::sin(0.05 * t);  // a slow turn about the vertical
    std::snprintf(b, sizeof b, "%.2f,0.0012,-0.0007,%.5f,0.05,-0.03,9.806,%.4f,%.4f,42.0\n", t, w,
                  20 * std::cos(0.3 * t), -20 * std::sin(0.3 * t));
    buffer += b;
  }
  /// One good line, and after every kBadEvery-th one a bad one of four kinds.
  void line(bool allow_bad) {
    const double t = static_cast<double>(next_row++) / kRateHz;
    row(t);
    ++sent;
    ++written_rows;
    if (!allow_bad || next_row % kBadEvery != 0) return;
    ++sent;
    ++bad;
    switch ((next_row / kBadEvery) % 4) {
      case 0: {  // a NUL byte
        static const char nul[] = "12.5,0,0,\0,0,0,9.8,1,2,3\n";
        buffer.append(nul, sizeof nul - 1);
        break;
      }
      case 1:
        buffer += "\xff\xfe garbage, from a wrong baud rate\n";
        break;
      case 2:
        row(t + 900);
        break;  // a corrupt stamp far ahead
      default:
        row(t - 50);
        break;  // one far behind
    }
  }
  /// Writes what is buffered (blocking on a full terminal); false if the terminal went away.
  bool flush() {
    std::size_t done = 0;
    while (done < buffer.size()) {
      const ssize_t n = ::write(fd, buffer.data() + done, buffer.size() - done);
      if (n <= 0) return false;
      done += static_cast<std::size_t>(n);
    }
    buffer.clear();
    return true;
  }
};

/// GET /state every 50 ms on its own thread: the latency, and the rows the page shows.
struct StatePoller {
  int port;
  std::atomic<bool> running{true};
  std::atomic<long> rows{0}, reconnects{0};
  std::atomic<bool> connected{true};
  std::vector<double> latency_ms;  // read after stop()
  long failed = 0;
  std::thread thread;

  explicit StatePoller(int p) : port(p), thread([this] { run(); }) {}
  ~StatePoller() { stop(); }
  void stop() {
    running = false;
    if (thread.joinable()) thread.join();
  }
  void run() {
    while (running) {
      double ms = 0;
      const std::string j = state(port, ms);
      if (j.empty()) {
        ++failed;
      } else {
        latency_ms.push_back(ms);
        rows = static_cast<long>(field(j, "rows"));
        connected = j.find("\"connected\":true") != std::string::npos;
        reconnects = static_cast<long>(field(j, "reconnects"));
      }
      std::this_thread::sleep_for(milliseconds(50));
    }
  }
  /// Waits until the page shows `n` rows fused (the stream has drained the terminal).
  bool drained(long n) const {
    for (int i = 0; i < 1000 && rows < n; ++i) std::this_thread::sleep_for(milliseconds(20));
    return rows >= n;
  }
  double percentile(double p) {
    std::sort(latency_ms.begin(), latency_ms.end());
    return latency_ms.empty() ? NAN
                              : latency_ms[static_cast<std::size_t>(
                                    p * static_cast<double>(latency_ms.size() - 1))];
  }
};

/// The device unplugged (its terminal gone) while it sends kOutageLines lines, then plugged back
/// once the stream has fused all it had; false if the stream does not catch up or come back.
bool unplug(PtyPair& pty, Device& dev, const StatePoller& page) {
  if (!page.drained(dev.written_rows)) return false;
  dev.close();
  pty.stop();
  for (long i = 0; i < kOutageLines; ++i) dev.line(false);
  dev.buffer.clear();
  dev.dropped += kOutageLines;
  dev.written_rows -= kOutageLines;
  const long before = page.reconnects;
  if (!pty.start()) return false;
  for (int i = 0; i < 500 && !(page.connected && page.reconnects > before); ++i)
    std::this_thread::sleep_for(milliseconds(20));
  return page.reconnects > before && dev.open(pty.feed);
}

/// What the readers saw: the longest time a fast one went without an event, how many fast ones
/// hold the final state, how many slow ones got later states than at half time.
struct ReaderFigures {
  double longest_gap_s = 0;
  int fast_current = 0, slow_advancing = 0;
};
ReaderFigures readerFigures(Readers& readers, double final_t, const std::vector<double>& mid_t) {
  ReaderFigures f;
  std::lock_guard<std::mutex> lock(readers.m);
  for (std::size_t i = 0; i < readers.fds.size(); ++i) {
    if (readers.slow(i)) {
      f.slow_advancing += !mid_t.empty() && readers.last_t[i] > mid_t[i];
    } else {
      f.longest_gap_s = std::max(f.longest_gap_s, readers.longest_gap_s[i]);
      f.fast_current += readers.last_t[i] == final_t;
    }
  }
  return f;
}

/// What feeding the rows left: the stream's memory at 10 % of them, each reader's last state at
/// half time; ok false if the terminal went away or the stream did not catch up or come back.
struct Fed {
  bool ok = true;
  double rss_start_mb = -1;
  std::vector<double> mid_t;
};

/// Sends `total` rows (and the bad lines) at full speed, unplugging the device `unpluggings`
/// times, the k-th at k / (unpluggings + 1) of the rows (lines lost at the end would be unseen).
Fed feed(PtyPair& pty, Device& dev, const StatePoller& page, Readers& readers, pid_t stream,
         long total, int unpluggings) {
  Fed f;
  long unplugged = 0, next_unplug = total / (unpluggings + 1);
  while (dev.next_row < total) {
    // No bad line in the last rows before an unplugging: they are drained first and counted.
    const bool near = next_unplug - dev.next_row < 2 * kBadEvery;
    for (int k = 0; k < 200 && dev.next_row < total; ++k) dev.line(!near);
    if (!dev.flush()) return Fed{false, f.rss_start_mb, f.mid_t};
    if (f.rss_start_mb < 0 && dev.next_row >= total / 10) f.rss_start_mb = rssMb(stream);
    if (f.mid_t.empty() && dev.next_row >= total / 2) {
      std::lock_guard<std::mutex> lock(readers.m);
      f.mid_t = readers.last_t;
    }
    if (unplugged < unpluggings && dev.next_row >= next_unplug) {
      if (!unplug(pty, dev, page)) return Fed{false, f.rss_start_mb, f.mid_t};
      ++unplugged;
      next_unplug = (unplugged + 1) * total / (unpluggings + 1);
    }
  }
  return f;
}

/// `azimuth stream` on the terminal, with the page on `port`; returns once the page is up (or
/// after 5 s).
std::unique_ptr<Proc> startStream(const PtyPair& pty, int port, const fs::path& log) {
  auto p = std::make_unique<Proc>("exec " + std::string(AZIMUTH_CLI) + " stream " +
                                      pty.device.string() + " --serve " + std::to_string(port) +
                                      " -o /dev/null --reconnect-timeout 60",
                                  log);
  for (int i = 0; i < 250 && readText(log).find("live page at") == std::string::npos; ++i)
    std::this_thread::sleep_for(milliseconds(20));
  return p;
}

TEST(Soak, StreamRunsHoursOfHostileInputWithAHundredReadersInConstantMemory) {
  if (findTool({"/usr/bin/socat", "/bin/socat"}).empty())
    GTEST_SKIP() << "socat not found (Debian's socat makes the pseudo-terminal pair): skipped";
  const double hours =
      std::getenv("AZIMUTH_SOAK_HOURS") ? std::atof(std::getenv("AZIMUTH_SOAK_HOURS")) : 4.0;
  const long total = std::lround(hours * 3600 * kRateHz);
  ASSERT_GT(total, 10 * kBadEvery) << "AZIMUTH_SOAK_HOURS too small";
  const int unpluggings = std::max(3, static_cast<int>(hours / 8));  // one per 8 h, at least 3
  PtyPair pty(dir());
  ASSERT_TRUE(pty.start());
  const int port = 21000 + static_cast<int>(::getpid() % 1000);
  const fs::path log = dir() / "stream.log";
  const auto stream = startStream(pty, port, log);
  ASSERT_NE(readText(log).find("live page at"), std::string::npos) << readText(log);
  Device dev;
  ASSERT_TRUE(dev.open(pty.feed));
  Readers readers(port);
  ASSERT_EQ(readers.fds.size(), static_cast<std::size_t>(kReaders));
  StatePoller page(port);

  const auto t_start = Clock::now();
  const Fed fed = feed(pty, dev, page, readers, stream->pid, total, unpluggings);
  ASSERT_TRUE(fed.ok) << "the terminal went away, or the stream did not catch up or come back";
  const double rss_start = fed.rss_start_mb;
  const std::vector<double>& mid_t = fed.mid_t;
  const bool caught_up = page.drained(dev.written_rows);
  const double seconds = std::chrono::duration<double>(Clock::now() - t_start).count();
  const double rss_end = rssMb(stream->pid);
  page.stop();  // (its last requests give the readers the time to get the last state)
  const double final_t = field(state(port), "t");
  std::this_thread::sleep_for(milliseconds(300));
  const ReaderFigures rf = readerFigures(readers, final_t, mid_t);
  stream->signal(SIGINT);
  const int code = stream->wait(20);
  pty.stop();
  const std::string out = readText(log);
  const long lines = summaryNumber(out, "lines,"), rows = summaryNumber(out, "rows fused"),
             malformed = summaryNumber(out, "malformed"), lost = summaryNumber(out, "lines lost"),
             reconnects = summaryNumber(out, "reconnections");
  const double p50 = page.percentile(0.5), p99 = page.percentile(0.99);
  std::printf(
      "soak: %.2f h of %g Hz rows in %.1f s (%.0f lines/s): %ld lines sent (%ld bad, %ld dropped "
      "while unplugged, %d unpluggings)\n"
      "soak: stream counted %ld rows + %ld lost + %ld malformed = %ld; %ld reconnections\n"
      "soak: stream memory %.1f MB at 10 %% of the rows, %.1f MB at the end\n"
      "soak: /state with %d readers (%d slow): p50 %.2f ms, p99 %.2f ms over %zu requests, %ld "
      "failed; longest time a fast reader went without an event %.2f s\n",
      hours, kRateHz, seconds, static_cast<double>(dev.sent) / seconds, dev.sent, dev.bad,
      dev.dropped, unpluggings, rows, lost, malformed, rows + lost + malformed, reconnects,
      rss_start, rss_end, kReaders, kSlowReaders, p50, p99, page.latency_ms.size(), page.failed,
      rf.longest_gap_s);
  EXPECT_TRUE(caught_up) << "the stream fell behind for good";
  EXPECT_EQ(code, 0) << out;
  EXPECT_EQ(rows + lost + malformed, dev.sent) << out;
  EXPECT_EQ(lines, rows + malformed) << out;
  EXPECT_EQ(malformed, dev.bad) << out;
  EXPECT_EQ(reconnects, unpluggings) << out;
  EXPECT_LT(rss_end - rss_start, 3.0) << "memory grows with the rows";
  EXPECT_LT(p99, 100.0) << "the page is slow with 100 readers";
  EXPECT_EQ(page.failed, 0);
  EXPECT_LT(rf.longest_gap_s, 2.0) << "a reader stalled";
  EXPECT_EQ(rf.fast_current, kReaders - kSlowReaders)
      << "fast readers at the last state " << final_t;
  EXPECT_EQ(rf.slow_advancing, kSlowReaders)
      << "slow readers get states, later ones than at half time";
  fs::remove_all(dir());
}

}  // namespace
