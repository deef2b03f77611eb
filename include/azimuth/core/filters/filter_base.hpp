// Pieces every orientation filter of the core shares: the interface they all follow, sample
// validity checks, gyro integration with covariance propagation, and the Jacobian of the
// inverse rotation used by the vector-measurement filters (EKF, Madgwick).
//
// The filter interface (static, heap-free; checked by isOrientationFilter below):
//   using Scalar, Params, State;        explicit F(const Params& = Params());
//   std::uint32_t update(gyr_b [rad/s], acc_b [m/s^2], mag_b [uT], dt [s]);  // StatusFlag bits
//   const Quaternion<Scalar>& quaternion() const;  // q_nb, NED
//   EulerZYX<Scalar> euler() const;  Scalar heading() const;  // [rad]
//   const State& state() const;  void setState(const State&);  void reset();
//   const Params& params() const;  void setParams(const Params&);
//   diagnostics().flags: the bits of the last update.
#pragma once

#include <type_traits>

#include "azimuth/core/limits.hpp"
#include "azimuth/core/models/attitude.hpp"
#include "azimuth/core/params.hpp"
#include "azimuth/core/status.hpp"

namespace azimuth {

enum class Propagation : std::uint8_t {
  kExponential,  ///< q_k = q_{k-1} * Exp(w dt) (rotation vector w dt): exact at a constant rate
  kFirstOrder,   ///< eq. 24 as printed: q_k = (I + Omega[w] dt) q_{k-1}
};

/// The parameters the two vector-measurement filters share (the paper's q-KF and the EKF it is
/// compared with): the sensors' noise per sample, the declination and the prediction of eqs.
/// 18-24. AZ_VECTOR_FILTER_PARAMS(P) gives their table entries.
template <typename T>
struct VectorFilterParams {
  /// sigma_g of eq. 26 [rad/s]: standard deviation of the gyro's white noise per sample.
  T gyr_noise = T(0.0019);
  /// Standard deviation of the accelerometer noise per sample and axis [m/s^2].
  T acc_noise = T(0.05);
  /// Standard deviation of the magnetometer noise per sample and axis, in the unit of the
  /// magnetometer input [uT].
  T mag_noise = T(0.7);
  /// Magnetic declination [rad], east positive. 0: the navigation x axis is magnetic north.
  T declination = T(0);
  Propagation propagation = Propagation::kExponential;
};

/// The state of the filters that hold a unit quaternion and nothing of its uncertainty
/// (complementary, Madgwick, Mahony): the attitude, whether it is initialised, and whether a
/// magnetometer has given it its heading.
template <typename T>
struct AttitudeOnlyState {
  Quaternion<T> q_nb = Quaternion<T>::identity();
  bool initialised = false;
  bool heading_known = false;  ///< a magnetometer sample was fused (or initialised the heading)
};

/// Compile-time check that F follows the filter interface.
template <typename F, typename = void>
struct isOrientationFilter : std::false_type {};
template <typename F>
struct isOrientationFilter<
    F, std::void_t<
           typename F::Params, typename F::State, typename F::Scalar,
           decltype(std::declval<F&>().update(std::declval<const Vec3<typename F::Scalar>&>(),
                                              std::declval<const Vec3<typename F::Scalar>&>(),
                                              std::declval<const Vec3<typename F::Scalar>&>(),
                                              std::declval<typename F::Scalar>())),
           decltype(std::declval<const F&>().quaternion()),
           decltype(std::declval<const F&>().euler()), decltype(std::declval<const F&>().heading()),
           decltype(std::declval<F&>().setState(std::declval<const typename F::State&>())),
           decltype(std::declval<const F&>().state()), decltype(std::declval<F&>().reset()),
           decltype(std::declval<const F&>().diagnostics().flags)>> : std::true_type {};

/// Which parts of a sample are usable.
template <typename T>
struct SampleUse {
  bool gyr = false, acc = false, mag = false;
  std::uint32_t flags = 0;  ///< kStatus{Gyr,Acc,Mag}Missing, AccUnusable, Implausible, BadDt
};

/// Validity of one sample: NaN components mark a missing sensor; readings beyond the physically
/// possible (PlausibleLimits) are refused as implausible; dt = 0 means "no prediction" (the first
/// sample), any other dt outside [DtLimits::kMin, DtLimits::kMax] or not finite is flagged.
template <typename T>
SampleUse<T> checkSample(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b, T dt) {
  SampleUse<T> u;
  u.gyr = gyr_b.allFinite();
  if (u.gyr &&
      !(gyr_b.squaredNorm() <= PlausibleLimits<T>::kMaxGyr * PlausibleLimits<T>::kMaxGyr)) {
    u.gyr = false;
    u.flags |= kStatusImplausible;
  }
  if (!u.gyr) u.flags |= kStatusGyrMissing;
  u.acc = acc_b.allFinite();
  if (u.acc &&
      !(acc_b.squaredNorm() <= PlausibleLimits<T>::kMaxAcc * PlausibleLimits<T>::kMaxAcc)) {
    u.acc = false;
    u.flags |= kStatusImplausible;
  }
  if (!u.acc) u.flags |= kStatusAccMissing;
  if (u.acc && !(acc_b.norm() > T(1e-3))) {
    u.acc = false;
    u.flags |= kStatusAccUnusable;
  }
  // |m|^2 must be finite too: a finite field of 1e200 overflows it.
  const T m2 = mag_b.squaredNorm();
  u.mag = mag_b.allFinite() && m2 > T(0) && std::isfinite(m2);
  if (!mag_b.allFinite()) u.flags |= kStatusMagMissing;
  if (mag_b.allFinite() && !std::isfinite(m2)) u.flags |= kStatusMagMissing | kStatusImplausible;
  if (!std::isfinite(dt) || dt < T(0) || dt > DtLimits<T>::kMax ||
      (dt > T(0) && dt < DtLimits<T>::kMin))
    u.flags |= kStatusBadDt;
  return u;
}

/// Quaternion kinematics over dt (eqs. 18-24): returns A with q_k = A q_{k-1}.
template <typename T>
Mat4<T> transitionMatrix(const Vec3<T>& w_b, T dt, Propagation p) {
  if (p == Propagation::kExponential) return rightMatrix(Quaternion<T>::exp(w_b * dt));
  const Quaternion<T> w_quat(T(0), w_b.x(), w_b.y(), w_b.z());
  return Mat4<T>::Identity() + (T(0.5) * dt) * rightMatrix(w_quat);  // eq. 24, Omega of eq. 19
}

/// Kalman prediction of q and P with the gyro (eqs. 18-26): P = A P A^T + Q,
/// Q = (dt/2)^2 Xi(q) sigma_g^2 Xi(q)^T. q is normalised, P projected on the tangent space.
template <typename T>
void predictQuaternion(Quaternion<T>& q, Mat4<T>& P, const Vec3<T>& w_b, T dt, T sigma_g,
                       Propagation p) {
  const Mat4<T> A = transitionMatrix(w_b, dt, p);
  const Eigen::Matrix<T, 4, 3> xi = xiMatrix(q);  // eq. 25
  const T g = T(0.5) * dt * sigma_g;
  q = Quaternion<T>::fromWxyz(A * q.wxyz());
  P = A * P * A.transpose() + (g * g) * xi * xi.transpose();  // eq. 26
}

/// Normalises q and projects P onto the tangent space of the unit sphere at q.
template <typename T>
void normaliseAndProject(Quaternion<T>& q, Mat4<T>& P) {
  q = q.normalized();
  const Vec4<T> v = q.wxyz();
  const Mat4<T> pi = Mat4<T>::Identity() - v * v.transpose();
  const Mat4<T> p = pi * P * pi;
  P = T(0.5) * (p + p.transpose());
}

/// d (R(q)^T v) / d (w, x, y, z), 3x4, for the homogeneous quadratic form of R (any q).
template <typename T>
Eigen::Matrix<T, 3, 4> rotateInverseJacobian(const Quaternion<T>& q, const Vec3<T>& v) {
  const T w = q.w, x = q.x, y = q.y, z = q.z, a = v.x(), b = v.y(), c = v.z();
  Eigen::Matrix<T, 3, 4> j;
  j << w * a + z * b - y * c, x * a + y * b + z * c, -y * a + x * b - w * c, -z * a + w * b + x * c,
      -z * a + w * b + x * c, y * a - x * b + w * c, x * a + y * b + z * c, -w * a - z * b + y * c,
      y * a - x * b + w * c, z * a - w * b - x * c, w * a + z * b - y * c, x * a + y * b + z * c;
  return T(2) * j;
}

/// R(q)^T v for any (not necessarily unit) q, the quadratic form the Jacobian above belongs to.
template <typename T>
Vec3<T> rotateInverseQuadratic(const Quaternion<T>& q, const Vec3<T>& v) {
  return q.toRotationMatrix().transpose() * v;
}

/// Initial attitude from one sample: acc + mag (heading known) or acc alone (heading 0).
/// Returns false when the accelerometer sample is unusable.
template <typename T>
bool initialAttitude(const Vec3<T>& acc_b, const Vec3<T>& mag_b, bool use_mag, T declination,
                     T min_horizontal_ratio, Quaternion<T>& q, bool& heading_known) {
  if (!acc_b.allFinite() || !(acc_b.norm() > T(1e-3))) return false;
  heading_known = use_mag && mag_b.allFinite() &&
                  attitudeFromAccMag(acc_b, mag_b, declination, q, min_horizontal_ratio);
  if (!heading_known) {
    const Tilt<T> t = tiltFromAccel(acc_b);
    q = quatFromEuler(T(0), t.pitch, t.roll);
  }
  return true;
}

/// CRTP base of every filter: holds Params, State and Diagnostics and gives the accessors of
/// the interface; Derived supplies update() and quaternion().
template <typename Derived, typename T, typename P, typename S, typename D>
class FilterBase {
 public:
  using Scalar = T;
  using Params = P;
  using State = S;
  using Diagnostics = D;

