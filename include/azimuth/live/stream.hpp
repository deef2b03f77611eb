// The live path (host side): lines from a device, a socket or standard input fused as they
// arrive (`azimuth stream`), a recording played out in real time (`azimuth replay`), and the
// magnetometer calibrated while the user turns the sensor (`azimuth calibrate mag --live`).
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "azimuth/calib/fits.hpp"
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
};

struct LatencyStats {
  long count = 0;
  double p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0, mean_ms = 0;
};

struct StreamSummary {
  long lines = 0;      ///< data lines received (malformed included)
  long rows = 0;       ///< rows fused and written
  long malformed = 0;  ///< lines that could not be read as a sample (not fatal)
  std::vector<std::string> malformed_examples;
  long reconnects = 0;  ///< times the source went away and came back
  long lost = 0;        ///< lines missing by the time stamps (sent while the source was gone)
  long gaps = 0;
  double seconds = 0;    ///< wall time from the first line to the end
  LatencyStats latency;  ///< from a line's arrival (read) to its row written (and flushed)
  bool unit_mismatch = false;
  std::string unit_message;
};

/// Runs until the source ends (standard input), g_stop is set, or a reconnectable source stays
/// away longer than reconnect_timeout_s. Progress and reconnections are logged to `log`.
StreamSummary runStream(const StreamOptions& o, run::AnyFilter& filter, std::FILE* log);

struct ReplayOptions {
  std::string recording;  ///< a CSV with t_s (gzip accepted)
  Source to;              ///< a device (e.g. a pseudo-terminal), tcp://HOST:PORT (listens), or '-'
  double speed = 1;       ///< 1 = real time; 0 = as fast as possible
  double seconds = 0;     ///< play only the first seconds of the recording (0: all)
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

struct LiveCalibrationOptions {
  Source source;
  io::ImuCsvOptions input;  ///< columns (only mag_x..z are read) and units
  std::vector<std::string> header;
  calib::MagOptions fit;  ///< field_uT > 0: output in uT; 0: Earth-field units ("any")
  std::string output = "calibration.json";
  std::string serve;
  double min_coverage = 0.9;      ///< fraction of the 26 direction bins visited
  double max_norm_spread = 0.01;  ///< std of |h| / mean |h| after correction
  long min_samples = 300;
  double update_s = 0.5;  ///< how often the fit is recomputed and shown
};

struct LiveCalibrationSummary {
  long samples = 0;
  bool thresholds_reached = false;
  calib::MagCalibration result;
};

/// Collects magnetometer samples while the user turns the sensor, shows the coverage and the
/// fit's quality as they grow (on `log`, and on the page), and writes the ellipsoid calibration
/// when the thresholds are reached or the input ends or g_stop is set.
LiveCalibrationSummary runLiveMagCalibration(const LiveCalibrationOptions& o, std::FILE* log);

}  // namespace azimuth::live
