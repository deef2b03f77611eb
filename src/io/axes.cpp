#include "azimuth/io/axes.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "azimuth/core/math/quaternion.hpp"
#include "azimuth/io/csv.hpp"

namespace azimuth::io {

namespace {

std::vector<std::string> splitComma(const std::string& s) {
  std::vector<std::string> out(1);
  for (char c : s) {
    if (c == ',')
      out.emplace_back();
    else if (c != ' ')
      out.back() += c;
  }
  return out;
}

double number(const std::string& text, const std::string& option, const std::string& spec) {
  char* end = nullptr;
  const double v = text.empty() ? std::nan("") : std::strtod(text.c_str(), &end);
  if (!std::isfinite(v) || *end != '\0')
    throw std::invalid_argument(option + ": '" + text + "' in '" + spec + "' is not a number");
  return v;
}

Mat3<double> parsePermutation(const std::string& spec, const std::string& option,
                              const std::vector<std::string>& parts) {
  const std::string form =
      " (three of x, y, z with signs, e.g. y,x,-z: body x = sensor y, "
      "body y = sensor x, body z = -sensor z; or q:w,x,y,z or "
      "rpy_deg:roll,pitch,yaw)";
  if (parts.size() != 3)
    throw std::invalid_argument(option + ": '" + spec + "' is not an axis order" + form);
  Mat3<double> r = Mat3<double>::Zero();
  bool used[3] = {false, false, false};
  for (int i = 0; i < 3; ++i) {
    std::string a = parts[static_cast<std::size_t>(i)];
    double sign = 1;
    if (!a.empty() && (a[0] == '-' || a[0] == '+')) {
      sign = a[0] == '-' ? -1 : 1;
      a.erase(0, 1);
    }
    if (a.size() != 1 || (a[0] | 0x20) < 'x' || (a[0] | 0x20) > 'z')
      throw std::invalid_argument(option + ": '" + parts[static_cast<std::size_t>(i)] + "' in '" +
                                  spec + "' is not an axis" + form);
    const int j = (a[0] | 0x20) - 'x';
    if (used[j])
      throw std::invalid_argument(option + ": '" + spec + "' names axis " + a + " twice" + form);
    used[j] = true;
    r(i, j) = sign;
  }
  if (r.determinant() < 0) {
    Mat3<double> fixed = r;
    fixed.row(2) *= -1;
    throw std::invalid_argument(option + ": '" + spec +
                                "' is a mirror image (left-handed axes), not a mounting a "
                                "right-handed sensor can have: one sign is wrong (" +
                                axesName(fixed) + "?)");
  }
  return r;
}

}  // namespace

Mat3<double> parseAxes(const std::string& spec, const std::string& option) {
  if (spec.rfind("q:", 0) == 0) {
    const auto p = splitComma(spec.substr(2));
    if (p.size() != 4)
      throw std::invalid_argument(option + ": '" + spec + "' needs four numbers, q:w,x,y,z");
    Vec4<double> v;
    for (int i = 0; i < 4; ++i) v(i) = number(p[static_cast<std::size_t>(i)], option, spec);
    if (std::abs(v.norm() - 1) > 1e-3)
      throw std::invalid_argument(option + ": '" + spec +
                                  "' is not a unit quaternion (|q| = " + shortestDecimal(v.norm()) +
                                  "): give q_bs, scalar first, normalised");
    return Quaternion<double>::fromWxyz(v / v.norm()).toRotationMatrix();
  }
  if (spec.rfind("rpy_deg:", 0) == 0) {
    const auto p = splitComma(spec.substr(8));
    if (p.size() != 3)
      throw std::invalid_argument(option + ": '" + spec +
                                  "' needs three angles, rpy_deg:roll,pitch,yaw [deg]");
    const double d = 3.14159265358979323846 / 180;
    const double roll = number(p[0], option, spec) * d, pitch = number(p[1], option, spec) * d,
                 yaw = number(p[2], option, spec) * d;
    return Mat3<double>(Eigen::AngleAxisd(yaw, Vec3<double>::UnitZ()) *
                        Eigen::AngleAxisd(pitch, Vec3<double>::UnitY()) *
                        Eigen::AngleAxisd(roll, Vec3<double>::UnitX()));
  }
  return parsePermutation(spec, option, splitComma(spec));
}

std::string axesName(const Mat3<double>& r) {
  std::string out;
  for (int i = 0; i < 3; ++i) {
    int found = -1;
    for (int j = 0; j < 3; ++j) {
      const double a = std::abs(r(i, j));
      if (std::abs(a - 1) < 1e-9) {
        if (found >= 0) return "";
        found = j;
      } else if (a > 1e-9) {
        return "";
      }
    }
    if (found < 0) return "";
    if (i > 0) out += ',';
    if (r(i, found) < 0) out += '-';
    out += static_cast<char>('x' + found);
  }
  return out;
}

std::string describeAxes(const Mat3<double>& r) {
  std::string name = axesName(r);
  if (!name.empty()) return name;
  const auto q = Quaternion<double>::fromRotationMatrix(r);
  char b[128];
  std::snprintf(b, sizeof(b), "q:%.6f,%.6f,%.6f,%.6f", q.w, q.x, q.y, q.z);
  return b;
}

void setMounting(SensorCalibration<double>& cal, const std::string& axes, const std::string& gyr,
                 const std::string& acc, const std::string& mag,
                 const std::array<const char*, 4>& names) {
  const Mat3<double> whole = axes.empty() ? Mat3<double>::Identity() : parseAxes(axes, names[0]);
  const auto one = [&](const std::string& spec, const char* name) {
    return spec.empty() ? whole : Mat3<double>(whole * parseAxes(spec, name));
  };
  cal.gyr_mount = one(gyr, names[1]);
  cal.acc_mount = one(acc, names[2]);
  cal.mag_mount = one(mag, names[3]);
  cal.has_mount = true;
}

const std::vector<Mat3<double>>& rightHandedPermutations() {
  static const std::vector<Mat3<double>> all = [] {
    std::vector<Mat3<double>> v;
    const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (const auto& p : perms)
      for (int signs = 0; signs < 8; ++signs) {
        Mat3<double> r = Mat3<double>::Zero();
        for (int i = 0; i < 3; ++i) r(i, p[i]) = (signs >> i) & 1 ? -1 : 1;
        if (r.determinant() > 0) v.push_back(r);
      }
    return v;
  }();
  return all;
}

}  // namespace azimuth::io
