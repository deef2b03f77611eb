// `azimuth stream` (host side): lines from a device, a socket or standard input fused as they
// arrive, through the same run::Fuser as `fuse`, each row written and flushed as it is computed;
// optionally the raw lines recorded and the live page served.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "azimuth/live/source.hpp"
#include "azimuth/run/fuse.hpp"

namespace azimuth::live {

struct StreamOptions {
  Source source;
  run::FuseOptions fuse;  ///< units, columns, calibration, frame, declination, unit check
  /// The columns in order for a device that prints no header line (empty: the first line is it).
  std::vector<std::string> header;
  bool host_time = false;          ///< time stamps from the host's clock at each line's arrival
  std::string output = "-";        ///< fused rows (fuse's layout); '-' = stdout
  std::string record;              ///< every raw line as it came, written and flushed at once
  std::string serve;               ///< [HOST:]PORT of the live page; empty: none
  double reconnect_timeout_s = 0;  ///< give up after this long without the source (0: never)
  int shown_malformed = 5;         ///< the first malformed lines are shown in full
  /// A progress line on the log every this many seconds (0: none): rows, rate, the orientation.
  double progress_s = 0;
};

struct LatencyStats {
  long count = 0;
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0, mean_ms = 0;
};

struct StreamSummary {
  long lines = 0;            ///< data lines received (malformed included)
  long rows = 0;             ///< rows fused and written
  long not_initialised = 0;  ///< of them, rows with no orientation yet (NaN)
  long malformed = 0;        ///< lines that could not be read as a sample (not fatal)
  std::vector<std::string> malformed_examples;
  long reconnects = 0;  ///< times the source went away and came back
  long lost = 0;        ///< lines missing by the time stamps (sent while the source was gone)
  long gaps = 0;
  double seconds = 0;    ///< wall time from the first line to the end
  LatencyStats latency;  ///< from a line's arrival (read) to its row written (and flushed)
  long peak_rss_kb = 0;  ///< the process's peak resident memory at the end [kB] (getrusage)
  bool unit_mismatch = false;
  std::string unit_message;
};

/// Runs until the source ends (standard input), g_stop is set, or a reconnectable source stays
/// away longer than reconnect_timeout_s. Progress and reconnections are logged to `log`.
StreamSummary runStream(const StreamOptions& o, run::AnyFilter& filter, std::FILE* log);

}  // namespace azimuth::live
