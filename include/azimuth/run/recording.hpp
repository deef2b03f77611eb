// A recording as loggers and phone apps export it (host side): a folder or a .zip of one CSV
// per sensor. Finds the sensor files by name and knows the layouts whose names mislead:
// Sensor Logger's Accelerometer.csv is the acceleration *without* gravity (its
// TotalAcceleration.csv, on Android, is the accelerometer's reading; on iOS the reading is
// Accelerometer + Gravity, negated unless "Standardise Units & Frames" was on, as its
// Metadata.csv says). Published layouts: github.com/tszheichoi/awesome-sensor-logger (UNITS.md,
// COORDINATES.md, CROSSPLATFORM.md); phyphox's export sets ("Time (s)", "Gyroscope x (rad/s)",
// ...) are read by their column names (sensor_files.hpp).
#pragma once

#include <map>
#include <memory>
#include <string>

namespace azimuth::run {

/// A temporary directory of the run (for a zip's members), removed when this goes and on
/// SIGINT / SIGTERM / SIGHUP (io::registerTemporary).
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& label);
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }
  /// A file in it, registered for removal.
  std::string file(const std::string& name);

 private:
  std::string path_;
};

/// The files of a recording, to read as --gyr, --acc, --mag.
struct RecordingFiles {
  std::string gyr, acc, mag;  ///< paths ("" none)
  std::string gravity;        ///< added to acc before fusing ("" none): see addGravity
  double acc_sign = 1;        ///< -1: iOS's inertial-force convention (acc and gravity negated)
  std::string layout;         ///< what was recognised, said to the user ("" a plain folder)
  bool time_ns = false;       ///< the layout's time column is in ns (Sensor Logger's `time`)
  std::map<std::string, std::string> shown;  ///< an extracted file -> ARCHIVE:MEMBER
  std::unique_ptr<ScratchDir> scratch;       ///< a zip's extracted members, while this lives
};

/// Whether `input` is a recording: a folder, or a zip archive (a regular file that starts like
/// one).
bool isRecording(const std::string& input);

/// The sensor files of the folder or zip `input`: Gyroscope.csv, Accelerometer.csv,
/// Magnetometer.csv (or gyro, gyr; accel, acc; magnetic_field, mag; .csv or .csv.gz, any case;
/// in a zip at any depth) and Sensor Logger's TotalAcceleration.csv, Gravity.csv and
/// Metadata.csv. A zip's members are extracted into a scratch directory, removed with the
/// result. Throws std::invalid_argument
/// (two files for one sensor, no gyro or accelerometer, Sensor Logger's acceleration without
/// its gravity) with the listing, io::ZipError for an archive that cannot be read.
RecordingFiles recordingFiles(const std::string& input);

}  // namespace azimuth::run
