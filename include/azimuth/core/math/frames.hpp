// Navigation frames. The filters work in NED (x north, y east, z down: the paper's l-frame
// with its heading). ENU (x east, y north, z up) is available at the boundaries:
// q_enu_b = q(ENU <- NED) * q_ned_b; the body frame is unchanged.
#pragma once

#include "azimuth/core/math/quaternion.hpp"

namespace azimuth {

enum class NavFrame : std::uint8_t { kNed, kEnu };

/// q(ENU <- NED): swaps x and y and negates z; a rotation by pi about (1, 1, 0)/sqrt(2).
template <typename T>
Quaternion<T> enuFromNed() {
  const T h = T(0.70710678118654752440L);
  return Quaternion<T>(T(0), h, h, T(0));
}

/// Converts q_nb from NED to the requested frame.
template <typename T>
Quaternion<T> nedToFrame(const Quaternion<T>& q_ned_b, NavFrame frame) {
  return frame == NavFrame::kEnu ? enuFromNed<T>() * q_ned_b : q_ned_b;
}

/// Converts q_nb given in `frame` to NED (the map is its own inverse).
template <typename T>
Quaternion<T> frameToNed(const Quaternion<T>& q_frame_b, NavFrame frame) {
  return frame == NavFrame::kEnu ? enuFromNed<T>().conjugate() * q_frame_b : q_frame_b;
}

}  // namespace azimuth
