// `azimuth replay` (host side): a recording played out in real time to a device (a
// pseudo-terminal, a serial port), a TCP connection or standard output, as a sensor would send it.
#pragma once

#include <cstdio>
#include <string>

#include "azimuth/live/source.hpp"

namespace azimuth::live {

struct ReplayOptions {
  std::string recording;  ///< a CSV with t_s (gzip accepted)
  Source to;              ///< a device (e.g. a pseudo-terminal), tcp://HOST:PORT (listens), or '-'
  double speed = 1;       ///< 1 = real time; 0 = as fast as possible
  double seconds = 0;  ///< play only this many seconds (from the start) of the recording (0: all)
  double start = 0;    ///< skip the recording's first seconds [s] (0: from its first line)
};

struct ReplaySummary {
  long lines = 0;    ///< data lines in the part played
  long sent = 0;     ///< written to the target
  long dropped = 0;  ///< not written: the target was gone
  long reconnects = 0;
};

/// Plays the recording: the header line, then each line when its time comes. When the target
/// goes away the lines are counted as dropped until it is back; then the header is sent again
/// (as a device that restarts prints it).
ReplaySummary runReplay(const ReplayOptions& o, std::FILE* log);

}  // namespace azimuth::live
