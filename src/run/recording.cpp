#include "azimuth/run/recording.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "azimuth/io/csv.hpp"
#include "azimuth/io/output.hpp"
#include "azimuth/io/zip.hpp"

namespace azimuth::run {

namespace fs = std::filesystem;

namespace {
/// The files a recording is read from, by the lower-case name without .csv / .csv.gz.
enum Kind { kGyr, kAcc, kMag, kTotal, kGravity, kMetadata, kOther };

Kind kindOf(const std::string& filename) {
  std::string stem = io::lowerCase(filename);
  bool csv = false;
  for (const std::string ext : {".csv.gz", ".csv"})
    if (!csv && stem.size() > ext.size() &&
        stem.compare(stem.size() - ext.size(), std::string::npos, ext) == 0) {
      stem.resize(stem.size() - ext.size());
      csv = true;
    }
  if (!csv) return kOther;
  static const std::vector<std::pair<Kind, std::vector<std::string>>> kNames = {
      {kGyr, {"gyroscope", "gyro", "gyr"}},
      {kAcc, {"accelerometer", "accel", "acc"}},
      {kMag, {"magnetometer", "magnetic_field", "mag"}},
      {kTotal, {"totalacceleration"}},
      {kGravity, {"gravity"}},
      {kMetadata, {"metadata"}}};
  for (const auto& [k, names] : kNames)
    if (std::find(names.begin(), names.end(), stem) != names.end()) return k;
  return kOther;
}

std::string basename(const std::string& member) {
  const std::size_t slash = member.rfind('/');
  return slash == std::string::npos ? member : member.substr(slash + 1);
}

/// Sensor Logger's Metadata.csv: its platform ("ios", "android") and whether "Standardise Units
/// & Frames" was on; false if the file is not Sensor Logger's.
bool sensorLoggerMetadata(const std::string& path, std::string& platform, bool& standardised) {
  io::CsvReader csv(path);
  const int p = csv.findColumn({"platform"}), s = csv.findColumn({"standardisation"});
  if (csv.findColumn({"recording epoch time"}) < 0 || p < 0 || !csv.next()) return false;
  platform = io::lowerCase(std::string(csv.field(p)));
  standardised = s >= 0 && csv.field(s) == "true";
  return true;
}

/// Sensor Logger's accelerometer files turned into the reading to fuse (see the header).
void sensorLogger(RecordingFiles& r, const std::string& total, const std::string& gravity,
                  const std::string& metadata, const std::string& input) {
  std::string platform;
  bool standardised = false;
  if (metadata.empty() || !sensorLoggerMetadata(metadata, platform, standardised)) return;
  r.time_ns = true;      // its `time` is epoch nanoseconds
  if (!total.empty()) {  // Android: the raw reading, gravity included
    r.acc = total;
    r.layout = "Sensor Logger (" + platform +
               "): TotalAcceleration.csv is the accelerometer (its Accelerometer.csv is the "
               "acceleration without gravity)";
    return;
  }
  if (r.acc.empty()) return;
  if (gravity.empty())
    throw std::invalid_argument(
        input +
        ": a Sensor Logger recording whose Accelerometer.csv is the acceleration without "
        "gravity, and with neither TotalAcceleration.csv nor Gravity.csv to restore it: record "
        "TotalAcceleration (Android) or Gravity (iOS) as well");
  r.gravity = gravity;
  r.acc_sign = platform == "ios" && !standardised ? -1.0 : 1.0;
  r.layout = "Sensor Logger (" + platform + (standardised ? ", standardised" : "") +
             "): the accelerometer is Accelerometer.csv + Gravity.csv" +
             (r.acc_sign < 0 ? ", negated (iOS's inertial-force convention)" : "");
}

/// The recording's files by kind (`names` as the user knows them, `paths` where they are).
RecordingFiles pick(const std::string& input, const std::vector<std::string>& names,
                    const std::vector<std::string>& paths, const char* what) {
  RecordingFiles r;
  std::string* slot[] = {&r.gyr, &r.acc, &r.mag};
  std::string total, gravity, metadata;
  std::string* extra[] = {&total, &gravity, &metadata};
  std::string seen, named[kOther];
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i < 12) seen += (seen.empty() ? "" : ", ") + names[i];
    const Kind k = kindOf(basename(names[i]));
    if (k == kOther) continue;
    if (!named[k].empty())
      throw std::invalid_argument("fuse: " + input + " has two files for one sensor: " + named[k] +
                                  " and " + names[i]);
    named[k] = names[i];
    *(k <= kMag ? slot[k] : extra[k - kTotal]) = paths[i];
  }
  sensorLogger(r, total, gravity, metadata, input);
  if (r.gyr.empty() || r.acc.empty())
    throw std::invalid_argument(
        "fuse: " + input + " is a " + what +
        " without Gyroscope.csv and Accelerometer.csv (or gyro.csv, acc.csv; Magnetometer.csv "
        "optional); it holds: " +
        (seen.empty() ? std::string("nothing") : seen) +
        (names.size() > 12 ? " and " + std::to_string(names.size() - 12) + " more" : ""));
  return r;
}
}  // namespace

ScratchDir::ScratchDir(const std::string& label) {
  static std::atomic<int> count{0};
  path_ = (fs::temp_directory_path() /
           ("azimuth-" + label + "-" + std::to_string(::getpid()) + "-" + std::to_string(count++)))
              .string();
  fs::create_directories(path_);
  io::registerTemporary(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(path_, ec))
    io::unregisterTemporary(e.path().string());
  io::unregisterTemporary(path_);
  fs::remove_all(path_, ec);
}

std::string ScratchDir::file(const std::string& name) {
  const std::string p = path_ + "/" + name;
  io::registerTemporary(p);
  return p;
}

namespace {
bool isZip(const std::string& input) {
  std::error_code ec;
  return !input.empty() && input != "-" && fs::is_regular_file(input, ec) &&
         io::looksLikeZip(input);
}
}  // namespace

bool isRecording(const std::string& input) {
  std::error_code ec;
  return !input.empty() && input != "-" && (fs::is_directory(input, ec) || isZip(input));
}

RecordingFiles recordingFiles(const std::string& input) {
  std::vector<std::string> names, paths;
  if (!isZip(input)) {
    std::vector<fs::path> entries;
    for (const auto& e : fs::directory_iterator(input)) entries.push_back(e.path());
    std::sort(entries.begin(), entries.end());
    for (const auto& e : entries) {
      names.push_back(e.filename().string());
      paths.push_back(e.string());
    }
    return pick(input, names, paths, "folder");
  }
  auto scratch = std::make_unique<ScratchDir>("zip");
  // The members this reads are extracted under their own names (one of each: two of a name
  // are refused by pick), the others only listed.
  std::map<std::string, std::string> shown;
  for (const auto& m : io::zipMembers(input)) {
    if (m.directory()) continue;
    names.push_back(m.name);
    const std::string name = basename(m.name);
    if (kindOf(name) == kOther || shown.count(scratch->path() + "/" + name)) {
      paths.push_back("");
      continue;
    }
    paths.push_back(scratch->file(name));
    io::extractZipMember(input, m, paths.back());
    shown[paths.back()] = input + ":" + m.name;
  }
  RecordingFiles r = pick(input, names, paths, "zip archive");
  r.shown = std::move(shown);
  r.scratch = std::move(scratch);
  return r;
}

}  // namespace azimuth::run
