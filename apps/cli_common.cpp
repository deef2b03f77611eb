#include "cli_common.hpp"

#include <cstdio>
#include <ctime>
#include <sstream>
#include <stdexcept>

namespace azimuth_cli {

const char* const kStatusHelp =
    "status column: StatusFlag bits (include/azimuth/core/status.hpp)\n"
    "  1 initialised from acc (+mag) on this row   2 not initialised yet (outputs nan)\n"
    "  4 gyro missing (zero rate predicted)        8 acc missing (prediction only)\n"
    "  16 mag missing (tilt-only update)           32 acc unusable (|acc| ~ 0)\n"
    "  64 mag unusable (no horizontal field)       128 tilt fused\n"
    "  256 heading fused                           512 bad dt (no prediction)\n"
    "  1024 heading unknown (no magnetometer fused yet)\n"
    "  2048 numerical error (innovation covariance not positive definite: not fused)\n"
    "  default filter (qkf) only: 4096 rest (bias measured)\n"
    "  8192 accelerometer down-weighted > 10x or rejected (sustained acceleration)\n"
    "  16384 magnetometer rejected (field disturbed)   32768 new magnetic field accepted\n"
    "  65536 hard-iron offset subtracted (a magnet attached to the sensor)\n"
    "  131072 gap (samples lost before this row)     262144 gyro saturated (clipped)\n"
    "  524288 implausible reading refused            1048576 tilt re-acquired\n"
    "  2097152 heading re-acquired";

/// A finite number in [lo, hi] (CLI11's own range checks let NaN through).
CLI::Validator finiteIn(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& s) -> std::string {
        double v = 0;
        try {
          std::size_t used = 0;
          v = std::stod(s, &used);
          if (used != s.size()) return "'" + s + "' is not a number";
        } catch (const std::exception&) {
          return "'" + s + "' is not a number";
        }
        if (!std::isfinite(v) || v < lo || v > hi) {
          char b[96];
          std::snprintf(b, sizeof(b), "%s is outside [%g, %g]", s.c_str(), lo, hi);
          return b;
        }
        return "";
      },
      "finite in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

std::string paramLines(const azimuth::run::FilterInfo& f) {
  std::string s;
  for (const auto& p : f.params) {
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%g", p.default_value);
    s += "    " + p.name + " = " + buf + " " + (p.unit == "-" ? "" : p.unit) + "  " + p.help + "\n";
  }
  return s;
}

/// Every filter with its parameters (`azimuth filters`), or one (`azimuth filters NAME`).
std::string filterHelp(const std::string& only) {
  if (!only.empty()) {
    const auto f = azimuth::run::filterInfo(only);
    return f.name + ": " + f.description + "\nparameters (--param name=value, or --filter " +
           f.name + ":name=value,...):\n" + paramLines(f);
  }
  std::string s = "filters and their parameters (--param name=value):\n";
  for (const auto& f : azimuth::run::availableFilters())
    s += "  " + f.name + ": " + f.description + "\n" + paramLines(f);
  return s;
}

/// The short list for --help footers.
std::string filterNames() {
  std::string s = "filters:";
  for (const auto& f : azimuth::run::availableFilters()) s += " " + f.name;
  return s + " (qkf is the default); a filter's parameters: azimuth filters NAME";
}

/// "NAME" or "NAME:k=v,k=v" -> the name, with the parameters added to `params`.
std::string splitFilterSpec(const std::string& spec, std::vector<std::string>& params) {
  const std::size_t colon = spec.find(':');
  if (colon == std::string::npos) return spec;
  std::stringstream ss(spec.substr(colon + 1));
  for (std::string item; std::getline(ss, item, ',');) params.push_back(item);
  return spec.substr(0, colon);
}

/// A date as the World Magnetic Model wants it: YYYY-MM-DD or a decimal year; empty: today (UTC).
double parseDecimalYear(const std::string& s) {
  if (s.empty()) {
    const std::time_t now = std::time(nullptr);
    std::tm utc{};
    gmtime_r(&now, &utc);
    return azimuth::wmm::decimalYear(utc.tm_year + 1900, utc.tm_mon + 1, utc.tm_mday,
                                     utc.tm_hour * 3600.0 + utc.tm_min * 60.0 + utc.tm_sec);
  }
  int y = 0, m = 0, d = 0;
  char tail = 0;
  if (std::sscanf(s.c_str(), "%4d-%2d-%2d%c", &y, &m, &d, &tail) == 3) {
    static constexpr int kDays[12] = {31, 29, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
    const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    if (m < 1 || m > 12 || d < 1 || d > kDays[m - 1] || (m == 2 && d == 29 && !leap))
      throw std::invalid_argument("--date '" + s + "' is not a calendar date");
    return azimuth::wmm::decimalYear(y, m, d);
  }
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != s.size() || !(v > 1900 && v < 2100))
    throw std::invalid_argument("--date '" + s + "' is neither YYYY-MM-DD nor a decimal year");
  return v;
}

azimuth::wmm::Field Place::field() const {
  if (!std::isfinite(lat) || !std::isfinite(lon))
    throw std::invalid_argument("--lat and --lon go together");
  const double year = parseDecimalYear(date);
  const auto f = azimuth::wmm::field({lat, lon, alt_m, year});
  if (!f.in_validity)
    std::fprintf(stderr,
                 "azimuth: warning: %.2f is outside the World Magnetic Model 2025's validity "
                 "(2025.0-2030.0); the field is extrapolated\n",
                 year);
  return f;
}

void addPlaceOptions(CLI::App* c, Place& p, const std::string& what) {
  c->add_option("--lat", p.lat, "latitude [deg, north positive] for " + what)
      ->check(finiteIn(-90, 90));
  c->add_option("--lon", p.lon, "longitude [deg, east positive]")->check(finiteIn(-180, 360));
  c->add_option("--alt", p.alt_m, "height above the WGS-84 ellipsoid [m] (default 0)")
      ->check(finiteIn(-1e4, 1e6));
  c->add_option("--date", p.date, "date YYYY-MM-DD or decimal year (default: today)");
}

/// The parameter tables of every filter as Markdown (docs/parameters.md is this output; a CLI test
/// checks that the file matches).
std::string filterMarkdown() {
  std::string s =
      "# Filter parameters\n\n"
      "Generated by `azimuth filters --markdown` from the parameter tables of the core\n"
      "(`include/azimuth/core/params.hpp` and each filter's `Params::table()`); do not edit by "
      "hand.\n"
      "Values are typed in the unit shown (`--param name=value`); a value outside its range is\n"
      "refused by name. \"0 = off\": 0 is also accepted and switches the feature off. Advanced\n"
      "parameters are ones a user rarely needs to touch.\n";
  const auto cell = [](std::string t) {  // a '|' would end the table cell
    for (std::size_t i = 0; (i = t.find('|', i)) != std::string::npos; i += 2) t.insert(i, "\\");
    return t;
  };
  for (const auto& f : azimuth::run::availableFilters()) {
    s += "\n## `" + f.name + "`\n\n" + f.description + "\n\n";
    s += "| name | unit | default | range | meaning |\n|---|---|---|---|---|\n";
    for (const auto& p : f.params) {
      char def[32], range[80];
      std::snprintf(def, sizeof(def), "%g", p.default_value);
      if (p.is_switch)
        std::snprintf(range, sizeof(range), "0 or 1");
      else
        std::snprintf(range, sizeof(range), "%g .. %g%s", p.min, p.max,
                      p.zero_is_off ? ", 0 = off" : "");
      s += "| `" + p.name + "`" + (p.advanced ? " (advanced)" : "") + " | " +
           (p.unit == "-" ? std::string("") : p.unit) + " | " + def + " | " + range + " | " +
           cell(p.help) + " |\n";
    }
  }
  return s;
}

}  // namespace azimuth_cli
