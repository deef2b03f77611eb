#include "azimuth/io/imu_csv.hpp"

#include "azimuth/core/math/frames.hpp"

#include <cmath>

namespace azimuth::io {

ImuCsvReader::ImuCsvReader(const std::string& path, const std::string& mask_column)
    : ImuCsvReader(path, [&] {
        ImuCsvOptions o;
        o.mask_column = mask_column;
        return o;
      }()) {}

// A canonical name's column: the mapped header when --columns names one (which must exist), else
// the first of `names` found in the header.
int ImuCsvReader::find(const std::vector<std::string>& names) const {
  const auto m = options_.columns.find(names.front());
  if (m != options_.columns.end()) {
    const int c = csv_.findColumn({m->second});
    if (c < 0) {
      std::string have;
      for (const auto& h : csv_.header()) have += (have.empty() ? "" : ", ") + h;
      throw InputError(
          csv_.path(), 1, m->second,
          "missing column (mapped to " + names.front() + " by --columns); the header has: " + have);
    }
    return c;
  }
  return csv_.findColumn(names);
}

ImuCsvReader::ImuCsvReader(const std::string& path, const ImuCsvOptions& options)
    : options_(options), csv_(path, options.header) {
  resolve();
}

ImuCsvReader::ImuCsvReader(int fd, const std::string& name, const ImuCsvOptions& options,
                           const std::vector<std::string>& header, std::function<bool()> stop)
    : options_(options), csv_(fd, name, header.empty() ? options.header : header, std::move(stop)) {
  resolve();
}

void ImuCsvReader::resolve() {
  const auto missing = [&](const std::string& name, const std::string& looked_for) {
    std::string have;
    const auto& header = csv_.header();
    constexpr std::size_t kShown = 40;  // a header of 100 000 columns is not repeated in full
    for (std::size_t i = 0; i < header.size() && i < kShown; ++i)
      have += (have.empty() ? "" : ", ") + header[i];
    if (header.size() > kShown)
      have += ", ... (" + std::to_string(header.size() - kShown) + " more)";
    std::string msg = "missing column (looked for " + looked_for + "); the header has: " + have;
    if (csv_.header().size() == 1)
      msg += " (one column: is the separator something other than , ; or tab?)";
    else
      msg += " (name the columns with --columns " + name + "=HEADER,...)";
    return InputError(csv_.path(), 1, name, msg);
  };
  t_ = find({"t_s", "t", "time_s", "time"});
  if (t_ < 0 && !(options_.rate_hz > 0))
    throw missing("t_s", "'t_s', 't', 'time_s', 'time'; without time stamps give --rate HZ");
  const char* axes = "xyz";
  // One sensor per line: a sensor column and x, y, z.
  sensor_ = find({"sensor", "type", "sensor_type"});
  if (sensor_ >= 0 && find({"gyr_x", "gyro_x"}) < 0) {
    for (int i = 0; i < 3; ++i) {
      xyz_[static_cast<size_t>(i)] = find({std::string(1, axes[i])});
      if (xyz_[static_cast<size_t>(i)] < 0)
        throw missing(std::string(1, axes[i]), std::string("'") + axes[i] +
                                                   "' (a sensor column: one sensor per line, "
                                                   "its values in x, y, z)");
    }
    mixed_ = true;
    mag_ = gyr_ = acc_ = {-1, -1, -1};
    ref_ = {-1, -1, -1, -1};
    movement_ = ref_valid_ = -1;
    t_scale_ = toSi(options_.units.time);
    gyr_scale_ = toSi(options_.units.gyr);
    acc_scale_ = toSi(options_.units.acc);
    mag_scale_ = toSi(options_.units.mag);
    return;
  }
  int found_mag = 0;
  for (int i = 0; i < 3; ++i) {
    const std::string x(1, axes[i]);
    gyr_[static_cast<size_t>(i)] = find({"gyr_" + x, "gyro_" + x});
    if (gyr_[static_cast<size_t>(i)] < 0)
      throw missing("gyr_" + x, "'gyr_" + x + "', 'gyro_" + x + "'");
    acc_[static_cast<size_t>(i)] = find({"acc_" + x});
    if (acc_[static_cast<size_t>(i)] < 0) throw missing("acc_" + x, "'acc_" + x + "'");
    mag_[static_cast<size_t>(i)] = find({"mag_" + x});
    found_mag += mag_[static_cast<size_t>(i)] >= 0;
  }
  if (found_mag != 0 && found_mag != 3)
    for (int i = 0; i < 3; ++i)
      if (mag_[static_cast<size_t>(i)] < 0)
        throw missing(std::string("mag_") + axes[i], std::string("'mag_") + axes[i] + "'");
  if (found_mag != 3) mag_ = {-1, -1, -1};
  const std::array<const char*, 4> r{"qw", "qx", "qy", "qz"};
  for (size_t i = 0; i < 4; ++i) ref_[i] = find({r[i]});
  if (ref_[0] < 0 || ref_[1] < 0 || ref_[2] < 0 || ref_[3] < 0) ref_ = {-1, -1, -1, -1};
  if (options_.mask_column.empty()) {
    movement_ = find({"movement"});
  } else {
    movement_ = csv_.findColumn({options_.mask_column});
    if (movement_ < 0) throw missing(options_.mask_column, "'" + options_.mask_column + "'");
  }
  ref_valid_ = find({"ref_valid"});
  t_scale_ = toSi(options_.units.time);
  gyr_scale_ = toSi(options_.units.gyr);
  acc_scale_ = toSi(options_.units.acc);
  mag_scale_ = toSi(options_.units.mag);
}

bool ImuCsvReader::next(ImuSample& s) {
  // A mixed input's lines of other sensors are skipped (a loop: thousands in a row are fine).
  for (;;) {
    const int got = nextLine(s);
    if (got != 2) return got == 1;
  }
}

int ImuCsvReader::nextLine(ImuSample& s) {
  if (!csv_.next()) return 0;
  s.line = csv_.lineNumber();
  if (t_ < 0) {  // no time column: the stated rate
    s.t = static_cast<double>(rows_++) / options_.rate_hz;
  } else {
    s.t = csv_.number(t_) * t_scale_;
  }
  if (t_ >= 0 && !std::isfinite(s.t))
    throw InputError(csv_.path(), s.line, csv_.header()[static_cast<size_t>(t_)],
                     "time stamp missing or not finite");
  const bool rewound = s.t >= rewind_to_;
  rewind_to_ = 1e300;
  if (mixed_) {  // one sensor per line: each sensor's own stamps in order, not all lines'
    if (!readMixed(s)) return 2;
    double& last = last_by_sensor_[s.sensor == 'g' ? 0 : s.sensor == 'a' ? 1 : 2];
    if (t_ >= 0 && !first_ && s.t < last && !rewound) backwards(s, last);
    first_ = false;
    last = s.t;
    return 1;
  }
  if (t_ >= 0 && !first_ && s.t < last_t_ && !rewound) backwards(s, last_t_);
  first_ = false;
  last_t_ = s.t;
  for (int i = 0; i < 3; ++i) {
    s.gyr_b(i) = csv_.number(gyr_[static_cast<size_t>(i)]) * gyr_scale_;
    s.acc_b(i) = csv_.number(acc_[static_cast<size_t>(i)]) * acc_scale_;
    s.mag_b(i) = hasMag() ? csv_.number(mag_[static_cast<size_t>(i)]) * mag_scale_ : std::nan("");
  }
  if (hasReference() && options_.read_reference) {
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
  if (movement_ >= 0 && options_.read_reference) {
    const double v = csv_.number(movement_);
    s.movement = std::isfinite(v) && v != 0.0 ? 1 : 0;
  } else {
    s.movement = 1;
  }
  return 1;
}

void ImuCsvReader::backwards(const ImuSample& s, double last) const {
  throw InputError(csv_.path(), s.line, csv_.header()[static_cast<size_t>(t_)],
                   "time goes backwards (" + std::to_string(s.t) + " s after " +
                       std::to_string(last) + " s" +
                       (mixed_ ? std::string(" of the same sensor)") : std::string(")")));
}

bool ImuCsvReader::readMixed(ImuSample& s) {
  const std::string kind = lowerCase(std::string(csv_.field(sensor_)));
  const char k = kind == "gyr" || kind == "gyro" || kind == "gyroscope"                ? 'g'
                 : kind == "acc" || kind == "accel" || kind == "accelerometer"         ? 'a'
                 : kind == "mag" || kind == "magnetometer" || kind == "magnetic_field" ? 'm'
                                                                                       : 0;
  if (k == 0) {
    ++skipped_;  // another sensor's line (light, pressure, ...): counted, not fused
    return false;
  }
  const double scale = k == 'g' ? gyr_scale_ : k == 'a' ? acc_scale_ : mag_scale_;
  const Vec3<double> v(csv_.number(xyz_[0]) * scale, csv_.number(xyz_[1]) * scale,
                       csv_.number(xyz_[2]) * scale);
  const Vec3<double> nan = Vec3<double>::Constant(std::nan(""));
  s.gyr_b = k == 'g' ? v : nan;
  s.acc_b = k == 'a' ? v : nan;
  s.mag_b = k == 'm' ? v : nan;
  s.sensor = k;
  s.has_ref = false;
  s.movement = 1;
  return true;
}

ReferenceCsvWriter::ReferenceCsvWriter(const std::string& path, Digits digits)
    : w_(path), digits_(digits) {
  w_.writeHeader({"t_s", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z", "mag_x", "mag_y",
                  "mag_z", "qw", "qx", "qy", "qz", "movement", "ref_valid"});
}

void ReferenceCsvWriter::row(double t_s, const Vec3<double>& gyr_b, const Vec3<double>& acc_b,
                             const Vec3<double>& mag_b, const Quaternion<double>& q_nb_ned,
                             int movement) {
  w_.field(t_s, 10);
  for (const auto* v : {&gyr_b, &acc_b, &mag_b})
    for (int i = 0; i < 3; ++i) w_.field((*v)(i), digits_.readings);
  const Quaternion<double> q = nedToFrame(q_nb_ned, NavFrame::kEnu);
  for (double c : {q.w, q.x, q.y, q.z}) w_.field(c, digits_.quaternion);
  w_.field(static_cast<long>(movement));
  w_.field(1L);
  w_.endRow();
}

}  // namespace azimuth::io
