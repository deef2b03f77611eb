#include "azimuth/eval/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace azimuth::eval {

OrientationError orientationError(const Quaternion<double>& q_est,
                                  const Quaternion<double>& q_ref) {
  const Quaternion<double> e = q_est.normalized() * q_ref.normalized().conjugate();
  OrientationError out;
  out.total = 2.0 * std::acos(std::min(1.0, std::fabs(e.w)));
  out.heading = e.w == 0.0 && e.z == 0.0 ? 0.0 : 2.0 * std::atan(std::fabs(e.z / e.w));
  out.inclination = 2.0 * std::acos(std::min(1.0, std::sqrt(e.w * e.w + e.z * e.z)));
  return out;
}

void ErrorStats::add(const OrientationError& e) {
  ++n_;
  sum_sq_.total += e.total * e.total;
  sum_sq_.heading += e.heading * e.heading;
  sum_sq_.inclination += e.inclination * e.inclination;
  max_.total = std::max(max_.total, e.total);
  max_.heading = std::max(max_.heading, e.heading);
  max_.inclination = std::max(max_.inclination, e.inclination);
}

OrientationError ErrorStats::rmse() const {
  if (n_ == 0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan, nan};
  }
  const double n = static_cast<double>(n_);
  return {std::sqrt(sum_sq_.total / n), std::sqrt(sum_sq_.heading / n),
          std::sqrt(sum_sq_.inclination / n)};
}

}  // namespace azimuth::eval
