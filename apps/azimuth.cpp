// The azimuth command-line tool: thin subcommands over the host libraries.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <stdexcept>

#include "azimuth/core/status.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/run/any_filter.hpp"
#include "azimuth/run/fuse.hpp"

namespace {

constexpr const char* kStatusHelp =
    "status column: StatusFlag bits (include/azimuth/core/status.hpp)\n"
    "  1 initialised from acc (+mag) on this row   2 not initialised yet (outputs nan)\n"
    "  4 gyro missing (zero rate predicted)        8 acc missing (prediction only)\n"
    "  16 mag missing (tilt-only update)           32 acc unusable (|acc| ~ 0)\n"
    "  64 mag unusable (no horizontal field)       128 tilt fused\n"
    "  256 heading fused                           512 bad dt (no prediction)\n"
    "  1024 heading unknown (no magnetometer fused yet)\n"
    "  2048 numerical error (innovation covariance not positive definite: not fused)";

std::string filterHelp() {
  std::string s = "filters and their parameters (--param name=value):\n";
  for (const auto& f : azimuth::run::availableFilters()) {
    s += "  " + f.name + ": " + f.description + "\n";
    for (const auto& p : f.params) {
      char buf[64];
      std::snprintf(buf, sizeof(buf), "%g", p.default_value);
      s += "    " + p.name + " = " + buf + "  " + p.help + "\n";
    }
  }
  return s;
}

int runFuse(const std::string& input, const std::string& output, const std::string& filter_name,
            const std::vector<std::string>& params, const std::string& frame, double rate) {
  auto filter = azimuth::run::makeFilter(filter_name, azimuth::run::parseParamList(params));
  azimuth::run::FuseOptions opt;
  opt.frame = frame == "enu" ? azimuth::NavFrame::kEnu : azimuth::NavFrame::kNed;
  opt.rate_hz = rate;
  const auto sum = azimuth::run::fuseToCsv(input, output, *filter, opt);
  std::fprintf(stderr,
               "fuse: %ld rows, filter %s, frame %s; tilt fused %ld, heading fused %ld; "
               "not initialised %ld; missing gyr %ld, acc %ld, mag %ld%s\n",
               sum.rows, filter_name.c_str(), frame.c_str(), sum.tilt_updates, sum.heading_updates,
               sum.not_initialised, sum.gyr_missing, sum.acc_missing, sum.mag_missing,
               sum.has_mag ? "" : " (no magnetometer columns: 6D, heading free)");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"azimuth: magnetic orientation from magnetometer, accelerometer and gyroscope"};
  app.require_subcommand(1);

  // ---- fuse ----
  auto* fuse = app.add_subcommand("fuse", "fuse an IMU recording (CSV) into orientation");
  std::string input, output = "-", filter_name = "qkf", frame = "ned";
  std::vector<std::string> params;
  double rate = 0;
  fuse->add_option("INPUT", input,
                   "IMU CSV (gzip accepted, '-' = stdin): t_s [s], gyr_x..z [rad/s], "
                   "acc_x..z [m/s^2], mag_x..z [uT, optional]")
      ->required();
  fuse->add_option("-o,--output", output, "output CSV ('-' = stdout)")->capture_default_str();
  fuse->add_option("--filter", filter_name, "filter by name")->capture_default_str();
  fuse->add_option("--param", params, "filter parameter name=value (repeatable)");
  fuse->add_option("--frame", frame, "navigation frame of the output")
      ->check(CLI::IsMember({"ned", "enu"}))
      ->capture_default_str();
  fuse->add_option("--rate", rate,
                   "sample rate [Hz]: dt = 1/rate instead of time-stamp differences")
      ->check(CLI::PositiveNumber);
  fuse->footer(std::string(kStatusHelp) + "\n" + filterHelp());

  // ---- filters ----
  auto* filters = app.add_subcommand("filters", "list the filters and their parameters");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*fuse) return runFuse(input, output, filter_name, params, frame, rate);
    if (*filters) {
      std::cout << filterHelp();
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "azimuth: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
