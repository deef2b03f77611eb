// The options `fuse` and `stream` share, and the filter and FuseOptions they make.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "azimuth/run/fuse.hpp"
#include "cli_common.hpp"

namespace azimuth_cli {

/// --axes and the per-sensor --gyr-axes, --acc-axes, --mag-axes (io::parseAxes); empty: as read.
struct AxesArgs {
  std::string axes, gyr, acc, mag;
  bool given() const { return !axes.empty() || !gyr.empty() || !acc.empty() || !mag.empty(); }
};

struct FuseArgs {
  std::string input, output = "-", filter = "qkf", frame = "ned", calibration;
  std::vector<std::string> params;
  std::vector<std::string> columns;  ///< each --columns: a map NAME=HEADER,..., a file, or an order
  AxesArgs mount;
  std::string gyr_unit = "rad/s", acc_unit = "m/s2", mag_unit = "uT", time_unit = "s";
  double rate = 0, declination_deg = std::nan("");
  bool six_d = false, no_unit_check = false, merge = false;
  bool use_noise = false;  ///< --use-noise: the calibration's measured noise as qkf's parameters
  bool offline = false;    ///< fuse --offline: qkf smoothed over the whole recording
  int digits = 9;
  std::string outputs = "default";  ///< --outputs (run::parseOutputs)
  /// fuse --gyr G.csv --acc A.csv [--mag M.csv]: one file per sensor (columns: --columns gyr:..).
  std::string gyr_file, acc_file, mag_file;
  std::vector<std::string> offsets;  ///< --offset-s acc=S / mag=S
  Place place;
};

struct PreparedFuse {
  std::unique_ptr<azimuth::run::AnyFilter> filter;
  azimuth::run::FuseOptions opt;
  std::string name, north;
};

/// Filter, units, columns, calibration and true north from the options fuse and stream share.
/// A --columns list without '=' names the columns of an input without a header line in order
/// (any names; others --columns map them); `header_order`, when given, receives that order too.
PreparedFuse prepareFuse(const FuseArgs& a, std::vector<std::string>* header_order = nullptr);
/// The mounting of --axes, --gyr-axes, --acc-axes and --mag-axes set into `cal` (v_b = R_axes
/// R_sensor v_s); refused when `cal` has one already (a calibration file's "mounting" section,
/// named by `file`).
void applyAxesOptions(const AxesArgs& a, azimuth::SensorCalibration<double>& cal,
                      const std::string& file);
/// --axes and the per-sensor --*-axes on `c`.
void addAxesOptions(CLI::App* c, AxesArgs& a);
/// The options fuse and stream share: filter, units, columns, calibration, frame, true north.
void addFuseOptions(CLI::App* c, FuseArgs& a);

}  // namespace azimuth_cli
