// The calibration file (JSON, versioned schema "azimuth-calibration" version 1): the three
// models with their units and formulas, fit residuals, standard errors and quality figures.
// Loading an invalid or incomplete file throws CalibrationError naming the field.
#pragma once

#include <cstddef>
#include <map>
#include <string>

#include "azimuth/calib/allan.hpp"
#include "azimuth/calib/fits.hpp"

namespace azimuth::calib {

/// A calibration file is a few kB; a larger one is not read.
constexpr std::size_t kMaxCalibrationFileBytes = 1 << 20;

/// Reads `path`; an absent file gives an empty document (for `calibrate ... -o` to add to). Only a
/// regular file of at most kMaxCalibrationFileBytes is read (never a device or a pipe).
std::string readTextOrEmpty(const std::string& path);

/// Adds (replaces) one sensor's section in the JSON text `doc` (empty: a new file) and returns
/// the new text.
std::string withMagnetometer(const std::string& doc, const MagCalibration& c);
std::string withAccelerometer(const std::string& doc, const AccelCalibration& c);
std::string withGyroscope(const std::string& doc, const GyroCalibration& c);
/// Sets the "mounting" section from `c`'s (has_mount): each sensor's axes in the body frame, as
/// --axes takes them ("y,x,-z", or "q:w,x,y,z" to every digit), applied after its model.
std::string withMounting(const std::string& doc, const SensorCalibration<double>& c);

/// Adds (replaces) the "noise" section: the Allan fit of every axis and the default filter's noise
/// parameters for this sensor (calibrate noise).
std::string withNoise(const std::string& doc, const NoiseCalibration& c);
/// A calibration file as read: the models and mounting `fuse` applies, and the filter parameters
/// of its "noise" section (name -> value in the table's unit, for qkf; empty without one).
struct CalibrationFile {
  SensorCalibration<double> sensors;
  std::map<std::string, double> noise;
};

/// Parses and validates a calibration file (one read, one parse); throws CalibrationError
/// naming the field.
CalibrationFile loadCalibrationFile(const std::string& path);
CalibrationFile parseCalibrationFile(const std::string& text, const std::string& name);
/// The models that `fuse` applies (the `sensors` of the above).
SensorCalibration<double> loadCalibration(const std::string& path);
SensorCalibration<double> parseCalibration(const std::string& text, const std::string& name);

/// The formats of `azimuth calibrate export`.
enum class ExportFormat {
  kCHeader,  ///< AZ_CALIBRATION_INIT, an az_calibration initialiser (include/azimuth/azimuth.h)
  kMatlab,   ///< M_x, o_x and the offset form (Fusion's convention) as MATLAB/Octave statements
  kJson,     ///< the models alone: M, o and the offset h per sensor
};
/// "c-header", "matlab" or "json"; throws std::invalid_argument naming the three otherwise.
ExportFormat exportFormatFromName(const std::string& name);
/// The calibration in `format`: every model as out = M raw + o (column vectors), and, where the
/// format holds it, the same model as out = M (raw - h), h = -M^-1 o. `source` names the file.
/// A mounting is folded into the models (R M and R o; M = R, o = 0 for a sensor without one).
/// `noise`: the file's noise parameters (CalibrationFile::noise), written as a function that sets
/// them in az_qkf_params (c-header), as variables (matlab), or as an object (json).
std::string exportCalibration(const SensorCalibration<double>& c, ExportFormat format,
                              const std::string& source,
                              const std::map<std::string, double>& noise = {});

}  // namespace azimuth::calib
