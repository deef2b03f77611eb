// Helpers shared by the azimuth command line's subcommands (apps/cmd_*.cpp).
#pragma once

#include <CLI/CLI.hpp>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "azimuth/core/models/wmm.hpp"
#include "azimuth/run/any_filter.hpp"

namespace azimuth_cli {

/// A subcommand and what runs it (its exit status).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

Command addFuse(CLI::App& app);
Command addStream(CLI::App& app);
Command addReplay(CLI::App& app);
Command addCalibrate(CLI::App& app);
Command addSimulate(CLI::App& app);
Command addPaper(CLI::App& app);
Command addEval(CLI::App& app);
Command addAblate(CLI::App& app);
Command addFilters(CLI::App& app);

/// A run with no orientation in its output is a failure: 0 when some row has one; otherwise
/// says why on stderr and returns 1. `lines` were read, `rows` written, `malformed` refused.
int noOrientationError(const char* what, long lines, long rows, long not_initialised,
                       long malformed);
/// The status bits, from the core's table: aligned text, or a Markdown table (docs/status.md).
std::string statusHelp(bool markdown);
/// A finite number in [lo, hi] (CLI11's own range checks let NaN through).
CLI::Validator finiteIn(double lo, double hi);
/// A value that `parse` accepts (it throws std::invalid_argument otherwise): a bad one is a usage
/// error (exit 2) with parse's message, less its leading "OPTION: " (CLI11 names the option).
CLI::Validator parsedBy(const std::string& option,
                        const std::function<void(const std::string&)>& parse,
                        const std::string& type_name);
/// Every filter with its parameters, or one (`azimuth filters NAME`).
std::string filterHelp(const std::string& only = "");
/// The short list for --help footers.
std::string filterNames();
/// The parameter tables as Markdown (docs/parameters.md).
std::string filterMarkdown();
/// include/azimuth/azimuth_params.h: the C API's parameter structs and status bits.
std::string cParamsHeader();
/// "NAME" or "NAME:k=v,k=v" -> the name, with the parameters added to `params`.
std::string splitFilterSpec(const std::string& spec, std::vector<std::string>& params);
/// A date as the World Magnetic Model wants it: YYYY-MM-DD or a decimal year; empty: today (UTC).
double parseDecimalYear(const std::string& s);

/// Where the sensor is, for the World Magnetic Model (--lat, --lon, --alt, --date).
struct Place {
  double lat = std::nan(""), lon = std::nan(""), alt_m = 0;
  std::string date;
  bool given() const { return std::isfinite(lat) || std::isfinite(lon); }
  /// The model's field there and then (a warning outside its validity); throws without both
  /// --lat and --lon.
  azimuth::wmm::Field field() const;
};
void addPlaceOptions(CLI::App* c, Place& p, const std::string& what);

}  // namespace azimuth_cli
