#include "azimuth/calib/session_csv.hpp"

#include <array>
#include <cmath>
#include <string>

namespace azimuth::calib {

namespace {
using V = Vec3<double>;

std::array<int, 3> requireColumns(const io::CsvReader& csv, const std::string& prefix) {
  std::array<int, 3> c{};
  const char* axes[3] = {"_x", "_y", "_z"};
  for (int i = 0; i < 3; ++i) {
    c[i] = csv.findColumn({prefix + axes[i]});
    if (c[i] < 0) throw io::InputError(csv.path(), 1, prefix + axes[i], "missing column");
  }
  return c;
}

V readVec3(io::CsvReader& csv, const std::array<int, 3>& c) {
  return V(csv.number(c[0]), csv.number(c[1]), csv.number(c[2]));
}
}  // namespace

MagSession readMagSession(io::CsvReader& csv) {
  const auto cols = requireColumns(csv, "mag");
  const int py = csv.findColumn({"platform_yaw_deg"}), pp = csv.findColumn({"platform_pitch_deg"}),
            pr = csv.findColumn({"platform_roll_deg"});
  MagSession s;
  while (csv.next()) {
    const V r = readVec3(csv, cols);
    if (!r.allFinite()) continue;
    s.raw.push_back(r);
    s.platform_deg.push_back(py >= 0 && pp >= 0 && pr >= 0
                                 ? V(csv.number(py), csv.number(pp), csv.number(pr))
                                 : V::Constant(std::nan("")));
  }
  return s;
}

AccelSession readAccelSession(io::CsvReader& csv, bool* has_positions) {
  const auto cols = requireColumns(csv, "acc");
  const int pc = csv.findColumn({"position"});
  if (has_positions) *has_positions = pc >= 0;
  AccelSession s;
  while (csv.next()) {
    const V r = readVec3(csv, cols);
    if (!r.allFinite()) continue;
    s.raw.push_back(r);
    s.position.push_back(pc >= 0 ? std::string(csv.field(pc)) : "");
  }
  return s;
}

GyroSession readGyroSession(io::CsvReader& csv) {
  const auto cols = requireColumns(csv, "gyr");
  const int rc = csv.findColumn({"rate_dps"}), ac = csv.findColumn({"axis"});
  if ((rc < 0) != (ac < 0))
    throw io::InputError(csv.path(), 1, rc < 0 ? "rate_dps" : "axis",
                         "missing column (rate_dps and axis go together)");
  GyroSession s;
  while (csv.next()) {
    const V r = readVec3(csv, cols);
    if (!r.allFinite()) continue;
    s.raw.push_back(r);
    s.rate_dps.push_back(rc >= 0 ? csv.number(rc) : std::nan(""));
    s.axis.push_back(ac >= 0 ? std::string(csv.field(ac)) : "");
  }
  return s;
}

}  // namespace azimuth::calib
