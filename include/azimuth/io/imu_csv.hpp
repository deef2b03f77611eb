// Timestamped IMU recordings as CSV: the layout of the BROAD dataset (columns found by header
// name, any order, extra columns ignored):
//   t_s (or t, time_s) [s]; gyr_x, gyr_y, gyr_z [rad/s]; acc_x, acc_y, acc_z [m/s^2];
//   mag_x, mag_y, mag_z [uT] (optional: without them the recording is 6D);
//   qw, qx, qy, qz (optional reference, scalar first); movement, ref_valid (optional, 0/1).
// Other layouts through ImuCsvOptions::columns (canonical name -> the file's header), other units
// through ImuCsvOptions::units: the samples are converted to the units above as they are read.
#pragma once

#include <array>
#include <functional>
#include <map>
#include <optional>
#include <string>

#include "azimuth/core/math/quaternion.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/io/units.hpp"

namespace azimuth::io {

struct ImuSample {
  double t = 0;                               ///< [s]
  Vec3<double> gyr_b = Vec3<double>::Zero();  ///< [rad/s], NaN when missing
  Vec3<double> acc_b = Vec3<double>::Zero();  ///< [m/s^2], NaN when missing
  Vec3<double> mag_b = Vec3<double>::Zero();  ///< [uT], NaN when missing
  Quaternion<double> q_ref{std::nan(""), std::nan(""), std::nan(""), std::nan("")};
  bool has_ref = false;  ///< the file has reference columns and this row's are finite
  int movement = 1;      ///< the movement column (1 when absent)
  long line = 0;         ///< line of the input file
  /// A line of one sensor (an input with a sensor column): 'g', 'a' or 'm', the others NaN;
  /// 0 for a row of every sensor.
  char sensor = 0;
};

struct ImuCsvOptions {
  /// The 0/1 column that marks the samples to score (default "movement"; when the file lacks it
  /// every sample counts, unless the name was given explicitly: then it is an error).
  std::string mask_column;
  /// Canonical name (t_s, gyr_x, ...) -> the file's header name; unmapped names are looked up
  /// as usual. A mapped header missing from the file is an error.
  std::map<std::string, std::string> columns;
  /// The column names in order for an input without a header line (empty: its first line is
  /// the header). Any names: canonical ones are found, others through `columns`.
  std::vector<std::string> header;
  /// The units of the columns; samples are converted to SI on reading.
  InputUnits units;
  /// > 0: a file without a time column is read at this rate [Hz] (t = row / rate); without it,
  /// a missing time column is an error.
  double rate_hz = 0;
  /// false: the reference (qw..qz, ref_valid) and movement columns are not parsed (fuse needs
  /// neither; the sample says has_ref = false, movement = 1).
  bool read_reference = true;
};

/// Streams samples from an IMU CSV. Throws InputError for a missing column, text where a
/// number belongs, or time going backwards (each naming the file, line and column).
class ImuCsvReader {
 public:
  /// `mask_column`: the 0/1 column that marks the samples to score (default "movement"; when the
  /// file lacks it every sample counts, unless the name was given explicitly: then it is an error).
  explicit ImuCsvReader(const std::string& path, const std::string& mask_column = "");
  ImuCsvReader(const std::string& path, const ImuCsvOptions& options);
  /// From an open descriptor (a device, a socket, a pipe; see CsvReader's descriptor
  /// constructor): `header` empty reads the header line, otherwise names the columns in order.
  ImuCsvReader(int fd, const std::string& name, const ImuCsvOptions& options,
               const std::vector<std::string>& header = {}, std::function<bool()> stop = {});
  /// The underlying reader (reattach, line sink, arrival times).
  CsvReader& csv() { return csv_; }
  /// Forget the last time stamp (after a reconnection the device's clock may have restarted).
  void restartClock() {
    first_ = true;
    last_by_sensor_[0] = last_by_sensor_[1] = last_by_sensor_[2] = -1e300;
  }
  /// The next stamp may go back as far as t [s] (once): the last one was a corrupt jump ahead.
  void allowRewindTo(double t) { rewind_to_ = t; }
  bool next(ImuSample& s);
  bool hasMag() const { return mag_[0] >= 0 || mixed_; }
  /// Lines of one sensor each: a sensor column (sensor, type, sensor_type) with gyr / gyro /
  /// gyroscope, acc / accel / accelerometer, mag / magnetometer / magnetic_field, and x, y, z.
  /// Lines of other sensors are skipped and counted (skippedLines()).
  bool mixed() const { return mixed_; }
  long skippedLines() const { return skipped_; }
  bool hasReference() const { return ref_[0] >= 0; }
  const std::string& path() const { return csv_.path(); }
  bool live() const { return csv_.live(); }

 private:
  int find(const std::vector<std::string>& names) const;
  void resolve();
  /// The current line of a mixed input into s; false for another sensor's line (skipped).
  bool readMixed(ImuSample& s);
  [[noreturn]] void backwards(const ImuSample& s, double last) const;
  /// One line: 1 a sample, 2 a line skipped, 0 the end.
  int nextLine(ImuSample& s);
  ImuCsvOptions options_;
  CsvReader csv_;
  double t_scale_ = 1, gyr_scale_ = 1, acc_scale_ = 1, mag_scale_ = 1;
  int t_ = -1;
  std::array<int, 3> gyr_{}, acc_{}, mag_{};
  std::array<int, 4> ref_{};
  int movement_ = -1, ref_valid_ = -1;
  bool mixed_ = false;
  int sensor_ = -1;
  std::array<int, 3> xyz_{};
  long skipped_ = 0;
  double last_t_ = -1e300;
  double last_by_sensor_[3] = {-1e300, -1e300, -1e300};  ///< one sensor per line: g, a, m
  double rewind_to_ = 1e300;  ///< allowRewindTo(): the earliest stamp the next line may have
  bool first_ = true;
  long rows_ = 0;
};

/// Writes a recording in the layout ImuCsvReader reads (BROAD's): t_s, gyr [rad/s], acc
/// [m/s^2], mag, the reference qw..qz (sensor to ENU, converted from the q_nb NED given),
/// movement, ref_valid (1). The simulator's truth and the sensor zoo write through it.
class ReferenceCsvWriter {
 public:
  /// Significant digits of the readings and of the quaternion.
  struct Digits {
    int readings = 10;
    int quaternion = 12;
  };
  ReferenceCsvWriter(const std::string& path, Digits digits);
  void row(double t_s, const Vec3<double>& gyr_b, const Vec3<double>& acc_b,
           const Vec3<double>& mag_b, const Quaternion<double>& q_nb_ned, int movement);
  void close() { w_.close(); }

 private:
  CsvWriter w_;
  Digits digits_;
};

}  // namespace azimuth::io
