// Second-order Butterworth low-pass for 3-vectors (heap-free), discretised by the bilinear
// transform with pre-warping; transposed direct form II. The cut-off is set by a time constant,
// f_c = sqrt(2) / (2 pi tau); beyond it the response falls at -40 dB per decade (a first-order
// filter: -20), which is what suppresses back-and-forth linear accelerations.
#pragma once

#include "azimuth/core/math/fmath.hpp"
#include "azimuth/core/math/quaternion.hpp"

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

/// The coefficients of Butterworth2 kept apart from its state, so that a filter computes them once
/// per sample period (setup) and every sample only reads them.
template <typename T>
struct Butterworth2Coefficients {
  T b0 = T(1), b1 = T(0), b2 = T(0), a1 = T(0), a2 = T(0);
  /// Time constant tau [s] (cut-off sqrt(2) / (2 pi tau)) at period dt [s].
  static Butterworth2Coefficients make(T tau, T dt) {
    Butterworth2Coefficients c;
    const T fc = std::sqrt(T(2)) / (T(2) * kPi<T> * tau);
    const T k = fmath::tan(kPi<T> * std::min(fc * dt, T(0.49)));
    const T norm = T(1) / (T(1) + std::sqrt(T(2)) * k + k * k);
    c.b0 = k * k * norm;
    c.b1 = T(2) * c.b0;
    c.b2 = c.b0;
    c.a1 = T(2) * (k * k - T(1)) * norm;
    c.a2 = (T(1) - std::sqrt(T(2)) * k + k * k) * norm;
    return c;
  }
};

/// The state of a Butterworth2 for 3-vectors (transposed direct form II).
template <typename T>
struct Butterworth2State {
  Vec3<T> s1 = Vec3<T>::Zero(), s2 = Vec3<T>::Zero(), y = Vec3<T>::Zero();

  /// Steady state at x (output x) for the coefficients c. After a change of the coefficients,
  /// reset(c_new, y) restarts from the current output.
  void reset(const Butterworth2Coefficients<T>& c, const Vec3<T>& x) {
    y = x;
    s2 = (c.b2 - c.a2) * x;
    s1 = (c.b1 - c.a1) * x + s2;
  }
  const Vec3<T>& filter(const Butterworth2Coefficients<T>& c, const Vec3<T>& x) {
    y = c.b0 * x + s1;
    s1 = c.b1 * x - c.a1 * y + s2;
    s2 = c.b2 * x - c.a2 * y;
    return y;
  }
  /// Turns the memory by the small rotation vector d [rad]: v <- v + d x v (the states are linear
  /// in the input, so the filter then holds the rotated inputs).
  void rotateSmall(const Vec3<T>& d) {
    s1 += d.cross(s1);
    s2 += d.cross(s2);
    y += d.cross(y);
  }
};

}  // namespace azimuth