  /// The defaults, constructed in place (valid: a test checks every filter's).
  FilterBase() = default;
  /// Parameters out of their ranges (validateParams) are refused: see setParams().
  explicit FilterBase(const Params& p) { setParams(p); }

  EulerZYX<T> euler() const { return eulerFromQuat(self().quaternion()); }
  /// Heading [rad] in [0, 2 pi), clockwise from (true, if a declination is set) north.
  T heading() const { return wrapTwoPi(euler().yaw); }
  const State& state() const { return state_; }
  void setState(const State& s) { state_ = s; }
  void reset() {
    state_ = State();
    diag_ = Diagnostics();
  }
  const Params& params() const { return params_; }
  /// Takes p when every parameter is within its range; otherwise keeps the parameters it had
  /// (at construction, the defaults) and every update reports kStatusParamsRefused until valid
  /// ones are set. No exceptions: the check (which parameter, why) is returned and kept.
  /// The check links the parameter table (about 4.5 kB of flash on a Cortex-M4F, with
  /// AZIMUTH_NO_PARAM_TEXT); AZIMUTH_NO_PARAM_CHECK compiles it out, for firmware that sets only
  /// values it has checked itself. The default constructor checks nothing (the defaults are valid).
  ParamCheck setParams(const Params& p) {
#ifndef AZIMUTH_NO_PARAM_CHECK
    param_check_ = validateParams(p);
#endif
    if (param_check_.ok()) params_ = p;
    return param_check_;
  }
  /// The check of the last parameters given (ok() when they are the ones in use).
  const ParamCheck& paramCheck() const {
    return param_check_;
  }
  const Diagnostics& diagnostics() const {
    return diag_;
  }

