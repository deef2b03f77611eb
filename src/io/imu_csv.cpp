#include "azimuth/io/imu_csv.hpp"

#include <cmath>

namespace azimuth::io {

namespace {
int require(const CsvReader& csv, const std::vector<std::string>& names) {
  const int c = csv.findColumn(names);
  if (c < 0) {
    std::string alts;
    for (const auto& n : names) alts += (alts.empty() ? "'" : ", '") + n + "'";
    throw InputError(csv.path(), 1, names.front(), "missing column (looked for " + alts + ")");
  }
  return c;
}
template <size_t N>
bool findAll(const CsvReader& csv, const std::array<const char*, N>& names, const char* alt_prefix,
             std::array<int, N>& out) {
  int found = 0;
  for (size_t i = 0; i < N; ++i) {
    std::vector<std::string> alts{names[i]};
    if (alt_prefix) alts.push_back(std::string(alt_prefix) + std::string(names[i]).substr(3));
    out[i] = csv.findColumn(alts);
    if (out[i] >= 0) ++found;
  }
  if (found != 0 && found != static_cast<int>(N)) {
    for (size_t i = 0; i < N; ++i)
      if (out[i] < 0) throw InputError(csv.path(), 1, names[i], "missing column");
  }
  return found == static_cast<int>(N);
}
}  // namespace

ImuCsvReader::ImuCsvReader(const std::string& path, const std::string& mask_column) : csv_(path) {
  t_ = require(csv_, {"t_s", "t", "time_s", "time"});
  const std::array<const char*, 3> g{"gyr_x", "gyr_y", "gyr_z"};
  const std::array<const char*, 3> a{"acc_x", "acc_y", "acc_z"};
  const std::array<const char*, 3> m{"mag_x", "mag_y", "mag_z"};
  if (!findAll(csv_, g, "gyro", gyr_)) throw InputError(csv_.path(), 1, "gyr_x", "missing column");
  if (!findAll(csv_, a, nullptr, acc_)) throw InputError(csv_.path(), 1, "acc_x", "missing column");
  if (!findAll(csv_, m, nullptr, mag_)) mag_ = {-1, -1, -1};
  const std::array<const char*, 4> r{"qw", "qx", "qy", "qz"};
  for (size_t i = 0; i < 4; ++i) ref_[i] = csv_.findColumn({r[i]});
  if (ref_[0] < 0 || ref_[1] < 0 || ref_[2] < 0 || ref_[3] < 0) ref_ = {-1, -1, -1, -1};
  if (mask_column.empty()) {
    movement_ = csv_.findColumn({"movement"});
  } else {
    movement_ = require(csv_, {mask_column});
  }
  ref_valid_ = csv_.findColumn({"ref_valid"});
}

bool ImuCsvReader::next(ImuSample& s) {
  if (!csv_.next()) return false;
  s.line = csv_.lineNumber();
  s.t = csv_.number(t_);
  if (!std::isfinite(s.t))
    throw InputError(csv_.path(), s.line, csv_.header()[static_cast<size_t>(t_)],
                     "time stamp missing or not finite");
  if (!first_ && s.t < last_t_)
    throw InputError(csv_.path(), s.line, csv_.header()[static_cast<size_t>(t_)],
                     "time goes backwards (" + std::to_string(s.t) + " s after " +
                         std::to_string(last_t_) + " s)");
  first_ = false;
  last_t_ = s.t;
  for (int i = 0; i < 3; ++i) {
    s.gyr_b(i) = csv_.number(gyr_[static_cast<size_t>(i)]);
    s.acc_b(i) = csv_.number(acc_[static_cast<size_t>(i)]);
    s.mag_b(i) = hasMag() ? csv_.number(mag_[static_cast<size_t>(i)]) : std::nan("");
  }
  if (hasReference()) {
    s.q_ref = Quaternion<double>(csv_.number(ref_[0]), csv_.number(ref_[1]), csv_.number(ref_[2]),
                                 csv_.number(ref_[3]));
    s.has_ref = s.q_ref.allFinite() && s.q_ref.squaredNorm() > 0;
    if (ref_valid_ >= 0) {
      const double v = csv_.number(ref_valid_);
      s.has_ref = s.has_ref && v == 1.0;
    }
  } else {
    s.has_ref = false;
  }
  if (movement_ >= 0) {
    const double v = csv_.number(movement_);
    s.movement = std::isfinite(v) && v != 0.0 ? 1 : 0;
  } else {
    s.movement = 1;
  }
  return true;
}

}  // namespace azimuth::io
