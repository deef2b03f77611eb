// Second-order Butterworth low-pass for 3-vectors (heap-free), discretised by the bilinear
// transform with pre-warping; transposed direct form II. The cut-off is set by a time constant,
// f_c = sqrt(2) / (2 pi tau); beyond it the response falls at -40 dB per decade (a first-order
// filter: -20), which is what suppresses back-and-forth linear accelerations.
#pragma once

#include "azimuth/core/quaternion.hpp"

namespace azimuth {

template <typename T>
class Butterworth2 {
 public:
  /// Sets the coefficients for time constant tau [s] and sample period dt [s].
  void configure(T tau, T dt) {
    if (tau == tau_ && dt == dt_) return;
    tau_ = tau;
    dt_ = dt;
    const T fc = std::sqrt(T(2)) / (T(2) * kPi<T> * tau);
    const T k = std::tan(kPi<T> * std::min(fc * dt, T(0.49)));
    const T norm = T(1) / (T(1) + std::sqrt(T(2)) * k + k * k);
    b0_ = k * k * norm;
    b1_ = T(2) * b0_;
    b2_ = b0_;
    a1_ = T(2) * (k * k - T(1)) * norm;
    a2_ = (T(1) - std::sqrt(T(2)) * k + k * k) * norm;
  }
  /// Starts in steady state at x (output = x), with the coefficients in force at the next
  /// filter() call (they may be configured after the reset, once dt is known).
  void reset(const Vec3<T>& x) {
    y_ = x;
    pending_reset_ = true;
  }
  const Vec3<T>& filter(const Vec3<T>& x) {
    if (pending_reset_) {
      s2_ = (b2_ - a2_) * y_;
      s1_ = (b1_ - a1_) * y_ + s2_;
      pending_reset_ = false;
    }
    y_ = b0_ * x + s1_;
    s1_ = b1_ * x - a1_ * y_ + s2_;
    s2_ = b2_ * x - a2_ * y_;
    return y_;
  }
  /// Rotates the filter's state (input, output and internal states alike), e.g. when the frame
  /// the vectors are expressed in is corrected.
  void rotate(const Quaternion<T>& q) {
    if (pending_reset_) {
      y_ = q.rotate(y_);
      return;
    }
    s1_ = q.rotate(s1_);
    s2_ = q.rotate(s2_);
    y_ = q.rotate(y_);
  }
  const Vec3<T>& output() const { return y_; }

 private:
  bool pending_reset_ = false;
  T tau_ = T(-1), dt_ = T(-1);
  T b0_ = T(1), b1_ = T(0), b2_ = T(0), a1_ = T(0), a2_ = T(0);
  Vec3<T> s1_ = Vec3<T>::Zero(), s2_ = Vec3<T>::Zero(), y_ = Vec3<T>::Zero();
};

}  // namespace azimuth