 protected:
  /// Stores and returns the flags of this update.
  std::uint32_t finish(std::uint32_t flags) {
    if (!param_check_.ok()) flags |= kStatusParamsRefused;
    diag_.flags = flags;
    return flags;
  }

  Params params_;
  ParamCheck param_check_;
  State state_;
  Diagnostics diag_;

 private:
  const Derived& self() const {
    return static_cast<const Derived&>(*this);
  }
};

/// The base of a filter class Name<T> whose types are NameParams<T>, NameState<T> and
/// NameDiagnostics<T>, and the preamble that opens its body: the base's members, the public type
/// names and the constructor from Params. Every filter of the core is declared with the two:
///   template <typename T> class Ekf : public AZIMUTH_FILTER_BASE(Ekf) {
///   AZIMUTH_FILTER_PREAMBLE(Ekf) ...
#define AZIMUTH_FILTER_BASE(Name) \
  ::azimuth::FilterBase<Name<T>, T, Name##Params<T>, Name##State<T>, Name##Diagnostics<T>>
#define AZIMUTH_FILTER_PREAMBLE(Name)         \
  using Base = AZIMUTH_FILTER_BASE(Name);     \
  using Base::diag_;                          \
  using Base::params_;                        \
  using Base::state_;                         \
                                              \
 public:                                      \
  using typename Base::Params;                \
  using typename Base::State;                 \
  Name() = default;                           \
  explicit Name(const Params& p) : Base(p) {} \
                                              \
 private:

/// Start of an update of the filters whose field reference lies in the magnetic north-down plane
/// (Madgwick, Mahony): the first usable sample initialises the attitude, expressed relative to
/// magnetic north. Checks the sample (use, flags). Returns true when the update ends here
/// (initialised now, not possible yet, or a bad dt), with `flags` completed.
/// State::heading_known says whether a field gave the heading.
template <typename T, typename State>
bool magneticStartUp(State& state, const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b,
                     T dt, T declination, SampleUse<T>& use, std::uint32_t& flags) {
  use = checkSample(gyr_b, acc_b, mag_b, dt);
  flags = use.flags;
  if (!state.initialised) {
    bool heading_known = false;
    if (!initialAttitude(acc_b, mag_b, use.mag, declination, kMinHorizontalFieldRatio<T>,
                         state.q_nb, heading_known)) {
      flags |= kStatusNotInitialised;
      return true;
    }
    state.q_nb = Quaternion<T>::exp(Vec3<T>(T(0), T(0), -declination)) * state.q_nb;
    state.initialised = true;
    state.heading_known = heading_known;
    flags |= kStatusInitialised | (heading_known ? 0u : std::uint32_t{kStatusHeadingUnknown});
    return true;
  }
  if (!(flags & kStatusBadDt)) return false;
  if (!state.heading_known) flags |= kStatusHeadingUnknown;
  return true;
}

}  // namespace azimuth
