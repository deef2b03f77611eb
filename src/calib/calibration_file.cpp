#include "azimuth/calib/calibration_file.hpp"

#include "azimuth/core/math/quaternion.hpp"
#include "azimuth/io/axes.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/io/output.hpp"

#include <Eigen/SVD>
#include <cstdint>

#include <nlohmann/json.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace azimuth::calib {

using json = nlohmann::json;

namespace {
constexpr const char* kSchema = "azimuth-calibration";
constexpr int kVersion = 1;
constexpr const char* kMountingConvention =
    "each sensor's axes in the body frame, applied after its model: \"y,x,-z\" is body x = "
    "sensor y, body y = sensor x, body z = -sensor z; q:w,x,y,z is q_bs (v_b = q_bs * v_s); "
    "rpy_deg:roll,pitch,yaw is R_bs = Rz(yaw) Ry(pitch) Rx(roll)";

json mat(const Mat3<double>& m) {
  json j = json::array();
  for (int i = 0; i < 3; ++i) j.push_back({m(i, 0), m(i, 1), m(i, 2)});
  return j;
}
json vec(const Vec3<double>& v) {
  return {v(0), v(1), v(2)};
}
json k4x3(const Eigen::Matrix<double, 4, 3>& k) {
  json j = json::array();
  for (int i = 0; i < 4; ++i) j.push_back({k(i, 0), k(i, 1), k(i, 2)});
  return j;
}

json parseOrNew(const std::string& doc) {
  if (doc.empty()) return json{{"schema", kSchema}, {"version", kVersion}};
  json j;
  try {
    j = json::parse(doc);
  } catch (const json::parse_error& e) {
    throw CalibrationError(std::string("calibration file is not valid JSON: ") + e.what());
  }
  if (!j.is_object() || j.value("schema", "") != kSchema)
    throw CalibrationError("calibration file: field 'schema' must be \"azimuth-calibration\"");
  return j;
}

// The part every linear model's section shares: formula, units, M and o, the fit's K and residual.
json linearSection(const LinearFit& f, const std::string& formula, const std::string& unit) {
  return {{"formula", formula},     {"unit", unit},
          {"raw_unit", "LSB"},      {"M", mat(f.model.M)},
          {"o", vec(f.model.o)},    {"K_eq14", k4x3(f.K)},
          {"K_std", k4x3(f.K_std)}, {"residual_rms", f.residual_rms},
          {"residual_unit", unit},  {"equations", f.equations}};
}

// Validating readers: each names the field it could not read. Entries beyond this magnitude
// (in the file's units: SI or uT per LSB, SI or uT) are no sensor's calibration.
constexpr double kMaxCalibrationValue = 1e6;
constexpr double kMaxCalibrationCondition = 1e3;
const json& field(const json& j, const std::string& path, const std::string& key) {
  if (!j.is_object() || !j.contains(key))
    throw CalibrationError("calibration file: field '" + path + key + "' missing");
  return j.at(key);
}
Mat3<double> readMat(const json& j, const std::string& path) {
  Mat3<double> m;
  if (!j.is_array() || j.size() != 3)
    throw CalibrationError("calibration file: field '" + path + "' must be a 3x3 array of numbers");
  for (int i = 0; i < 3; ++i) {
    const json& row = j[static_cast<size_t>(i)];
    if (!row.is_array() || row.size() != 3)
      throw CalibrationError("calibration file: field '" + path +
                             "' must be a 3x3 array of numbers");
    for (int k = 0; k < 3; ++k) {
      if (!row[static_cast<size_t>(k)].is_number())
        throw CalibrationError("calibration file: field '" + path +
                               "' must be a 3x3 array of numbers");
      m(i, k) = row[static_cast<size_t>(k)].get<double>();
    }
  }
  if (!m.allFinite())
    throw CalibrationError("calibration file: field '" + path + "' is not finite");
  if (m.cwiseAbs().maxCoeff() > kMaxCalibrationValue)
    throw CalibrationError("calibration file: field '" + path + "' has an entry beyond " +
                           std::to_string(kMaxCalibrationValue) + ": not a sensor's calibration");
  // A sensor's calibration is close to a scaled rotation; a condition number far above 1 turns
  // the readings into noise (and a singular one loses an axis).
  const Eigen::JacobiSVD<Mat3<double>> svd(m);
  const auto sv = svd.singularValues();
  if (!(sv(2) > 0.0) || sv(0) / sv(2) > kMaxCalibrationCondition)
    throw CalibrationError(
        "calibration file: field '" + path +
        "' is singular or ill-conditioned "
        "(condition number " +
        (sv(2) > 0.0 ? std::to_string(sv(0) / sv(2)) : std::string("infinite")) + ", at most " +
        std::to_string(static_cast<int>(kMaxCalibrationCondition)) + " accepted)");
  return m;
}
Vec3<double> readVec(const json& j, const std::string& path) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw CalibrationError("calibration file: field '" + path + "' must be an array of 3 numbers");
  const Vec3<double> v(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  if (!v.allFinite() || v.cwiseAbs().maxCoeff() > kMaxCalibrationValue)
    throw CalibrationError("calibration file: field '" + path + "' is not finite or beyond " +
                           std::to_string(kMaxCalibrationValue));
  return v;
}
LinearSensorModel<double> readLinear(const json& sec, const std::string& name) {
  LinearSensorModel<double> m;
  m.M = readMat(field(sec, name + ".", "M"), name + ".M");
  m.o = readVec(field(sec, name + ".", "o"), name + ".o");
  return m;
}
/// The "mounting" section: each sensor's axes in the body frame as an --axes spec ("y,x,-z",
/// "q:w,x,y,z", "rpy_deg:r,p,y"), applied after its model (io/axes.hpp).
void readMounting(const json& sec, SensorCalibration<double>& c) {
  if (!sec.is_object())
    throw CalibrationError("calibration file: field 'mounting' must be an object");
  for (const auto& [key, value] : sec.items()) {
    Mat3<double>* m = key == "gyroscope"       ? &c.gyr_mount
                      : key == "accelerometer" ? &c.acc_mount
                      : key == "magnetometer"  ? &c.mag_mount
                                               : nullptr;
    if (key == "convention") continue;
    if (!m)
      throw CalibrationError("calibration file: field 'mounting." + key +
                             "' is not a sensor (gyroscope, accelerometer, magnetometer)");
    if (!value.is_string())
      throw CalibrationError("calibration file: field 'mounting." + key +
                             "' must be a string such as \"y,x,-z\"");
    try {
      *m = io::parseAxes(value.get<std::string>(), "mounting." + key);
    } catch (const std::invalid_argument& e) {
      throw CalibrationError(std::string("calibration file: field ") + e.what());
    }
    c.has_mount = true;
  }
}
/// The "noise" section's filter parameters (calibrate noise): "parameters", numbers by name.
void readNoise(const json& sec, std::map<std::string, double>& out) {
  if (!sec.is_object() || !sec.contains("parameters") || !sec["parameters"].is_object())
    throw CalibrationError(
        "calibration file: field 'noise.parameters' must be an object of numbers");
  for (const auto& [k, v] : sec["parameters"].items()) {
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw CalibrationError("calibration file: field 'noise.parameters." + k +
                             "' must be a number");
    out[k] = v.get<double>();
  }
}
}  // namespace

