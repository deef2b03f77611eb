// Adaptive q-KF: the paper's quaternion Kalman filter extended with a gyro-bias state, rest
// detection, acceleration-disturbance handling and magnetic-disturbance handling (the adaptive
// parameter learning the paper names as future work). Every extension is switchable; with all of
// them on (the defaults) this is Azimuth's recommended filter.
//
// State: q_nb (NED) and the gyro bias b_b [rad/s]. Covariance P (6x6) of the error
// [d_n; d_b]: q_true = exp(d_n / 2) * q (a rotation error in the navigation frame, so that x, y
// are tilt and z is heading) and b_true = b + d_b.
// Prediction (eqs. 18-26 with the bias): q <- q * exp((w - b) dt / 2);
//   d_n' = d_n - R(q) d_b dt - R(q) n_g dt,  d_b' = d_b + n_b:
//   F = [[I, -R dt], [0, I]], Q = diag(N_g^2 dt I, N_b^2 dt I) (noise densities).
// Measurements (each a Kalman update with Joseph form; corrections are applied multiplicatively):
//   tilt:    the low-passed specific force in the navigation frame should point up; innovation
//            = the horizontal rotation that aligns it, H = [I_2 0 | 0], R_t (see below);
//   heading: the field rotated into n with the filter's own tilt has azimuth = declination;
//            innovation = the rotation about the vertical that aligns it, H = [0 0 1 | 0];
//            its gain is confined to heading (no tilt, no bias) so that the magnetometer
//            cannot tilt the estimate;
//   rest:    at detected rest the gyro measures the bias: z = w, H = [0 | I], R = N_g^2 / dt.
// Before the heading update a magnet attached to the sensor is estimated (sphere fit,
// hard_iron.hpp) and subtracted; a sustained acceleration holds the tilt update (acc_hold).
// R_t and R_h are set per step as N_g^2 tau^2 / dt, the variance at which the steady-state
// correction with the gyro noise alone has the time constant tau (tau_acc, tau_mag). The tilt
// gain is also confined: gravity carries no heading information. During motion the bias is
// refined by integral action on the tilt correction (bias_motion_tau).
#pragma once

#include "azimuth/core/filter_common.hpp"
#include "azimuth/core/hard_iron.hpp"
#include "azimuth/core/linalg.hpp"
#include "azimuth/core/lowpass.hpp"

namespace azimuth {

template <typename T>
struct AdaptiveQkfParams {
  // --- Noise and bandwidths (physical units) ---
  /// Gyro white-noise density [rad/s/sqrt(Hz)]; 0.007 deg/s/sqrt(Hz) is a typical MEMS gyro
  /// (BROAD's sensor measures 0.005-0.0075 at rest).
  T gyr_noise_density = deg2rad(T(0.007));
  /// Growth of the gyro noise density with the rate [1/sqrt(Hz)]: N(w) = sqrt(N_g^2 + (c |w|)^2).
  /// Scale-factor and axis errors, and their change with rate and temperature, make the
  /// attitude uncertainty grow with rotation; after fast turns the heading then trusts the
  /// magnetometer more. 1.8e-4 /sqrt(Hz) is 0.3 % of the rate per sample at 286 Hz, the size of
  /// a factory-calibrated MEMS gyro's scale error; on BROAD a gyro-only heading drifts 0.06-0.14 %
  /// of the angle turned (BROAD, every other default on:
  /// 0 1.96, 1.0e-4 1.89, 1.8e-4 1.84, 3.0e-4 1.86 deg total RMSE).
  T gyr_rate_noise = T(1.8e-4);
  /// Time constant [s] of the tilt update itself. The smoothing against linear accelerations is
  /// done by the 3 s low-pass (acc_lowpass_tau) before it; this only has to be short against it,
  /// so that the tilt follows the low-passed gravity direction (measured on BROAD: 0.3 s 1.84,
  /// 3 s 1.89 deg total RMSE).
  T tau_acc = T(0.3);
  /// Time constant [s] of the heading correction. At high dip the horizontal field is small
  /// (15 uT at 69 deg), so the magnetometer's orientation-dependent residual errors reach a few
  /// degrees of heading; with the bias estimated (residual ~0.02 deg/s) the gyro drifts < 0.5 deg
  /// in 25 s, so averaging that long wins (BROAD: 9 s 2.19, 15 s 1.99, 25 s 1.84, 40 s 1.83 deg).
  T tau_mag = T(25);
  T declination = T(0);  ///< [rad], east positive

  // --- 1. Gyro bias ---
  bool estimate_bias = true;
  /// Initial bias uncertainty [rad/s]: turn-on bias of a factory-calibrated MEMS gyro.
  T bias_sigma_init = deg2rad(T(0.5));
  /// Bias random walk [rad/s/sqrt(s)]: 0.1 deg/s of drift over 100 s.
  T bias_random_walk = deg2rad(T(0.01));
  /// Learn the bias from the tilt corrections during motion too (not only at rest). Off by
  /// default: on BROAD it lets linear accelerations into the bias (1.84 vs 7.41 deg total RMSE).
  bool bias_from_tilt = false;
  /// Integral action during motion [s] (0 = off): the tilt correction rate, in the body frame,
  /// is integrated into the bias with this time constant (BROAD: off 1.89, 10 s 1.84 deg). A bias
  /// error d_b drifts the estimate at -R(q) d_b; in steady state the tilt update cancels it, so its
  /// correction rate c_n gives d_b = -R(q)^T c_n.
  T bias_motion_tau = T(10);
  /// Largest bias the integral action may reach [rad/s].
  T bias_clip = deg2rad(T(2.0));
  bool rest_detection = true;
  T rest_gyr_threshold = deg2rad(T(2.0));  ///< [rad/s] low-passed |w| below this ...
  T rest_acc_threshold = T(0.5);           ///< [m/s^2] ... and |a - a_lowpass| below this ...
  T rest_min_time = T(1.5);                ///< [s] ... for this long: rest
  T rest_filter_tau = T(0.5);              ///< [s] low-pass of the rest detector

