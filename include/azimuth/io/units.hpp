// The units of a recording's columns, and the mapping of its column names (host side). The
// readers convert to the SI units of every API (rad/s, m/s^2, uT, s) as they read.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace azimuth::io {

enum class GyrUnit { kRadPerS, kDegPerS };
enum class AccUnit { kMPerS2, kG };
/// kAny: the magnetometer's unit is unknown; only directions and relative norms are used (the
/// fusion scales it to a nominal field, run::FuseOptions).
enum class MagUnit { kMicroTesla, kNanoTesla, kGauss, kMilliGauss, kAny };
enum class TimeUnit { kS, kMs, kUs, kNs };

struct InputUnits {
  GyrUnit gyr = GyrUnit::kRadPerS;
  AccUnit acc = AccUnit::kMPerS2;
  MagUnit mag = MagUnit::kMicroTesla;
  TimeUnit time = TimeUnit::kS;
};

/// Factor from the unit to SI (rad/s, m/s^2, uT, s); 1 for MagUnit::kAny.
double toSi(GyrUnit u);
double toSi(AccUnit u);
double toSi(MagUnit u);
double toSi(TimeUnit u);

/// The names used on the command line: rad/s deg/s; m/s2 g; uT nT G mG any; s ms us ns.
const char* name(GyrUnit u);
const char* name(AccUnit u);
const char* name(MagUnit u);
const char* name(TimeUnit u);
/// Parse a name as above; std::invalid_argument listing the valid names otherwise.
GyrUnit parseGyrUnit(const std::string& s);
AccUnit parseAccUnit(const std::string& s);
MagUnit parseMagUnit(const std::string& s);
TimeUnit parseTimeUnit(const std::string& s);

/// The column names the readers look for, by role (the first is the canonical name).
const std::vector<std::string>& canonicalColumns();

/// A mapping from canonical names to a file's own header names: "gyr_x=GyroX,acc_x=AccX" or, when
/// `spec` names a file, one "canonical=header" (or "canonical,header") per line, '#' comments.
/// Unknown canonical names and duplicates are std::invalid_argument naming them.
std::map<std::string, std::string> parseColumnMap(const std::string& spec);

/// The --columns option: a mapping (parseColumnMap), or, where `order_allowed` (a headerless
/// device), a comma-separated list without '=' naming the columns in order.
struct ColumnsOption {
  std::map<std::string, std::string> map;
  std::vector<std::string> order;
};
ColumnsOption parseColumnsOption(const std::string& spec, bool order_allowed);
/// --columns given more than once: the maps merged (a name mapped twice is an error), and at
/// most one order (the columns of an input without a header line, any names).
ColumnsOption parseColumnsOptions(const std::vector<std::string>& specs, bool order_allowed);

}  // namespace azimuth::io