std::string withMounting(const std::string& doc, const SensorCalibration<double>& c) {
  json j = parseOrNew(doc);
  json m = json::object();
  m["convention"] = kMountingConvention;
  const auto spec = [](const Mat3<double>& r) {
    const std::string name = io::axesName(r);
    if (!name.empty()) return name;
    const auto q = Quaternion<double>::fromRotationMatrix(r);
    return "q:" + io::shortestDecimal(q.w) + "," + io::shortestDecimal(q.x) + "," +
           io::shortestDecimal(q.y) + "," + io::shortestDecimal(q.z);
  };
  m["gyroscope"] = spec(c.gyr_mount);
  m["accelerometer"] = spec(c.acc_mount);
  m["magnetometer"] = spec(c.mag_mount);
  j["mounting"] = m;
  return j.dump(2) + "\n";
}

std::string withNoise(const std::string& doc, const NoiseCalibration& c) {
  json j = parseOrNew(doc);
  json n;
  n["filter"] = "qkf";
  n["model"] =
      "sigma^2(tau) = N^2 / tau + (2 ln 2 / pi) B^2 + K^2 tau / 3 (overlapping Allan variance; "
      "N white-noise density, B bias instability, K rate random walk; units of the axis)";
  n["rate_hz"] = c.rate_hz;
  n["duration_s"] = c.duration_s;
  n["samples"] = c.samples;
  json params = json::object();
  for (const auto& [k, v] : c.filter_params) params[k] = v;
  n["parameters"] = params;
  json axes = json::array();
  for (const auto& a : c.axes) {
    const char* unit = a.sensor == "gyr" ? "rad/s" : a.sensor == "acc" ? "m/s^2" : "mag unit";
    axes.push_back({{"sensor", a.sensor},
                    {"axis", std::string(1, static_cast<char>('x' + a.axis))},
                    {"unit", unit},
                    {"N", a.fit.white},
                    {"B", a.fit.instability},
                    {"K", a.fit.rate_random_walk}});
  }
  n["axes"] = axes;
  j["noise"] = n;
  return j.dump(2) + "\n";
}

