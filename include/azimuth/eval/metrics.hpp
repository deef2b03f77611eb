// Orientation error metrics, the BROAD recipe (Laidig et al. 2021): the error quaternion
// q_err = q_est * q_ref^-1 in the earth frame (both normalised, same earth frame, z vertical):
//   total       = 2 acos(min(1, |w|))
//   heading     = 2 atan(|z / w|)              (rotation about the vertical)
//   inclination = 2 acos(min(1, sqrt(w^2 + z^2)))
// q and -q give the same errors. Angles in rad.
#pragma once

#include <cstddef>
#include <limits>

#include "azimuth/core/math/quaternion.hpp"

namespace azimuth::eval {

struct OrientationError {
  double total = 0, heading = 0, inclination = 0;  ///< [rad]
};

OrientationError orientationError(const Quaternion<double>& q_est, const Quaternion<double>& q_ref);

/// RMSE and maximum of a stream of errors.
class ErrorStats {
 public:
  void add(const OrientationError& e);
  std::size_t count() const { return n_; }
  OrientationError rmse() const;
  OrientationError max() const { return max_; }

 private:
  std::size_t n_ = 0;
  OrientationError sum_sq_, max_;
};

}  // namespace azimuth::eval