  // --- 2. Acceleration disturbance ---
  /// Low-pass (second-order Butterworth) the specific force in the navigation frame before the
  /// tilt update [s] (0 = raw accelerometer). Linear accelerations average out in n: velocity
  /// is bounded.
  T acc_lowpass_tau = T(3);
  bool acc_adaptation = true;
  /// R_t is multiplied by 1 + (||a| - g| / acc_norm_scale)^2 + (tilt innovation / scale)^2.
  T acc_norm_scale = T(2.0);                  ///< [m/s^2]
  T tilt_innovation_scale = deg2rad(T(5.0));  ///< [rad]
  /// Sustained acceleration (the low-pass cannot average it out: a vehicle speeding up, a
  /// centripetal turn): with the bias known, the gyro carries the tilt for many seconds, so a
  /// tilt correction that keeps coming at more than the gyro can err is acceleration. The
  /// correction rate (low-passed over acc_hold_tau) is compared with acc_hold_rate +
  /// acc_hold_rate_fraction * |w|; beyond it the corrections of the last 2 acc_lowpass_tau (and
  /// the bias the integral action drew from them) are undone and the tilt update is held (zero
  /// gain: the gyro only) until either the 3 s low-passed specific force agrees with the held
  /// vertical again (a false alarm) or the specific force low-passed over acc_hold_tau does (the
  /// acceleration is over), each within acc_release; at least acc_hold_min_time, at most
  /// acc_hold_max_time. Unless it was a false alarm, the 3 s low-pass then restarts from the held
  /// vertical (P_tilt has grown during the hold: its memory would tilt the estimate in one
  /// step), and the catch-up (acc_lowpass_tau, 3x that after the longest hold) neither feeds the
  /// integral action nor re-arms the hold. Longer than acc_hold_max_time an acceleration is
  /// taken for gravity. The heading update, whose tilt compensation rests on the held tilt, is
  /// down-weighted (x100) during the hold and eased back over acc_lowpass_tau. On BROAD the 1 s
  /// correction rate stays below 0.62 deg/s + 0.3 % of |w| in all 20 trials: no hold there, and
  /// none at acc_lowpass_tau 2.5 or 4 s; at 2 s false alarms cost 0.02 deg (1.86 against 1.84
  /// total), and a faster rate filter (0.5 s) raised many more (2.22 at 2 s).
  bool acc_hold = true;
  T acc_hold_tau = T(1);                ///< [s]
  T acc_hold_rate = deg2rad(T(0.8));    ///< [rad/s]
  T acc_hold_rate_fraction = T(0.003);  ///< [-] of |w|
  T acc_release = deg2rad(T(1.0));      ///< [rad]
  T acc_hold_min_time = T(2);           ///< [s]
  T acc_hold_max_time = T(30);          ///< [s]

