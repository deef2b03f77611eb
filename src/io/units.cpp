#include "azimuth/io/units.hpp"

#include "azimuth/io/output.hpp"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace azimuth::io {

namespace fs = std::filesystem;

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kStandardGravity = 9.80665;  // [m/s^2], the definition of 1 g

template <typename E, std::size_t N>
E parseNamed(const std::string& s, const char* what, const E (&values)[N]) {
  std::string valid;
  for (E v : values) {
    if (s == name(v)) return v;
    valid += std::string(valid.empty() ? "" : ", ") + name(v);
  }
  throw std::invalid_argument(std::string(what) + " unit '" + s + "' is not one of " + valid);
}

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}
}  // namespace

double toSi(GyrUnit u) {
  return u == GyrUnit::kDegPerS ? kPi / 180.0 : 1.0;
}
double toSi(AccUnit u) {
  return u == AccUnit::kG ? kStandardGravity : 1.0;
}
double toSi(MagUnit u) {
  switch (u) {
    case MagUnit::kNanoTesla:
      return 1e-3;
    case MagUnit::kGauss:
      return 100.0;
    case MagUnit::kMilliGauss:
      return 0.1;
    default:
      return 1.0;
  }
}
double toSi(TimeUnit u) {
  switch (u) {
    case TimeUnit::kMs:
      return 1e-3;
    case TimeUnit::kUs:
      return 1e-6;
    case TimeUnit::kNs:
      return 1e-9;
    default:
      return 1.0;
  }
}

const char* name(GyrUnit u) {
  return u == GyrUnit::kDegPerS ? "deg/s" : "rad/s";
}
const char* name(AccUnit u) {
  return u == AccUnit::kG ? "g" : "m/s2";
}
const char* name(MagUnit u) {
  switch (u) {
    case MagUnit::kNanoTesla:
      return "nT";
    case MagUnit::kGauss:
      return "G";
    case MagUnit::kMilliGauss:
      return "mG";
    case MagUnit::kAny:
      return "any";
    default:
      return "uT";
  }
}
const char* name(TimeUnit u) {
  switch (u) {
    case TimeUnit::kMs:
      return "ms";
    case TimeUnit::kUs:
      return "us";
    case TimeUnit::kNs:
      return "ns";
    default:
      return "s";
  }
}

GyrUnit parseGyrUnit(const std::string& s) {
  static constexpr GyrUnit kAll[] = {GyrUnit::kRadPerS, GyrUnit::kDegPerS};
  return parseNamed(s, "gyroscope", kAll);
}
AccUnit parseAccUnit(const std::string& s) {
  static constexpr AccUnit kAll[] = {AccUnit::kMPerS2, AccUnit::kG};
  return parseNamed(s, "accelerometer", kAll);
}
MagUnit parseMagUnit(const std::string& s) {
  static constexpr MagUnit kAll[] = {MagUnit::kMicroTesla, MagUnit::kNanoTesla, MagUnit::kGauss,
                                     MagUnit::kMilliGauss, MagUnit::kAny};
  return parseNamed(s, "magnetometer", kAll);
}
TimeUnit parseTimeUnit(const std::string& s) {
  static constexpr TimeUnit kAll[] = {TimeUnit::kS, TimeUnit::kMs, TimeUnit::kUs, TimeUnit::kNs};
  return parseNamed(s, "time", kAll);
}

const std::vector<std::string>& canonicalColumns() {
  static const std::vector<std::string> kNames = {
      "t_s",   "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z",    "mag_x",
      "mag_y", "mag_z", "qw",    "qx",    "qy",    "qz",    "movement", "ref_valid"};
  return kNames;
}

std::map<std::string, std::string> parseColumnMap(const std::string& spec) {
  std::vector<std::string> items;
  if (spec.find('=') == std::string::npos) {  // a mapping file: a regular file of a few kB
    std::string text;
    try {
      if (!fs::is_regular_file(spec))
        throw std::runtime_error(fs::is_directory(spec) ? "a directory"
                                 : fs::exists(spec)     ? "not a regular file: a device or a pipe"
                                                        : "no such file");
      text = readRegularFile(spec, 1 << 20);
    } catch (const std::exception& e) {
      throw std::invalid_argument("--columns: '" + spec +
                                  "' is neither NAME=HEADER,... nor a mapping file (" + e.what() +
                                  ")");
    }
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      line = trim(line);
      if (line.empty() || line[0] == '#') continue;
      const std::size_t c = line.find(',');
      if (line.find('=') == std::string::npos && c != std::string::npos) line[c] = '=';
      items.push_back(line);
    }
  } else {
    std::stringstream ss(spec);
    for (std::string item; std::getline(ss, item, ',');)
      if (!trim(item).empty()) items.push_back(trim(item));
  }
  const auto& known = canonicalColumns();
  std::map<std::string, std::string> out;
  for (const auto& item : items) {
    const std::size_t eq = item.find('=');
    if (eq == std::string::npos)
      throw std::invalid_argument("--columns: '" + item + "' is not NAME=HEADER");
    const std::string key = trim(item.substr(0, eq)), value = trim(item.substr(eq + 1));
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : " ") + k;
      throw std::invalid_argument("--columns: '" + key + "' is not a column Azimuth reads (" +
                                  list + ")");
    }
    if (value.empty()) throw std::invalid_argument("--columns: '" + key + "=' names no header");
    if (!out.emplace(key, value).second)
      throw std::invalid_argument("--columns: '" + key + "' is mapped twice");
  }
  return out;
}

ColumnsOption parseColumnsOption(const std::string& spec, bool order_allowed) {
  ColumnsOption c;
  if (spec.empty()) return c;
  if (order_allowed && spec.find('=') == std::string::npos && spec.find(',') != std::string::npos) {
    std::stringstream ss(spec);
    for (std::string name; std::getline(ss, name, ',');) c.order.push_back(trim(name));
  } else {
    c.map = parseColumnMap(spec);
  }
  return c;
}

ColumnsOption parseColumnsOptions(const std::vector<std::string>& specs, bool order_allowed) {
  ColumnsOption all;
  for (const auto& spec : specs) {
    ColumnsOption c = parseColumnsOption(spec, order_allowed);
    if (!c.order.empty()) {
      if (!all.order.empty())
        throw std::invalid_argument(
            "--columns: two column orders given; one names the columns in order, the others map "
            "names (NAME=HEADER,...)");
      all.order = std::move(c.order);
    }
    for (auto& [k, v] : c.map)
      if (!all.map.emplace(k, v).second)
        throw std::invalid_argument("--columns: '" + k + "' is mapped twice");
  }
  return all;
}

}  // namespace azimuth::io
