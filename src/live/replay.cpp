#include "azimuth/live/replay.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <thread>

#include "azimuth/io/csv.hpp"

namespace azimuth::live {

namespace {
using Clock = std::chrono::steady_clock;

// Sleeps until `when` in slices, so that Ctrl-C and SIGTERM end a long wait; says so when the
// recording's time stamps leave a gap of more than 2 s. False when stopped.
bool waitUntil(Clock::time_point when, std::FILE* log) {
  const double wait = std::chrono::duration<double>(when - Clock::now()).count();
  if (wait > 2.0)
    std::fprintf(log, "replay: the next line is %.1f s later (a gap in the time stamps); waiting\n",
                 wait);
  while (Clock::now() < when) {
    if (g_stop.load()) return false;
    std::this_thread::sleep_until(std::min(when, Clock::now() + std::chrono::milliseconds(50)));
  }
  return !g_stop.load();
}
}  // namespace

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
  // Writes without blocking: a target nobody reads (a pseudo-terminal whose other end is not
  // read) fills up, and a blocked write() would not see Ctrl-C; the wait is a poll() in slices.
  const auto writeAll = [&](const std::string& text) {
    // Only for a descriptor of our own (a device, a socket): standard output may be shared.
    const int flags = ::fcntl(fd, F_GETFL);
    if (fd > STDERR_FILENO && flags >= 0 && !(flags & O_NONBLOCK))
      ::fcntl(fd, F_SETFL, flags | O_NONBLOCK);
    std::size_t done = 0;
    while (done < text.size()) {
      if (g_stop.load()) return false;
      const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
      } else if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) {
        pollfd p{fd, POLLOUT, 0};
        if (::poll(&p, 1, 100) > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL))) return false;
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
  double t_first = std::nan("");
  while (!g_stop.load() && in.next()) {
    const double t = in.number(tc);
    if (!std::isfinite(t)) continue;
    if (std::isnan(t_first)) t_first = t;
    if (t - t_first < o.start) continue;  // --start: the rows before it are not sent
    if (std::isnan(t0)) t0 = t;
    if (o.seconds > 0 && t - t0 > o.seconds) break;
    ++sum.lines;
    if (o.speed > 0 && !waitUntil(start + std::chrono::duration_cast<Clock::duration>(
                                              std::chrono::duration<double>((t - t0) / o.speed)),
                                  log))
      break;  // stopped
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
