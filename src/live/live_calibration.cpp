#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>

#include "azimuth/calib/calibration_file.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/io/output.hpp"
#include "azimuth/live/live_calibration.hpp"
#include "azimuth/live/server.hpp"

namespace azimuth::live {

namespace {
using Clock = std::chrono::steady_clock;

int openSource(const Source& src) {
  std::string why;
  int fd = -1;
  while ((fd = openForReading(src, &why)) < 0) {
    if (!src.reconnectable() || g_stop.load())
      throw std::runtime_error("calibrate --live: cannot open " + src.describe() + ": " + why);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return fd;
}

/// The columns of mag_x..z (mapped by --columns).
std::array<int, 3> magColumns(const io::CsvReader& in, const LiveCalibrationOptions& o) {
  std::array<int, 3> cols{};
  const char* axes[3] = {"mag_x", "mag_y", "mag_z"};
  for (int i = 0; i < 3; ++i) {
    const auto m = o.input.columns.find(axes[i]);
    cols[i] = in.findColumn({m == o.input.columns.end() ? std::string(axes[i]) : m->second});
    if (cols[i] < 0)
      throw io::InputError(in.path(), 1, axes[i],
                           "missing column (calibrate --live reads mag_x..z)");
  }
  return cols;
}

/// The ellipsoid fit on at most 3000 samples spread over the session (it is redone at every
/// update), and whether it meets the thresholds.
void refit(const calib::MagSession& session, const LiveCalibrationOptions& o,
           LiveCalibrationSummary& sum) {
  sum.samples = static_cast<long>(session.raw.size());
  if (session.raw.size() < 30) return;
  calib::MagSession sub;
  const std::size_t step = std::max<std::size_t>(1, session.raw.size() / 3000);
  for (std::size_t k = 0; k < session.raw.size(); k += step) {
    sub.raw.push_back(session.raw[k]);
    sub.platform_deg.push_back(session.platform_deg[k]);
  }
  try {
    sum.result = calib::calibrateMag(sub, calib::MagMethod::kEllipsoid, o.fit);
    sum.thresholds_reached = sum.samples >= o.min_samples &&
                             sum.result.coverage >= o.min_coverage &&
                             sum.result.norm_spread <= o.max_norm_spread;
  } catch (const std::exception&) {
    sum.thresholds_reached = false;  // not enough spread yet for a fit
  }
}

/// The progress line on the terminal (rewritten in place) or the log, and the page;
/// `since_s`: the time since the last call [s] (the rate in the page's bar).
void show(const LiveCalibrationSummary& sum, const LiveCalibrationOptions& o, long malformed,
          double since_s, std::FILE* log, bool tty, LiveServer* server, LiveState& st) {
  char line[200];
  std::snprintf(line, sizeof line,
                "calibrate: %ld samples, coverage %.2f (need %.2f), |h| spread %.4f (need <= "
                "%.4f), residual %.2f LSB",
                sum.samples, sum.result.coverage, o.min_coverage, sum.result.norm_spread,
                o.max_norm_spread, sum.result.residual_rms_lsb);
  std::fprintf(log, tty ? "\r%s   " : "%s\n", line);
  std::fflush(log);
  if (!server) return;
  // The bar: the samples read as its rows, and their rate since the last update.
  if (since_s > 0 && st.rows > 0) st.rate_hz = static_cast<double>(sum.samples - st.rows) / since_s;
  st.rows = sum.samples;
  st.min_coverage = o.min_coverage;
  st.samples = sum.samples;
  st.coverage = sum.result.coverage;
  st.norm_spread = sum.result.norm_spread;
  st.residual = sum.result.residual_rms_lsb;
  st.malformed = malformed;
  st.calibration_state = sum.thresholds_reached ? "thresholds reached: written"
                                                : "turn the sensor through every direction";
  server->publish(st);
}

void writeResult(const LiveCalibrationOptions& o, const LiveCalibrationSummary& sum, long malformed,
                 std::FILE* log) {
  if (sum.samples < 30 || sum.result.coverage <= 0)
    throw std::runtime_error("calibrate --live: " + std::to_string(sum.samples) +
                             " samples are too few for a fit; nothing written");
  std::string doc = io::writesAtomically(o.output) ? calib::readTextOrEmpty(o.output) : "";
  doc = calib::withMagnetometer(doc, sum.result);
  io::writeFileAtomic(o.output, doc);
  std::fprintf(log, "calibrate: %s; wrote %s (unit %s); %ld samples, %ld malformed lines\n",
               sum.thresholds_reached ? "coverage and spread reached their thresholds"
                                      : "stopped before the thresholds were reached",
               o.output.c_str(), sum.result.field_unit.c_str(), sum.samples, malformed);
}
}  // namespace

LiveCalibrationSummary runLiveMagCalibration(const LiveCalibrationOptions& o, std::FILE* log) {
  LiveCalibrationSummary sum;
  const int fd = openSource(o.source);
  std::unique_ptr<LiveServer> server;
  if (!o.serve.empty()) {
    server = std::make_unique<LiveServer>(o.serve);
    std::fprintf(log, "calibrate: live page at %s\n", server->url().c_str());
  }
  io::CsvReader in(fd, o.source.describe(), o.header, [] { return g_stop.load(); });
  const std::array<int, 3> cols = magColumns(in, o);
  calib::MagSession session;
  LiveState st;
  st.calibrating = true;
  st.source = o.source.describe();
  auto last = Clock::now();
  long malformed = 0;
  const bool tty = ::isatty(::fileno(log)) != 0;
  for (;;) {
    bool got = false;
    try {
      got = in.next();
      if (got) {
        const Vec3<double> raw(in.number(cols[0]), in.number(cols[1]), in.number(cols[2]));
        if (raw.allFinite()) {
          session.raw.push_back(raw);
          session.platform_deg.push_back(Vec3<double>::Constant(std::nan("")));
        }
      }
    } catch (const io::ReadError&) {
      got = false;
    } catch (const io::InputError&) {
      ++malformed;
      continue;
    }
    const bool end = !got || g_stop.load();
    const auto now = Clock::now();
    const double since = std::chrono::duration<double>(now - last).count();
    if (!end && since < o.update_s) continue;
    last = now;
    refit(session, o, sum);
    show(sum, o, malformed, since, log, tty, server.get(), st);
    if (sum.thresholds_reached || end) break;
  }
  if (tty) std::fprintf(log, "\n");
  writeResult(o, sum, malformed, log);
  return sum;
}

}  // namespace azimuth::live