std::string readTextOrEmpty(const std::string& path) {
  return io::readRegularFile(path, kMaxCalibrationFileBytes);
}

std::string withMagnetometer(const std::string& doc, const MagCalibration& c) {
  json j = parseOrNew(doc);
  Mat3<double> ang = c.model.axisAngles() * (180.0 / kPi<double>);
  j["magnetometer"] = {{"method", magMethodName(c.method)},
                       {"formula", "h_b = M raw + o; M = C^-1 diag(k)^-1, o = -M b (eqs. 6-7)"},
                       {"unit", c.field_unit},
                       {"raw_unit", "LSB"},
                       {"M", mat(c.linear.M)},
                       {"o", vec(c.linear.o)},
                       {"k", vec(c.model.k)},
                       {"k_unit", "LSB per " + c.field_unit},
                       {"C", mat(c.model.C)},
                       {"b", vec(c.model.b)},
                       {"axis_angles_deg", mat(ang)},
                       {"residual_rms_lsb", c.residual_rms_lsb},
                       {"quality", {{"coverage", c.coverage}, {"norm_spread", c.norm_spread}}}};
  if (c.hasStandardErrors()) {
    json& m = j["magnetometer"];
    m["k_std"] = vec(c.k_std);
    m["b_std"] = vec(c.b_std);
    m["axis_direction_std_deg"] = vec(c.angle_std_deg.col(0));
    m["dip_deg"] = c.dip_deg;
  }
  return j.dump(2) + "\n";
}

std::string withAccelerometer(const std::string& doc, const AccelCalibration& c) {
  json j = parseOrNew(doc);
  json s = linearSection(c.fit, "f_b [m/s^2, specific force] = M raw + o (eq. 8)", "m/s^2");
  json pos = json::array();
  for (const auto& p : c.positions)
    pos.push_back({{"position", p.name},
                   {"samples", p.samples},
                   {"raw_mean", vec(p.raw_mean)},
                   {"expected", vec(p.expected)}});
  s["positions"] = pos;
  s["quality"] = {{"norm_spread_m_s2", c.norm_spread}};
  j["accelerometer"] = s;
  return j.dump(2) + "\n";
}