  // --- 3. Magnetic disturbance ---
  bool mag_rejection = true;
  T mag_norm_threshold = T(0.1);              ///< relative departure of |m| from the learned norm
  T mag_dip_threshold = deg2rad(T(10.0));     ///< [rad] departure of the dip from the learned dip
  T mag_ref_tau = T(20);                      ///< [s] learning time of the norm and dip
  T mag_new_field_time = T(20);               ///< [s] a steady new field is accepted after this
  T mag_new_field_min_rate = deg2rad(T(20));  ///< [rad/s] ... counted only while turning
  T mag_reject_max_time = T(60);              ///< [s] longest rejection before re-learning
  /// Heading innovations, low-passed with mag_current_tau, beyond this are a disturbance that
  /// kept the norm and dip (a magnet beside the path) [rad]. Low-passed, so that the noise of
  /// single samples in fast motion is not taken for one (BROAD fast rotation 08: 4.7 deg total
  /// with a per-sample gate of 15 deg, 3.8 with this; all trials: 10 deg 1.84, 15-20 deg 1.90).
  T mag_innovation_gate = deg2rad(T(10));
  /// Magnetometer noise per sample and axis [uT] (0 = off): heading innovations are weighted
  /// robustly (Cauchy), R_h * (1 + y^2 / (s_h^2 + P_hh)) with s_h = mag_noise / |h_horizontal|,
  /// the heading noise of one sample. Orientation-dependent field errors and residual
  /// disturbances then pull the heading less than in proportion. 0.7 uT is BROAD's measured
  /// noise at rest (0.66-0.70 per axis); BROAD: off 2.38, 0.5 1.84, 0.7 1.84, 1.0 1.96 deg.
  T mag_noise = T(0.7);
  /// After a disturbance the field must be clean this long before it is used again [s].
  T mag_clean_time = T(1.0);
  /// The current norm and dip are low-passed this long before they are tested [s], so that
  /// transients of fast motion (sample timing, the tilt's own transients) are not taken for a
  /// disturbance; a magnet's field lasts far longer (BROAD: 0 s 3.24, 0.3 s 1.92, 0.5 s 1.84,
  /// 1 s 1.88 deg; on the fast-translation trial 15 the field was rejected for 60 s without it).
  T mag_current_tau = T(0.5);
  /// A magnet attached to the sensor (hard iron) is estimated while the body turns
  /// (HardIronEstimator, memory hard_iron_tau) and subtracted once the fit is trustworthy: offset
  /// sigma below hard_iron_max_sigma, the sphere's radius within mag_norm_threshold / 2 of the
  /// learnt norm (the earth's field has not changed), and its residual below
  /// hard_iron_max_residual. The disturbance test and the heading update then see the corrected
  /// field, and an attached magnet is no longer a disturbance.
  bool hard_iron = true;
  T hard_iron_tau = T(5);           ///< [s]
  T hard_iron_max_sigma = T(0.5);   ///< [uT]
  T hard_iron_max_residual = T(2);  ///< [uT]
};

template <typename T>
struct AdaptiveQkfState {
  using Mat6 = Eigen::Matrix<T, 6, 6>;
  Quaternion<T> q_nb = Quaternion<T>::identity();
  Vec3<T> bias_b = Vec3<T>::Zero();  ///< estimated gyro bias [rad/s]
  Mat6 P = Mat6::Zero();
  Butterworth2<T> acc_lp_n;  ///< low-pass of the specific force in the navigation frame
  Butterworth2<T> r_lp[3];   ///< the same low-pass of R(q)'s columns (integral action)
  bool initialised = false;
  bool heading_initialised = false;
  // Rest detector.
  Vec3<T> rest_gyr_lp = Vec3<T>::Zero(), rest_acc_lp = Vec3<T>::Zero();
  T rest_time = T(0);
  // Magnetic reference and candidate for a new field.
  T mag_norm = T(0), mag_dip = T(0);
  bool mag_ref_known = false;
  T mag_reject_time = T(0);
  T mag_clean = T(0);                 ///< time since the field last looked disturbed [s]
  bool mag_gate_open = false;         ///< innovation gate suspended while converging to a new field
  T cur_norm = T(0), cur_dip = T(0);  ///< low-passed norm and dip of the current field
  T cand_norm = T(0), cand_dip = T(0), cand_time = T(0);
  T innovation_lp = T(0);  ///< low-passed heading innovation [rad]
  // Sustained-acceleration hold.
  Vec3<T> tilt_rate_n = Vec3<T>::Zero();  ///< low-passed tilt correction rate [rad/s]
  Vec3<T> tilt_sum_n = Vec3<T>::Zero();   ///< tilt corrections of the last 2 acc_lowpass_tau [rad]
  Vec3<T> bias_sum_b = Vec3<T>::Zero();   ///< integral-action bias steps of the same span [rad/s]
  Vec3<T> acc_fast_n = Vec3<T>::Zero();   ///< specific force low-passed over acc_hold_tau [m/s^2]
  T hold_gyr_lp = T(0);                   ///< low-passed |w - b| [rad/s]
  bool acc_holding = false, acc_hold_armed = true;
  T acc_hold_time = T(0);
  T acc_settle_time = T(0);  ///< after a hold: time left until the low-pass has new data [s]
  // Hard iron.
  HardIronEstimator<T> hard_iron;
  Vec3<T> mag_offset_b = Vec3<T>::Zero();  ///< offset in use, subtracted from the field [uT]
  Eigen::Matrix<T, 2, 1> hi_raw_lp = Eigen::Matrix<T, 2, 1>::Zero();   ///< raw norm [uT], dip [rad]
  Eigen::Matrix<T, 2, 1> hi_used_lp = Eigen::Matrix<T, 2, 1>::Zero();  ///< corrected, alike
  T hi_raw_clean_time = T(0);  ///< time since the raw field last failed the test [s]
  bool innovation_lp_valid = false;
};

template <typename T>
struct AdaptiveQkfDiagnostics {
  bool rest = false;
  bool acc_rejected = false;  ///< tilt weight reduced more than 10x by the disturbance handling
  bool mag_rejected = false;
  T tilt_innovation = T(0);                ///< [rad]
  T heading_innovation = T(0);             ///< [rad]
  T acc_weight = T(1);                     ///< 1 / inflation factor of R_t; 0 while held
  T mag_norm = T(0), mag_dip = T(0);       ///< the current sample's [uT], [rad]
  Vec3<T> mag_offset_b = Vec3<T>::Zero();  ///< hard-iron offset subtracted [uT]
  std::uint32_t flags = 0;
};

enum AdaptiveStatusFlag : std::uint32_t {
  kStatusRest = 1u << 12,         ///< rest detected: bias measured
  kStatusAccRejected = 1u << 13,  ///< accelerometer down-weighted > 10x or held (acceleration)
  kStatusMagRejected = 1u << 14,  ///< magnetometer rejected (field norm or dip changed)
  kStatusMagNewField = 1u << 15,  ///< a new magnetic field was accepted as reference
  kStatusHardIron = 1u << 16,     ///< a hard-iron offset (a magnet on the sensor) is subtracted
};

template <typename T>
class AdaptiveQkf : public FilterBase<AdaptiveQkf<T>, T, AdaptiveQkfParams<T>, AdaptiveQkfState<T>,
                                      AdaptiveQkfDiagnostics<T>> {
  using Base = FilterBase<AdaptiveQkf<T>, T, AdaptiveQkfParams<T>, AdaptiveQkfState<T>,
                          AdaptiveQkfDiagnostics<T>>;
  using Base::diag_;
  using Base::params_;
  using Base::state_;
  using Mat6 = Eigen::Matrix<T, 6, 6>;
  using Vec6 = Eigen::Matrix<T, 6, 1>;

 public:
  using typename Base::Params;
  using typename Base::State;

  explicit AdaptiveQkf(const Params& p = Params()) : Base(p) {}

  std::uint32_t update(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b, T dt);

  const Quaternion<T>& quaternion() const { return state_.q_nb; }
  const Vec3<T>& bias() const { return state_.bias_b; }

 private:
  void initialise(const Vec3<T>& acc_b, const Vec3<T>& mag_b, bool use_mag);
  void predict(const Vec3<T>& w_b, T dt);
  bool detectRest(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, T dt);
  void restUpdate(const Vec3<T>& gyr_b, T dt);
  void tiltUpdate(const Vec3<T>& acc_b, T dt, std::uint32_t& flags);
  void headingUpdate(const Vec3<T>& h_n, T dt, std::uint32_t& flags);
  /// The field in n corrected for the hard-iron offset, from mag_b and h_raw_n = q_nb mag_b.
  Vec3<T> correctHardIron(const Vec3<T>& mag_b, const Vec3<T>& h_raw_n, T dt, std::uint32_t& flags);
  // Smoothing gains, recomputed only when dt or a time constant changes.
  CachedExp<T> exp_hold_, exp_rest_, exp_sum_, exp_current_, exp_ref_;
  bool magneticDisturbance(const Vec3<T>& h_n, const Vec3<T>& gyr_b, T dt, std::uint32_t& flags);
  /// Norm [uT] and dip [rad] of a field in n.
  static Eigen::Matrix<T, 2, 1> normDip(const Vec3<T>& h_n) {
    return Eigen::Matrix<T, 2, 1>(h_n.norm(), std::atan2(h_n.z(), std::hypot(h_n.x(), h_n.y())));
  }
  /// Whether a low-passed norm [uT] and dip [rad] depart from a reference by the thresholds.
  bool departs(T norm, T dip, T norm_ref, T dip_ref) const {
    return std::fabs(norm - norm_ref) > params_.mag_norm_threshold * norm_ref ||
           std::fabs(dip - dip_ref) > params_.mag_dip_threshold;
  }
  /// Applies dx = K y (K: 6xN) with the Joseph-form covariance update.
  template <int N>
  void apply(const Eigen::Matrix<T, 6, N>& K, const Eigen::Matrix<T, N, 6>& H,
             const Eigen::Matrix<T, N, N>& R, const Eigen::Matrix<T, N, 1>& y);
  T measurementVariance(T tau, T dt) const {
    const T ng = params_.gyr_noise_density;
    return ng * ng * tau * tau / dt;
  }
};

// ---------------------------------------------------------------------------------------------

template <typename T>
void AdaptiveQkf<T>::initialise(const Vec3<T>& acc_b, const Vec3<T>& mag_b, bool use_mag) {
  bool heading_known = false;
  initialAttitude(acc_b, mag_b, use_mag, params_.declination, T(0.02), state_.q_nb, heading_known);
  state_.heading_initialised = heading_known;
  const T s_tilt = T(0.05);  // [rad] first-sample tilt uncertainty
  const T s_head = heading_known ? T(0.1) : T(10);
  state_.P.setZero();
  state_.P.diagonal() << s_tilt * s_tilt, s_tilt * s_tilt, s_head * s_head, T(0), T(0), T(0);
  const T sb = params_.estimate_bias ? params_.bias_sigma_init : T(0);
  state_.P.template bottomRightCorner<3, 3>() = (sb * sb) * Mat3<T>::Identity();
  state_.bias_b.setZero();
  state_.acc_lp_n.reset(state_.q_nb.rotate(acc_b));
  state_.acc_fast_n = state_.q_nb.rotate(acc_b);
  const Mat3<T> R0 = state_.q_nb.toRotationMatrix();
  for (int i = 0; i < 3; ++i) state_.r_lp[i].reset(R0.col(i));
  state_.rest_gyr_lp.setZero();
  state_.rest_acc_lp = acc_b;
  state_.rest_time = T(0);
  state_.initialised = true;
}

template <typename T>
void AdaptiveQkf<T>::predict(const Vec3<T>& w_b, T dt) {
  const Mat3<T> A = state_.q_nb.toRotationMatrix() * dt;
  state_.q_nb = (state_.q_nb * Quaternion<T>::exp((w_b - state_.bias_b) * dt)).normalized();
  // P <- F P F^T with F = [[I, -A], [0, I]], A = R dt, written out by blocks (P22 is unchanged):
  // M = P12 - A P22, P11 <- P11 - P12 A^T - A M^T, P12 <- M, P21 <- M^T.
  Mat6& P = state_.P;
  const Mat3<T> M = P.template topRightCorner<3, 3>() - A * P.template bottomRightCorner<3, 3>();
  const Mat3<T> P11 = P.template topLeftCorner<3, 3>() -
                      P.template topRightCorner<3, 3>() * A.transpose() - A * M.transpose();
  P.template topLeftCorner<3, 3>() = T(0.5) * (P11 + P11.transpose());
  P.template topRightCorner<3, 3>() = M;
  P.template bottomLeftCorner<3, 3>() = M.transpose();
  const T ng = params_.gyr_noise_density,
          nb = params_.estimate_bias ? params_.bias_random_walk : T(0);
  const T w = (w_b - state_.bias_b).norm();
  if (params_.acc_hold)
    state_.hold_gyr_lp += (T(1) - exp_hold_(-dt / params_.acc_hold_tau)) * (w - state_.hold_gyr_lp);
  const T nw = params_.gyr_rate_noise * w;
  P.diagonal().template head<3>().array() += (ng * ng + nw * nw) * dt;
  P.diagonal().template tail<3>().array() += nb * nb * dt;
}

template <typename T>
template <int N>
void AdaptiveQkf<T>::apply(const Eigen::Matrix<T, 6, N>& K, const Eigen::Matrix<T, N, 6>& H,
                           const Eigen::Matrix<T, N, N>& R, const Eigen::Matrix<T, N, 1>& y) {
  const Vec6 dx = K * y;
  const Quaternion<T> dq = Quaternion<T>::exp(dx.template head<3>());
  state_.q_nb = (dq * state_.q_nb).normalized();
  state_.acc_lp_n.rotate(dq);  // keep the low-passes in the corrected frame
  state_.acc_fast_n = dq.rotate(state_.acc_fast_n);
  if (params_.estimate_bias) state_.bias_b += dx.template tail<3>();
  // Joseph form (I - K H) P (I - K H)^T + K R K^T, valid for the confined (non-optimal) gains,
  // expanded: P - K (H P) - (H P)^T K^T + K (H P H^T + R) K^T.
  const Eigen::Matrix<T, N, 6> HP = H * state_.P;
  const Eigen::Matrix<T, N, N> S = HP * H.transpose() + R;
  const Eigen::Matrix<T, 6, 6> KHP = K * HP;
  const Mat6 p = state_.P - KHP - KHP.transpose() + K * S * K.transpose();
  state_.P = T(0.5) * (p + p.transpose());
}

template <typename T>
bool AdaptiveQkf<T>::detectRest(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, T dt) {
  const T k = T(1) - exp_rest_(-dt / params_.rest_filter_tau);
  state_.rest_gyr_lp += k * (gyr_b - state_.rest_gyr_lp);
  state_.rest_acc_lp += k * (acc_b - state_.rest_acc_lp);
  // The gyro test uses the bias-corrected rate so that a large bias does not hide rest.
  const bool still = (state_.rest_gyr_lp - state_.bias_b).norm() < params_.rest_gyr_threshold &&
                     (acc_b - state_.rest_acc_lp).norm() < params_.rest_acc_threshold &&
                     (gyr_b - state_.bias_b).norm() < T(3) * params_.rest_gyr_threshold;
  state_.rest_time = still ? state_.rest_time + dt : T(0);
  return state_.rest_time >= params_.rest_min_time;
}

template <typename T>
void AdaptiveQkf<T>::restUpdate(const Vec3<T>& gyr_b, T dt) {
  // z = w = b + n, H = [0 | I], R = N_g^2 / dt I.
  Eigen::Matrix<T, 3, 6> H = Eigen::Matrix<T, 3, 6>::Zero();
  H.template rightCols<3>().setIdentity();
  const T ng = params_.gyr_noise_density;
  const Mat3<T> R = (ng * ng / dt) * Mat3<T>::Identity();
  const Mat3<T> S = H * state_.P * H.transpose() + R;
  Eigen::Matrix<T, 3, 6> Kt = H * state_.P;
  if (!choleskySolve(S, Kt)) return;
  const Eigen::Matrix<T, 6, 3> K = Kt.transpose();
  apply<3>(K, H, R, Vec3<T>(gyr_b - state_.bias_b));
}

template <typename T>
void AdaptiveQkf<T>::tiltUpdate(const Vec3<T>& acc_b, T dt, std::uint32_t& flags) {
  const Vec3<T> f_n = state_.q_nb.rotate(acc_b);
  Vec3<T> a = f_n;
  Mat3<T> r_lp = state_.q_nb.toRotationMatrix();
  if (params_.acc_lowpass_tau > T(0)) {
    state_.acc_lp_n.configure(params_.acc_lowpass_tau, dt);
    a = state_.acc_lp_n.filter(f_n);
    for (int i = 0; i < 3; ++i) {  // R low-passed alike: the lag of the measurement
      state_.r_lp[i].configure(params_.acc_lowpass_tau, dt);
      r_lp.col(i) = state_.r_lp[i].filter(r_lp.col(i));
    }
  }
  if (!(a.norm() > T(1e-3))) return;
  // Innovation: the rotation (about a horizontal axis) taking the measured up direction onto
  // the navigation up axis (0, 0, -1).
  auto innovation = [&a]() {
    const Vec3<T> c = shortestArc(Vec3<T>(a / a.norm()), Vec3<T>(T(0), T(0), T(-1))).log();
    return Eigen::Matrix<T, 2, 1>(c.x(), c.y());
  };
  Eigen::Matrix<T, 2, 1> y = innovation();
  T inflation = T(1);
  if (params_.acc_adaptation) {
    const T dn = (acc_b.norm() - kStandardGravity<T>) / params_.acc_norm_scale;
    const T di = y.norm() / params_.tilt_innovation_scale;
    inflation += dn * dn + di * di;
  }
  diag_.tilt_innovation = y.norm();
  if (params_.acc_hold) {
    state_.acc_fast_n += (T(1) - exp_hold_(-dt / params_.acc_hold_tau)) * (f_n - state_.acc_fast_n);
    state_.acc_settle_time = std::max(T(0), state_.acc_settle_time - dt);
    if (state_.acc_holding) {
      state_.acc_hold_time += dt;
      const T n_fast = state_.acc_fast_n.norm();
      const T y_fast =
          n_fast > T(1e-3)
              ? std::acos(std::min(T(1), std::max(T(-1), -state_.acc_fast_n.z() / n_fast)))
              : kPi<T>;
      const bool settled = state_.acc_hold_time >= params_.acc_hold_min_time &&
                           (y_fast < params_.acc_release || y.norm() < params_.acc_release);
      if (settled || state_.acc_hold_time >= params_.acc_hold_max_time) {
        state_.acc_holding = false;
        state_.acc_hold_armed = false;  // re-armed once the catch-up correction has passed
        // After the longest hold the acceleration may still be on: the estimate then moves to
        // the low-pass's vertical, which takes a few of its time constants.
        state_.acc_settle_time = (settled ? T(1) : T(3)) * params_.acc_lowpass_tau;
        if (!(y.norm() < params_.acc_release)) {
          // Released by the fast low-pass (the acceleration is over) or by the longest hold:
          // restart the low-pass from the held estimate's vertical instead of letting its memory
          // of the acceleration tilt the estimate in one step (P_tilt has grown during the hold).
          a = Vec3<T>(T(0), T(0), -state_.acc_fast_n.norm());
          state_.acc_lp_n.reset(a);
          const Mat3<T> R0 = state_.q_nb.toRotationMatrix();
          for (int i = 0; i < 3; ++i) state_.r_lp[i].reset(R0.col(i));
          y = innovation();
        }
      }
    } else {
      const T limit = params_.acc_hold_rate + params_.acc_hold_rate_fraction * state_.hold_gyr_lp;
      const T rate = state_.tilt_rate_n.norm();
      if (!state_.acc_hold_armed && rate < T(0.5) * limit && !(state_.acc_settle_time > T(0)))
        state_.acc_hold_armed = true;
      if (state_.acc_hold_armed && rate > limit) {
        state_.acc_holding = true;
        state_.acc_hold_time = T(0);
        // Undo what the low-pass has let in: the tilt corrections of twice its time span.
        const Quaternion<T> dq = Quaternion<T>::exp(Vec3<T>(-state_.tilt_sum_n));
        state_.q_nb = (dq * state_.q_nb).normalized();
        state_.acc_lp_n.rotate(dq);
        state_.acc_fast_n = dq.rotate(state_.acc_fast_n);
        a = dq.rotate(a);
        state_.bias_b -= state_.bias_sum_b;  // and what the integral action learnt from it
        state_.tilt_sum_n.setZero();
        state_.bias_sum_b.setZero();
        state_.tilt_rate_n.setZero();
        y = innovation();
      }
    }
  }
  // Held: no tilt correction at all. An inflated R would still leak, since the bias random walk
  // grows P_tilt during the hold (to ~4e-5 rad^2 after 14 s) and the gain with it.
  const bool held = state_.acc_holding;
  diag_.acc_weight = held ? T(0) : T(1) / inflation;
  diag_.acc_rejected = held || inflation > T(10);
  if (diag_.acc_rejected) flags |= kStatusAccRejected;
  Vec3<T> dtheta_n = Vec3<T>::Zero();  // correction applied this step
  if (!held) {
    Eigen::Matrix<T, 2, 6> H = Eigen::Matrix<T, 2, 6>::Zero();
    H(0, 0) = T(1);
    H(1, 1) = T(1);
    const Eigen::Matrix<T, 2, 2> R =
        (inflation * measurementVariance(params_.tau_acc, dt)) * Eigen::Matrix<T, 2, 2>::Identity();
    const Eigen::Matrix<T, 2, 2> S = H * state_.P * H.transpose() + R;
    Eigen::Matrix<T, 2, 6> Kt = H * state_.P;
    if (!choleskySolve(S, Kt)) {
      flags |= kStatusNumericalError;
      return;
    }
    // Gravity carries no heading information: confine the gain to tilt and to the bias
    // components that integrate into tilt (those perpendicular to the vertical, in the body frame).
    Eigen::Matrix<T, 6, 2> K = Kt.transpose();
    K.row(2).setZero();
    const Vec3<T> up_b = state_.q_nb.conjugate().rotate(Vec3<T>(T(0), T(0), T(1)));
    const Mat3<T> horizontal_b = Mat3<T>::Identity() - up_b * up_b.transpose();
    K.template bottomRows<3>() =
        params_.bias_from_tilt ? Eigen::Matrix<T, 3, 2>(horizontal_b * K.template bottomRows<3>())
                               : Eigen::Matrix<T, 3, 2>::Zero();
    apply<2>(K, H, R, y);
    dtheta_n = K.template topRows<3>() * y;
  }
  if (params_.acc_hold) {
    const T k = T(1) - exp_hold_(-dt / params_.acc_hold_tau);
    state_.tilt_rate_n += k * (dtheta_n / dt - state_.tilt_rate_n);
    const T tau_sum =
        T(2) * (params_.acc_lowpass_tau > T(0) ? params_.acc_lowpass_tau : params_.tau_acc);
    const T decay = exp_sum_(-dt / tau_sum);
    state_.tilt_sum_n = state_.tilt_sum_n * decay + dtheta_n;
    state_.bias_sum_b *= decay;  // this step's integral action is added below
  }
  // No integral action while the estimate catches up after a hold: that correction is what the
  // hold kept out, not a bias.
  if (params_.estimate_bias && params_.bias_motion_tau > T(0) && !diag_.rest &&
      !(state_.acc_settle_time > T(0))) {
    // The correction follows the low-passed specific force, so map it back with R low-passed
    // alike (a bias error seen through the filter's lag), horizontal components only.
    const Vec3<T> db =
        -(r_lp.transpose() * Vec3<T>(dtheta_n.x(), dtheta_n.y(), T(0))) / params_.bias_motion_tau;
    const Vec3<T> b = (state_.bias_b + db).cwiseMax(-params_.bias_clip).cwiseMin(params_.bias_clip);
    state_.bias_sum_b += b - state_.bias_b;
    state_.bias_b = b;
  }
  flags |= kStatusTiltUpdate;
}

template <typename T>
bool AdaptiveQkf<T>::magneticDisturbance(const Vec3<T>& h_n, const Vec3<T>& gyr_b, T dt,
                                         std::uint32_t& flags) {
  // Norm and dip of the field h_n (in n with the filter's own tilt).
  const Eigen::Matrix<T, 2, 1> raw = normDip(h_n);
  const T raw_norm = raw(0), raw_dip = raw(1);
  if (!state_.mag_ref_known) {
    state_.cur_norm = raw_norm;
    state_.cur_dip = raw_dip;
  } else if (params_.mag_current_tau > T(0)) {
    const T k = T(1) - exp_current_(-dt / params_.mag_current_tau);
    state_.cur_norm += k * (raw_norm - state_.cur_norm);
    state_.cur_dip += k * (raw_dip - state_.cur_dip);
  } else {
    state_.cur_norm = raw_norm;
    state_.cur_dip = raw_dip;
  }
  const T norm = state_.cur_norm, dip = state_.cur_dip;
  diag_.mag_norm = norm;
  diag_.mag_dip = dip;
  if (!state_.mag_ref_known) {
    state_.mag_norm = norm;
    state_.mag_dip = dip;
    state_.cand_norm = norm;
    state_.cand_dip = dip;
    state_.hi_raw_lp << norm, dip;
    state_.hi_used_lp = state_.hi_raw_lp;
    state_.mag_ref_known = true;
    return false;
  }
  const bool disturbed =
      params_.mag_rejection && departs(norm, dip, state_.mag_norm, state_.mag_dip);
  const T k_ref = T(1) - exp_ref_(-dt / params_.mag_ref_tau);
  if (!disturbed) {
    state_.mag_clean += dt;
    if (state_.mag_clean >= params_.mag_clean_time || !params_.mag_rejection) {
      state_.mag_norm += k_ref * (norm - state_.mag_norm);
      state_.mag_dip += k_ref * (dip - state_.mag_dip);
      state_.mag_reject_time = T(0);
      state_.cand_time = T(0);
      return false;
    }
    state_.mag_reject_time += dt;
    return true;  // still within the hold-off after a disturbance
  }
  state_.mag_clean = T(0);
  // Disturbed: track a candidate new field; accept it once steady long enough while turning
  // (a steady field seen from many directions is the environment, not a passing magnet), or
  // after the longest rejection.
  state_.mag_reject_time += dt;
  if (departs(norm, dip, state_.cand_norm, state_.cand_dip)) {
    state_.cand_norm = norm;
    state_.cand_dip = dip;
    state_.cand_time = T(0);
  } else {
    state_.cand_norm += k_ref * (norm - state_.cand_norm);
    state_.cand_dip += k_ref * (dip - state_.cand_dip);
    if ((gyr_b - state_.bias_b).norm() > params_.mag_new_field_min_rate) state_.cand_time += dt;
  }
  if (state_.cand_time >= params_.mag_new_field_time ||
      state_.mag_reject_time >= params_.mag_reject_max_time) {
    state_.mag_norm = state_.cand_norm;
    state_.mag_dip = state_.cand_dip;
    state_.mag_reject_time = T(0);
    state_.cand_time = T(0);
    state_.mag_clean = params_.mag_clean_time;
    state_.mag_gate_open = true;  // converge to the new field's heading with tau_mag
    flags |= kStatusMagNewField;
    return false;
  }
  return true;
}

template <typename T>
Vec3<T> AdaptiveQkf<T>::correctHardIron(const Vec3<T>& mag_b, const Vec3<T>& h_raw_n, T dt,
                                        std::uint32_t& flags) {
  if (!params_.hard_iron) return h_raw_n;
  state_.hard_iron.update(mag_b, params_.hard_iron_tau, dt);
  if (!state_.mag_ref_known) return h_raw_n;
  // Norm and dip of the raw and of the corrected field, low-passed like the disturbance test's.
  const T k =
      params_.mag_current_tau > T(0) ? T(1) - exp_current_(-dt / params_.mag_current_tau) : T(1);
  auto track = [&](const Vec3<T>& h_n, Eigen::Matrix<T, 2, 1>& lp) {
    lp += k * (normDip(h_n) - lp);
    return departs(lp(0), lp(1), state_.mag_norm, state_.mag_dip);
  };
  // The field in n with an offset subtracted (rotation is linear: no second rotation of mag_b).
  auto corrected = [&](const Vec3<T>& offset_b) {
    return offset_b.isZero() ? h_raw_n : Vec3<T>(h_raw_n - state_.q_nb.rotate(offset_b));
  };
  const bool raw_disturbed = track(h_raw_n, state_.hi_raw_lp);
  // A magnet has just come after a clean spell longer than the fit's memory: fit the samples
  // since then only (a field flickering in and out of the test keeps its fit).
  if (raw_disturbed && state_.hi_raw_clean_time > params_.hard_iron_tau &&
      state_.mag_offset_b.isZero())
    state_.hard_iron.reset();
  state_.hi_raw_clean_time = raw_disturbed ? T(0) : state_.hi_raw_clean_time + dt;
  const bool used_disturbed = track(corrected(state_.mag_offset_b), state_.hi_used_lp);
  const HardIronFit<T> f = state_.hard_iron.fit();
  const bool fit_ok =
      f.offset_sigma < params_.hard_iron_max_sigma &&
      f.residual_rms < params_.hard_iron_max_residual &&
      std::fabs(f.radius - state_.mag_norm) < T(0.5) * params_.mag_norm_threshold * state_.mag_norm;
  const bool in_use = !state_.mag_offset_b.isZero();
  if (in_use && used_disturbed && !raw_disturbed) {
    state_.mag_offset_b.setZero();  // the magnet is gone
    state_.hi_used_lp = state_.hi_raw_lp;
  } else if (fit_ok && (in_use || raw_disturbed)) {
    // A magnet on the sensor (the raw field fails the test, the sphere fits the earth's field),
    // or the offset in use, followed as the fit refines.
    state_.mag_offset_b = f.offset_b;
  }
  diag_.mag_offset_b = state_.mag_offset_b;
  if (!state_.mag_offset_b.isZero()) flags |= kStatusHardIron;
  return corrected(state_.mag_offset_b);
}

template <typename T>
void AdaptiveQkf<T>::headingUpdate(const Vec3<T>& h_n, T dt, std::uint32_t& flags) {
  const T horizontal = std::hypot(h_n.x(), h_n.y());
  if (!(horizontal > T(0.02) * h_n.norm())) {
    flags |= kStatusMagUnusable;
    return;
  }
  // Innovation: rotation about the vertical that brings the field's azimuth to the declination.
  const T y = -wrapPi(std::atan2(h_n.y(), h_n.x()) - params_.declination);
  diag_.heading_innovation = y;
  if (!state_.innovation_lp_valid || !(params_.mag_current_tau > T(0))) {
    state_.innovation_lp = y;
    state_.innovation_lp_valid = true;
  } else {
    const T k = T(1) - exp_current_(-dt / params_.mag_current_tau);
    state_.innovation_lp = wrapPi(state_.innovation_lp + k * wrapPi(y - state_.innovation_lp));
  }
  const T y_test = state_.innovation_lp;
  if (!state_.heading_initialised) {
    state_.q_nb = (Quaternion<T>::exp(Vec3<T>(T(0), T(0), y)) * state_.q_nb).normalized();
    state_.P(2, 2) = T(0.01);
    state_.heading_initialised = true;
    flags |= kStatusHeadingUpdate | kStatusInitialised;
    return;
  }
  if (params_.mag_rejection && !state_.mag_gate_open &&
      std::fabs(y_test) > params_.mag_innovation_gate) {
    // An outlier: treat as a disturbance (the rejection clock runs; a steady departure is
    // eventually accepted as a new field by magneticDisturbance()).
    state_.mag_clean = T(0);
    state_.mag_reject_time += dt;
    if (state_.mag_reject_time < params_.mag_reject_max_time) {
      diag_.mag_rejected = true;
      flags |= kStatusMagRejected;
      return;
    }
    // A steady departure for this long: the heading has drifted, follow the field again.
    state_.mag_reject_time = T(0);
    state_.mag_gate_open = true;
  }
  if (std::fabs(y_test) <= params_.mag_innovation_gate) state_.mag_gate_open = false;
  Eigen::Matrix<T, 1, 6> H = Eigen::Matrix<T, 1, 6>::Zero();
  H(0, 2) = T(1);
  T r = measurementVariance(params_.tau_mag, dt);
  if (params_.mag_noise > T(0)) {
    const T sh = params_.mag_noise / horizontal;
    r *= T(1) + y * y / (sh * sh + state_.P(2, 2));
  }
  // While the tilt is held (sustained acceleration), and until the low-pass has new data after
  // it, the tilt rests on the gyro alone, and through the tilt compensation its error enters the
  // field's azimuth: lean on the gyro for heading too.
  // (x100 while held, easing back to x1 over the settling time).
  if (state_.acc_holding) {
    r *= T(100);
  } else if (state_.acc_settle_time > T(0) && params_.acc_lowpass_tau > T(0)) {
    r *= std::pow(T(100), std::min(T(1), state_.acc_settle_time / params_.acc_lowpass_tau));
  }
  const T s = state_.P(2, 2) + r;
  Vec6 k = state_.P.col(2) / s;
  // Confine the magnetometer to heading: it corrects neither the tilt nor the bias (a bias
  // learnt from a disturbed field would reach the tilt once the body turns).
  k(0) = T(0);
  k(1) = T(0);
  k.template tail<3>().setZero();
  apply<1>(k, H, Eigen::Matrix<T, 1, 1>(r), Eigen::Matrix<T, 1, 1>(y));
  flags |= kStatusHeadingUpdate;
}

template <typename T>
std::uint32_t AdaptiveQkf<T>::update(const Vec3<T>& gyr_b, const Vec3<T>& acc_b,
                                     const Vec3<T>& mag_b, T dt) {
  const SampleUse<T> use = checkSample(gyr_b, acc_b, mag_b, dt);
  std::uint32_t flags = use.flags;
  diag_.rest = diag_.acc_rejected = diag_.mag_rejected = false;
  if (!state_.initialised) {
    if (!use.acc) return this->finish(flags | kStatusNotInitialised);
    initialise(acc_b, mag_b, use.mag);
    if (use.mag) magneticDisturbance(state_.q_nb.rotate(mag_b), gyr_b, T(0), flags);
    return this->finish(flags | kStatusInitialised |
                        (state_.heading_initialised ? 0u : std::uint32_t{kStatusHeadingUnknown}));
  }
  const bool step = !(flags & kStatusBadDt) && dt > T(0);
  if (step) {
    predict(use.gyr ? gyr_b : state_.bias_b, dt);
    if (!use.gyr) state_.P.diagonal().template head<3>().array() += T(0.25) * dt * dt;
  }
  if (step && use.acc) {
    if (params_.rest_detection && use.gyr && detectRest(gyr_b, acc_b, dt)) {
      diag_.rest = true;
      flags |= kStatusRest;
      if (params_.estimate_bias) restUpdate(gyr_b, dt);
    }
    tiltUpdate(acc_b, dt, flags);
  }
  if (step && use.mag && use.acc) {
    // The field in n, with the filter's tilt, once for the disturbance test and the update.
    const Vec3<T> h_n = correctHardIron(mag_b, state_.q_nb.rotate(mag_b), dt, flags);
    if (magneticDisturbance(h_n, use.gyr ? gyr_b : state_.bias_b, dt, flags)) {
      diag_.mag_rejected = true;
      flags |= kStatusMagRejected;
      state_.innovation_lp_valid = false;
    } else {
      headingUpdate(h_n, dt, flags);
    }
  }
  if (!state_.heading_initialised) flags |= kStatusHeadingUnknown;
  return this->finish(flags);
}

extern template class AdaptiveQkf<float>;
extern template class AdaptiveQkf<double>;

}  // namespace azimuth