std::string withGyroscope(const std::string& doc, const GyroCalibration& c) {
  json j = parseOrNew(doc);
  json s = linearSection(c.fit, "w_b [rad/s] = M raw + o (eq. 12)", "rad/s");
  s["K_eq17_deg_s"] = k4x3(c.fit_dps.K);
  s["runs"] = c.runs;
  j["gyroscope"] = s;
  return j.dump(2) + "\n";
}

CalibrationFile parseCalibrationFile(const std::string& text, const std::string& name) {
  json j;
  // A key given twice in one object is refused (JSON parsers keep one of the two silently): the
  // keys seen so far, one set per open object.
  std::vector<std::set<std::string>> keys;
  std::string duplicate;
  const json::parser_callback_t unique = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) keys.emplace_back();
    if (event == json::parse_event_t::object_end && !keys.empty()) keys.pop_back();
    if (event == json::parse_event_t::key && !keys.empty() &&
        !keys.back().insert(parsed.get<std::string>()).second && duplicate.empty())
      duplicate = parsed.get<std::string>();
    return true;
  };
  try {
    j = json::parse(text, unique);
  } catch (const json::out_of_range&) {  // a number like 1e400
    throw CalibrationError(name + ": not valid JSON: a number beyond the range of a double");
  } catch (const json::exception& e) {
    throw CalibrationError(name + ": not valid JSON: " + e.what());
  }
  if (!duplicate.empty())
    throw CalibrationError(name + ": the key '" + duplicate +
                           "' is given twice in one object (which one counts is not defined)");
  try {
    if (field(j, "", "schema") != kSchema)
      throw CalibrationError("calibration file: field 'schema' must be \"azimuth-calibration\"");
    const json& v = field(j, "", "version");
    // Compared as the exact integer it is (4294967297 must not read as 1).
    if (!v.is_number_integer() || v.get<std::int64_t>() != kVersion ||
        (v.is_number_unsigned() && v.get<std::uint64_t>() != static_cast<std::uint64_t>(kVersion)))
      throw CalibrationError("calibration file: field 'version' must be 1");
    CalibrationFile file;
    SensorCalibration<double>& c = file.sensors;
    if (j.contains("gyroscope")) {
      c.gyr = readLinear(j["gyroscope"], "gyroscope");
      c.has_gyr = true;
    }
    if (j.contains("accelerometer")) {
      c.acc = readLinear(j["accelerometer"], "accelerometer");
      c.has_acc = true;
    }
    if (j.contains("magnetometer")) {
      c.mag = readLinear(j["magnetometer"], "magnetometer");
      c.has_mag = true;
      // "uT", or an arbitrary unit: "any" ("H_e", Earth-field units, in files before it).
      const json& u = field(j["magnetometer"], "magnetometer.", "unit");
      if (!u.is_string() || (u != "uT" && u != "any" && u != "H_e"))
        throw CalibrationError(
            "calibration file: field 'magnetometer.unit' must be \"uT\" or \"any\"");
      c.mag_unit_any = u != "uT";
    }
    if (j.contains("mounting")) readMounting(j["mounting"], c);
    if (j.contains("noise")) readNoise(j["noise"], file.noise);
    if (!c.has_gyr && !c.has_acc && !c.has_mag && !c.has_mount && !j.contains("noise"))
      throw CalibrationError(
          "calibration file: no 'gyroscope', 'accelerometer', 'magnetometer', 'mounting' or "
          "'noise' section");
    return file;
  } catch (const CalibrationError& e) {
    std::string msg = e.what();
    const std::string prefix = "calibration file";
    if (msg.rfind(prefix, 0) == 0) msg = name + msg.substr(prefix.size());
    throw CalibrationError(msg);
  } catch (const json::exception& e) {
    throw CalibrationError(name + ": " + e.what());
  }
}

CalibrationFile loadCalibrationFile(const std::string& path) {
  const std::string text = readTextOrEmpty(path);
  if (text.empty()) throw CalibrationError(path + ": cannot read the calibration file");
  return parseCalibrationFile(text, path);
}

SensorCalibration<double> parseCalibration(const std::string& text, const std::string& name) {
  return parseCalibrationFile(text, name).sensors;
}

SensorCalibration<double> loadCalibration(const std::string& path) {
  return loadCalibrationFile(path).sensors;
}

}  // namespace azimuth::calib

namespace azimuth::calib {

ExportFormat exportFormatFromName(const std::string& name) {
  if (name == "c-header") return ExportFormat::kCHeader;
  if (name == "matlab") return ExportFormat::kMatlab;
  if (name == "json") return ExportFormat::kJson;
  throw std::invalid_argument("calibrate export: --format is c-header, matlab or json, not '" +
                              name + "'");
}

namespace {
struct ExportedSensor {
  const char* key;   ///< gyr, acc, mag
  const char* name;  ///< of the calibration file's section
  const char* unit;  ///< of the output
  bool present;
  const LinearSensorModel<double>* model;
};

std::vector<ExportedSensor> exportedSensors(const SensorCalibration<double>& c) {
  return {{"gyr", "gyroscope", "rad/s", c.has_gyr, &c.gyr},
          {"acc", "accelerometer", "m/s^2", c.has_acc, &c.acc},
          {"mag", "magnetometer",
           c.mag_unit_any ? "unit-free (|h| = 1 in Earth-field units)" : "uT", c.has_mag, &c.mag}};
}

std::string exportCHeader(const SensorCalibration<double>& c, const std::string& source,
                          const std::map<std::string, double>& noise) {
  std::string s = "/* Generated by `azimuth calibrate export " + source +
                  " --format c-header`.\n"
                  " * The calibration as az_calibration_apply() applies it "
                  "(include/azimuth/azimuth.h): for each\n"
                  " * sensor present, out = M raw + o, column vectors, M row-major. Outputs:\n";
  for (const auto& e : exportedSensors(c))
    if (e.present) s += std::string(" *   ") + e.key + ": " + e.unit + "\n";
  s += " * Use: az_calibration cal = AZ_CALIBRATION_INIT; */\n"
       "#ifndef AZIMUTH_CALIBRATION_H\n#define AZIMUTH_CALIBRATION_H\n\n"
       "#include \"azimuth/azimuth.h\"\n\n#define AZ_CALIBRATION_INIT \\\n  { ";
  std::string flags, models;
  for (const auto& e : exportedSensors(c)) {
    flags += std::string(e.present ? "true" : "false") + ", ";
    const LinearSensorModel<double> m = e.present ? *e.model : LinearSensorModel<double>();
    models += std::string(models.empty() ? "" : ", \\\n    ") + "/* " + e.key + " */ {{";
    for (int i = 0; i < 9; ++i)
      models += std::string(i ? ", " : "") + "(az_real)" + io::shortestDecimal(m.M(i / 3, i % 3));
    models += "}, {";
    for (int i = 0; i < 3; ++i)
      models += std::string(i ? ", " : "") + "(az_real)" + io::shortestDecimal(m.o(i));
    models += "}}";
  }
  s += flags + "\\\n    " + models + " }\n\n";
  if (!noise.empty()) {
    s += "/* The sensor's measured noise (azimuth calibrate noise) as the default filter's\n"
         " * parameters: call on the parameters before az_qkf_init() to use them. Returns the\n"
         " * first error (AZ_OK: all set). */\n"
         "static inline az_error az_calibration_noise_params(az_qkf_params* p) {\n"
         "  az_error e = AZ_OK;\n";
    for (const auto& [k, v] : noise)
      s += "  if (e == AZ_OK) e = az_qkf_param_set(p, \"" + k + "\", " + io::shortestDecimal(v) +
           ");\n";
    s += "  return e;\n}\n\n";
  }
  s += "#endif /* AZIMUTH_CALIBRATION_H */\n";
  return s;
}

std::string matlabMatrix(const Mat3<double>& m) {
  std::string s = "[";
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      s += io::shortestDecimal(m(i, j)) + (j < 2 ? ", " : i < 2 ? "; " : "]");
  return s;
}
std::string matlabColumn(const Vec3<double>& v) {
  return "[" + io::shortestDecimal(v(0)) + "; " + io::shortestDecimal(v(1)) + "; " +
         io::shortestDecimal(v(2)) + "]";
}

std::string exportMatlab(const SensorCalibration<double>& c, const std::string& source) {
  std::string s =
      "% Generated by `azimuth calibrate export " + source +
      " --format matlab` (MATLAB or Octave).\n"
      "% Column vectors: out = M_x * raw + o_x, or the same as out = M_x * (raw - h_x)\n"
      "% with h_x = -M_x \\ o_x: x-io Fusion's convention (FusionCalibrationInertial with\n"
      "% misalignment M_x, sensitivity ones(3,1), offset h_x; FusionCalibrationMagnetic with\n"
      "% softIronMatrix M_x, hardIronOffset h_x). Fusion wants the gyro in deg/s and the\n"
      "% accelerometer in g: scale M_gyr and o_gyr by 180/pi, M_acc and o_acc by 1/9.80665.\n";
  for (const auto& e : exportedSensors(c)) {
    if (!e.present) continue;
    const Vec3<double> h = -e.model->M.inverse() * e.model->o;
    s += std::string("% ") + e.name + " (output " + e.unit + ")\n";
    s += std::string("M_") + e.key + " = " + matlabMatrix(e.model->M) + ";\n";
    s += std::string("o_") + e.key + " = " + matlabColumn(e.model->o) + ";\n";
    s += std::string("h_") + e.key + " = " + matlabColumn(h) + ";\n";
  }
  return s;
}

std::string exportJson(const SensorCalibration<double>& c, const std::string& source) {
  json j;
  j["source"] = source;
  j["model"] = "out = M raw + o = M (raw - h), column vectors, M as rows";
  for (const auto& e : exportedSensors(c)) {
    if (!e.present) continue;
    const Vec3<double> h = -e.model->M.inverse() * e.model->o;
    j[e.name] = {{"unit", e.unit}, {"M", mat(e.model->M)}, {"o", vec(e.model->o)}, {"h", vec(h)}};
  }
  return j.dump(2) + "\n";
}
}  // namespace

std::string exportCalibration(const SensorCalibration<double>& cal, ExportFormat format,
                              const std::string& source,
                              const std::map<std::string, double>& noise) {
  // A mounting is folded into the models, exactly: R (M raw + o) = (R M) raw + R o; a sensor with
  // a mounting and no model gets the model M = R, o = 0.
  SensorCalibration<double> c = cal;
  if (c.has_mount) {
    const auto fold = [](bool& has, LinearSensorModel<double>& m, const Mat3<double>& r) {
      if (r.isIdentity(0)) return;
      if (!has) m = LinearSensorModel<double>();
      m.M = r * m.M;
      m.o = r * m.o;
      has = true;
    };
    fold(c.has_gyr, c.gyr, c.gyr_mount);
    fold(c.has_acc, c.acc, c.acc_mount);
    fold(c.has_mag, c.mag, c.mag_mount);
    c.has_mount = false;
  }
  switch (format) {
    case ExportFormat::kCHeader:
      return exportCHeader(c, source, noise);
    case ExportFormat::kMatlab: {
      std::string m = exportMatlab(c, source);
      if (!noise.empty()) m += "% the sensor's measured noise as the default filter's parameters\n";
      for (const auto& [k, v] : noise) m += "noise_" + k + " = " + io::shortestDecimal(v) + ";\n";
      return m;
    }
    case ExportFormat::kJson: {
      json j = json::parse(exportJson(c, source));
      if (!noise.empty()) j["noise_parameters"] = noise;
      return j.dump(2) + "\n";
    }
  }
  return {};
}

}  // namespace azimuth::calib
