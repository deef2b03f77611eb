// The default filter (`qkf`): a multiplicative error-state quaternion Kalman filter of attitude
// and gyro bias (parts/attitude_kf.hpp), extending the paper's q-KF (section 4) with the bias, a
// physically derived noise model and the detectors that keep it right on any sensor. The
// derivation, the consistency test and the measured figures are in docs/qkf.md.
//
// One update is a short composition of named parts, each {Params, Coefficients, State, update ->
// decision} and tested on its own:
//   clock      sample timing: refused dt, gaps, retuning of the rate-dependent coefficients
//   saturation a clipped gyro (stated range or plateau)
//   predict    strapdown step; the attitude variance grows with the gyro's noise, its scale error
//              times |w|, and whatever this sample makes unknown (a gap, a dropout, clipping)
//   rest       rest detection -> a bias measurement
//   tilt       the accelerometer, low-passed in n (acceleration handling) -> the tilt update
//   mag ref    the field's norm and dip (relative), disturbance detection
//   hard iron  a magnet attached to the sensor, estimated and subtracted
//   heading    the tilt-compensated field azimuth -> the heading update
// Every decision that withholds a sensor has a bounded life: a rejected accelerometer, a lost
// heading, a disturbed field all end by evidence or by a time limit, never by latching.
//
// Units: gyr_b [rad/s], acc_b [m/s^2] (specific force), mag_b in any unit (only directions and
// norms relative to the learnt norm are used), dt [s]. q_nb maps body to NED (magnetic north, or
// true north with a declination).
#pragma once

#include "azimuth/core/filters/filter_base.hpp"
#include "azimuth/core/params.hpp"
#include "azimuth/core/parts/attitude_kf.hpp"
#include "azimuth/core/parts/gyro_saturation.hpp"
#include "azimuth/core/parts/hard_iron_gate.hpp"
#include "azimuth/core/parts/heading_measurement.hpp"
#include "azimuth/core/parts/mag_reference.hpp"
#include "azimuth/core/parts/measurement_interval.hpp"
#include "azimuth/core/parts/noise_levels.hpp"
#include "azimuth/core/parts/part.hpp"
#include "azimuth/core/parts/rest_detector.hpp"
#include "azimuth/core/parts/rest_gate.hpp"
#include "azimuth/core/parts/sample_clock.hpp"
#include "azimuth/core/parts/tilt_measurement.hpp"
#include "azimuth/core/parts/unseen_rotation.hpp"

namespace azimuth {

template <typename T>
struct QkfParams {
  using Scalar = T;
  /// Gyro white-noise density N_g [rad/s/sqrt(Hz)]: the per-sample noise is N_g sqrt(rate).
  T gyr_noise = deg2rad(T(0.007));
  /// Growth of the gyro noise with the rate [1/sqrt(Hz)]: N(w) = sqrt(N_g^2 + (c |w|)^2), for the
  /// scale-factor and axis errors that make a fast turn less certain than a slow one.
  T gyr_scale_noise = T(1.8e-4);
  /// Accelerometer white-noise density N_a [m/s^2/sqrt(Hz)].
  T acc_noise = T(0.003);
  /// Magnetometer white-noise density relative to the field's norm [1/sqrt(Hz)].
  T mag_noise = T(0.001);
  /// Spread of the gyro bias [rad/s]: its initial uncertainty and the bound of its drift.
  T bias_sigma = deg2rad(T(0.5));
  /// Bias random walk [rad/s/sqrt(s)] (Gauss-Markov, bounded by bias_sigma).
  T bias_drift = deg2rad(T(5e-4));
  /// Gyro range [rad/s]; readings at it are clipped. 0 = unknown: a plateau is detected instead.
  T gyr_range = T(0);
  /// Low-pass of the specific force in n before the tilt update [s] (0 = raw accelerometer).
  T acc_lowpass_tau = T(2);
  /// Rest must last this long before the bias is measured [s].
  T rest_min_time = T(1.5);
  /// Magnetic declination [rad], east positive: 0 gives magnetic north.
  T declination = T(0);
  bool rest_detection = true;  ///< measure the bias at rest
  bool acc_rejection =
      true;  ///< down-weight, and for a bounded time reject, sustained accelerations
  bool mag_rejection = true;  ///< reject a field whose norm or dip departs from the reference
  bool hard_iron = true;      ///< estimate and subtract a magnet attached to the sensor
  bool learn_noise = true;    ///< learn the noise levels from the innovations (self-consistency)
  /// Heading errors of the magnetometer that are not noise [rad]: residual calibration errors,
  /// nearby iron. Innovations beyond it are weighted down (Cauchy) and, persisting while the field
  /// is clean, make the filter re-acquire its heading. 0 = plain Kalman weights.
  T heading_error = deg2rad(T(3));
  // Advanced: thresholds and lifetimes that depend on the application (how much iron is near,
  // how long an acceleration or a disturbance lasts), not on the sensor.
  /// A field whose norm departs from the learnt one by more than this fraction is disturbed.
  T mag_norm_threshold = T(0.1);
  /// A field whose dip departs from the learnt one by more than this is disturbed [rad].
  T mag_dip_threshold = deg2rad(T(10));
  /// A steady new field seen while turning becomes the reference after this long [s].
  T mag_new_field_time = T(20);
  /// No field is rejected longer than this: then it becomes the reference [s].
  T mag_max_reject_time = T(60);
  /// After this long of rejected accelerometer readings the tilt is re-acquired [s].
  T acc_max_reject_time = T(20);

  static const auto& table() {
    using P = QkfParams;
    static constexpr ParamTable<P, 21> t{{
        AZ_PARAM_DEG(P, gyr_noise, "gyr_noise_deg", "deg/s/sqrt(Hz)", 1e-5, 10, false, false,
                     "gyro white-noise density"),
        AZ_PARAM(P, gyr_scale_noise, "1/sqrt(Hz)", 1e-6, 0.1, true, true,
                 "gyro noise growth with |w| (scale-factor error); 0 = off"),
        AZ_PARAM(P, acc_noise, "m/s^2/sqrt(Hz)", 1e-5, 10, false, false,
                 "accelerometer white-noise density"),
        AZ_PARAM(P, mag_noise, "1/sqrt(Hz)", 1e-6, 1, false, false,
                 "magnetometer white-noise density relative to the field's norm"),
        AZ_PARAM_DEG(P, bias_sigma, "bias_sigma_deg", "deg/s", 1e-4, 50, false, false,
                     "gyro bias spread: initial uncertainty and drift bound"),
        AZ_PARAM_DEG(P, bias_drift, "bias_drift_deg", "deg/s/sqrt(s)", 1e-7, 1, true, true,
                     "gyro bias random walk; 0 = constant bias"),
        AZ_PARAM_DEG(P, gyr_range, "gyr_range_deg", "deg/s", 10, 10000, true, false,
                     "gyro range (clipping); 0 = unknown, detect plateaus"),
        AZ_PARAM(P, acc_lowpass_tau, "s", 0.05, 30, true, false,
                 "low-pass of the specific force in n; 0 = raw accelerometer"),
        AZ_PARAM(P, rest_min_time, "s", 0.3, 60, false, true,
                 "rest lasts this long before the bias is measured"),
        AZ_DECLINATION(P),
        AZ_SWITCH(P, rest_detection, false, "measure the gyro bias at rest"),
        AZ_SWITCH(P, acc_rejection, false, "down-weight and reject sustained accelerations"),
        AZ_SWITCH(P, mag_rejection, false, "reject a field whose norm or dip changed"),
        AZ_SWITCH(P, hard_iron, false, "estimate and subtract a magnet attached to the sensor"),
        AZ_SWITCH(P, learn_noise, false,
                  "learn the noise levels from the innovations (a worse gyro is trusted less)"),
        AZ_PARAM_DEG(P, heading_error, "heading_error_deg", "deg", 0.1, 45, true, true,
                     "non-white magnetometer heading error (robust weight); 0 = off"),
        AZ_PARAM(P, mag_norm_threshold, "-", 0.01, 1, false, true,
                 "relative change of the field's norm that is a disturbance"),
        AZ_PARAM_DEG(P, mag_dip_threshold, "mag_dip_threshold_deg", "deg", 0.5, 90, false, true,
                     "change of the field's dip that is a disturbance"),
        AZ_PARAM(P, mag_new_field_time, "s", 1, 3600, false, true,
                 "a steady new field seen while turning is accepted after this long"),
        AZ_PARAM(P, mag_max_reject_time, "s", 1, 36000, false, true,
                 "no field is rejected longer: it becomes the reference"),
        AZ_PARAM(P, acc_max_reject_time, "s", 1, 3600, false, true,
                 "after this long of rejected accelerations the tilt is re-acquired"),
    }};
    return t;
  }
};

template <typename T>
struct QkfCoefficients {
  bool ready = false;
  T dt = T(0);           ///< the nominal sample period they were computed for [s]
  int interval = 1;      ///< samples per measurement interval
  T interval_dt = T(0);  ///< the interval's nominal length [s]
  T phi = T(1);          ///< bias Gauss-Markov decay over an interval
  T q_bias = T(0);       ///< bias variance added per interval [rad^2/s^2]
  parts::Setup<parts::RestDetector<T>> rest;
  parts::Setup<parts::TiltMeasurement<T>> tilt;
  parts::Setup<parts::MagReference<T>> mag;
  parts::Setup<parts::HeadingMeasurement<T>> heading;
  parts::Setup<parts::NoiseLevels<T>> noise;
  typename parts::GyroSaturation<T>::Params saturation;
};

template <typename T>
struct QkfState {
  parts::AttitudeKf<T> kf;
  parts::MeasurementInterval<T> interval;
  typename parts::SampleClock<T>::State clock;
  typename parts::GyroSaturation<T>::State saturation;
  typename parts::UnseenRotation<T>::State unseen;
  typename parts::RestDetector<T>::State rest;
  typename parts::TiltMeasurement<T>::State tilt;
  typename parts::MagReference<T>::State mag;
  typename parts::HardIronGate<T>::State hard_iron;
  typename parts::HeadingMeasurement<T>::State heading;
  typename parts::NoiseLevels<T>::State noise;
  Vec3<T> last_w = Vec3<T>::Zero();  ///< last bias-corrected rate [rad/s] (held over a dropout)
  std::uint32_t decisions = 0;       ///< status bits of the last measurement interval
  bool mag_disturbed = false;        ///< the last interval's field failed the reference test
  bool initialised = false;
  bool heading_known = false;
};

/// What the offline smoother (run/offline.hpp, docs/offline.md) needs of each measurement
/// interval, beyond the state after it: the covariance prediction's terms, F = [[I, -G], [0, phi
/// I]] and Q = diag(q_att I, q_bias I), and the corrections the interval's measurements made.
/// Filled at the end of every interval while Qkf::setIntervalTap has one set.
template <typename T>
struct QkfIntervalTap {
  std::uint32_t count = 0;      ///< intervals ended since the tap was set
  Mat3<T> G = Mat3<T>::Zero();  ///< sum R dt over the interval [s]
  T q_att = T(0), phi = T(1), q_bias = T(0);
  Vec3<T> dx_att = Vec3<T>::Zero();   ///< [rad], navigation frame
  Vec3<T> dx_bias = Vec3<T>::Zero();  ///< [rad/s], body frame
  parts::KfMeasurementLog<T> log;     ///< the interval's measurements
};

template <typename T>
struct QkfDiagnostics {
  std::uint32_t flags = 0;
  /// Means of the normalised innovations squared since the start, per degree of freedom (the
  /// tilt update has 2, the heading 1), and their counts: a consistent filter's means are 1.
  T tilt_nis_mean = T(0), heading_nis_mean = T(0);
  std::uint32_t tilt_updates = 0, heading_updates = 0;
  bool rest = false;
  bool acc_rejected = false;
  bool mag_rejected = false;
  T tilt_weight = T(1);         ///< 1 / the factor on the tilt noise
  T heading_innovation = T(0);  ///< [rad]
  Vec3<T> mag_offset_b = Vec3<T>::Zero();
};

template <typename T>
class Qkf : public AZIMUTH_FILTER_BASE(Qkf) {
  AZIMUTH_FILTER_PREAMBLE(Qkf)

 public:
  using Coefficients = QkfCoefficients<T>;

  // Named constants of the composition (the parts hold their own).
  /// The Kalman filter and the measurements run on intervals of samples, at most this often
  /// [Hz]; the strapdown integration runs every sample. The measurements are averaged over each
  /// interval: for white noise a mean of k samples is the same information as the k samples.
  static constexpr T kMaxMeasurementRate = T(40);
  /// Initial tilt uncertainty [rad], and its floor while the low-pass warms up.
  static constexpr T kInitTiltSigma = deg2rad(T(10));
  /// A start of up to this long may be corrupt [s] (a sensor settling, a logger's first rows).
  static constexpr T kStartCorruptTime = T(0.1);
  /// Initial heading uncertainty with a magnetometer [rad]; without one, pi.
  static constexpr T kInitHeadingSigma = deg2rad(T(10));
  static constexpr T kUnknownSigma = kPi<T>;
  /// A clipped gyro may miss up to this fraction of its range.
  static constexpr T kSaturationExcess = T(1);
  /// Status bits that mark an event of one sample; the others describe a state that holds
  /// from one measurement interval to the next.
  static constexpr std::uint32_t kEventFlags = kStatusInitialised | kStatusMagNewField |
                                               kStatusTiltReacquired | kStatusHeadingReacquired |
                                               kStatusNumericalError | kStatusNotInitialised;
  /// The bias estimate is kept within this many bias sigmas per axis (beyond, a gyro bias is not
  /// credible: the state constraint of the Gauss-Markov model).
  static constexpr T kBiasBoundSigmas = T(5);
  /// Rest: a resting gyro reads at most this many bias sigmas (at least 2 deg/s) ...
  static constexpr T kRestBiasSigmas = T(3);
  static constexpr T kRestMinGyrThreshold = deg2rad(T(2));
  static constexpr T kRestAccThreshold = T(0.5);  ///< [m/s^2] ... and shakes less than this.
  /// Direction tolerances of the rest test: this many sigmas of the low-passed direction noise.
  static constexpr T kRestDirSigmas = T(6);

  std::uint32_t update(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b, T dt);

  const Quaternion<T>& quaternion() const { return state_.kf.q_nb; }
  const Vec3<T>& bias() const { return state_.kf.bias_b; }
  /// 1-sigma uncertainties [rad]: tilt (the larger horizontal axis), heading; bias [rad/s].
  T tiltSigma() const { return std::sqrt(std::max(state_.kf.A(0, 0), state_.kf.A(1, 1))); }
  T headingSigma() const { return std::sqrt(state_.kf.A(2, 2)); }
  Vec3<T> biasSigma() const { return state_.kf.C.diagonal().cwiseSqrt(); }
  const Coefficients& coefficients() const { return coeffs_; }
  /// Reports every measurement interval to `tap` (nullptr: none, the default): what the offline
  /// smoother needs. The tap must outlive its use. A firmware build defines
  /// AZIMUTH_NO_INTERVAL_TAP, which leaves the reporting out (172 bytes of Cortex-M4 flash).
  void setIntervalTap(QkfIntervalTap<T>* tap) { tap_ = tap; }

  /// Computes the rate-dependent coefficients for the sample period dt [s]. update() calls it on
  /// its own when the period changes.
  void setup(T dt);
  /// Seeds the sample clock with the sensor's nominal rate [Hz] (VQF likewise takes its sample
  /// time at construction): the coefficients are ready before the first update and the first
  /// samples' gaps are judged against this rate. Without it (or with 0) the rate is learnt from
  /// the dt of the first samples. The clock still follows the dt it is given.
  void setRate(T rate_hz) {
    if (!(rate_hz > T(0)) || !std::isfinite(rate_hz)) return;
    const T dt = T(1) / rate_hz;
    state_.clock.nominal = dt;
    state_.clock.coefficient_dt = dt;
    setup(dt);
  }
  /// FilterBase::setParams (refuses parameters out of range), then the coefficients.
  ParamCheck setParams(const Params& p) {
    const ParamCheck c = Base::setParams(p);
    if (c.ok() && coeffs_.ready) setup(coeffs_.dt);
    return c;
  }
  void reset() {
    renew(state_);
    diag_ = typename Base::Diagnostics();
    coeffs_.ready = false;
  }

 private:
  void initialise(const Vec3<T>& acc_b, const Vec3<T>& mag_b, bool use_mag);
  // The steps of update(), in order.
  std::uint32_t refuseImplausibleField(const Vec3<T>& mag_b, SampleUse<T>& use) const;
  std::uint32_t start(const Vec3<T>& acc_b, const Vec3<T>& mag_b, const SampleUse<T>& use,
                      std::uint32_t flags);
  std::uint32_t skip(T dt, std::uint32_t flags);
  std::uint32_t strapdown(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b,
                          const SampleUse<T>& use,
                          const typename parts::SampleClock<T>::Decision& clock, T dt);
  std::uint32_t sampleFlags(const SampleUse<T>& use) const;
  // The steps of measure(), at the end of an interval, in order.
  std::uint32_t measure();
  std::uint32_t predict();
  std::uint32_t restStep();
  std::uint32_t tiltStep();
  std::uint32_t fieldStep();
  std::uint32_t headingStep(const Vec3<T>& h_n);
  std::uint32_t commit();
  Coefficients coeffs_;
  QkfIntervalTap<T>* tap_ = nullptr;
};

// ---------------------------------------------------------------------------------------------

template <typename T>
void Qkf<T>::setup(T dt) {
  using namespace parts;
  const Params& p = params_;
  Coefficients& c = coeffs_;
  c.dt = dt;
  // ceil(rate / kMaxMeasurementRate), without the C library.
  const T per = T(1) / (dt * kMaxMeasurementRate) - T(1e-6);
  c.interval =
      std::max(1, static_cast<int>(per) + (per > static_cast<T>(static_cast<int>(per)) ? 1 : 0));
  const T di = dt * static_cast<T>(c.interval);
  c.interval_dt = di;
  // Bias: Gauss-Markov with variance bias_sigma^2 and random-walk intensity bias_drift^2, i.e.
  // correlation time tau_b = 2 sigma^2 / drift^2.
  if (p.bias_drift > T(0)) {
    const T tau_b = T(2) * p.bias_sigma * p.bias_sigma / (p.bias_drift * p.bias_drift);
    c.phi = fmath::exp(-di / tau_b);
    c.q_bias = p.bias_sigma * p.bias_sigma * (T(1) - c.phi * c.phi);
  } else {
    c.phi = T(1);
    c.q_bias = T(0);
  }
  // Rest: thresholds from the bias spread and the direction noise of the low-passed signals
  // (white noise of density N through a first-order low-pass of time constant tau has the
  // standard deviation N / sqrt(2 tau)).
  c.rest.p.gyr_threshold = std::max(kRestMinGyrThreshold, kRestBiasSigmas * p.bias_sigma);
  c.rest.p.acc_threshold = kRestAccThreshold;
  c.rest.p.min_time = p.rest_min_time;
  const T lp_sigma = T(1) / std::sqrt(T(2) * RestDetector<T>::kLowpassTau);
  c.rest.p.acc_dir_tolerance = kRestDirSigmas * p.acc_noise / kStandardGravity<T> * lp_sigma;
  c.rest.p.mag_dir_tolerance = kRestDirSigmas * p.mag_noise * lp_sigma;
  c.rest.c = RestDetector<T>::setup(di);
  c.tilt.p.lowpass_tau = p.acc_lowpass_tau;
  c.tilt.p.noise_density = p.acc_noise;
  c.tilt.p.robust = p.acc_rejection;
  c.tilt.p.max_reject_time = p.acc_max_reject_time;
  c.tilt.c = TiltMeasurement<T>::setup(c.tilt.p, di);
  c.mag.p.rejection = p.mag_rejection;
  c.mag.p.norm_threshold = p.mag_norm_threshold;
  c.mag.p.dip_threshold = p.mag_dip_threshold;
  c.mag.p.new_field_time = p.mag_new_field_time;
  c.mag.p.max_reject_time = p.mag_max_reject_time;
  c.mag.c = MagReference<T>::setup(di);
  c.heading.p.noise_density = p.mag_noise;
  c.heading.p.declination = p.declination;
  c.heading.p.error_scale = p.heading_error;
  c.heading.c = HeadingMeasurement<T>::setup(c.heading.p, di);
  c.noise.p.learn = p.learn_noise;
  c.noise.c = NoiseLevels<T>::setup(di);
  c.saturation.range = p.gyr_range;
  if (c.ready) TiltMeasurement<T>::adapt(c.tilt.c, state_.tilt);
  c.ready = true;
}

template <typename T>
void Qkf<T>::initialise(const Vec3<T>& acc_b, const Vec3<T>& mag_b, bool use_mag) {
  // Tilt from the accelerometer: the rotation taking the measured up onto n's up (0, 0, -1).
  Quaternion<T> q = shortestArc(Vec3<T>(acc_b.normalized()), Vec3<T>(T(0), T(0), T(-1)));
  bool heading = false;
  if (use_mag) {
    const Vec3<T> h = q.rotate(mag_b);
    if (h.x() * h.x() + h.y() * h.y() >
        kMinHorizontalFieldRatio<T> * kMinHorizontalFieldRatio<T> * h.squaredNorm()) {
      const T az = fastAtan2(h.y(), h.x());
      q = so3::lplus(q, Vec3<T>(T(0), T(0), params_.declination - az));
      heading = true;
    }
  }
  const T hs = heading ? kInitHeadingSigma : kUnknownSigma;
  state_.kf.reset(q.normalized(), kInitTiltSigma * kInitTiltSigma, hs * hs,
                  params_.bias_sigma * params_.bias_sigma);
  state_.heading_known = heading;
  state_.initialised = true;
}

template <typename T>
std::uint32_t Qkf<T>::update(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b,
                             T dt) {
  State& s = state_;
  SampleUse<T> use = checkSample(gyr_b, acc_b, mag_b, dt);
  std::uint32_t flags =
      (use.flags & ~std::uint32_t(kStatusBadDt)) | refuseImplausibleField(mag_b, use);
  const auto clock = parts::SampleClock<T>::update(s.clock, dt);
  if (!clock.valid && s.initialised && dt != T(0)) flags |= kStatusBadDt;
  if (clock.retune || !coeffs_.ready) setup(s.clock.nominal > T(0) ? s.clock.nominal : T(0.01));
  if (!s.initialised) return start(acc_b, mag_b, use, flags);
  if (!clock.valid) return skip(dt, flags);
  flags |= strapdown(gyr_b, acc_b, mag_b, use, clock, clock.step);
  if (s.interval.samples >= coeffs_.interval || s.interval.gap) {
    const std::uint32_t m = measure();
    flags |= m & kEventFlags;
    s.decisions = m & ~kEventFlags;
  }
  return this->finish(flags | sampleFlags(use));
}

/// A field far beyond the learnt norm is implausible (a reading of a broken sensor).
template <typename T>
std::uint32_t Qkf<T>::refuseImplausibleField(const Vec3<T>& mag_b, SampleUse<T>& use) const {
  const auto& ref = state_.mag;
  const T limit = PlausibleLimits<T>::kMaxMagFactor;
  if (!use.mag || !ref.known || mag_b.squaredNorm() <= limit * limit * ref.ref_norm * ref.ref_norm)
    return 0;
  use.mag = false;
  return kStatusMagMissing | kStatusImplausible;
}

/// The first usable accelerometer sample initialises the attitude.
template <typename T>
std::uint32_t Qkf<T>::start(const Vec3<T>& acc_b, const Vec3<T>& mag_b, const SampleUse<T>& use,
                            std::uint32_t flags) {
  if (!use.acc) return this->finish(flags | kStatusNotInitialised);
  initialise(acc_b, mag_b, use.mag);
  return this->finish(flags | kStatusInitialised |
                      (state_.heading_known ? 0u : std::uint32_t{kStatusHeadingUnknown}));
}

/// A dt that cannot be integrated over: no prediction; one too long to integrate over makes the
/// attitude be re-acquired from the sensors.
template <typename T>
std::uint32_t Qkf<T>::skip(T dt, std::uint32_t flags) {
  State& s = state_;
  if (dt > DtLimits<T>::kMax) {
    s.kf.resetTilt(kInitTiltSigma * kInitTiltSigma);
    s.kf.resetHeading(kUnknownSigma * kUnknownSigma);
    parts::TiltMeasurement<T>::restart(s.tilt);
    renew(s.rest);
    renew(s.interval);
    flags |= kStatusGap | kStatusTiltReacquired | kStatusHeadingReacquired;
  }
  if (!s.heading_known) flags |= kStatusHeadingUnknown;
  return this->finish(flags);
}

/// The strapdown step and what the sample adds to the interval. The attitude variance grows
/// with the gyro's noise, its scale error times |w|, and what the sample leaves unseen (a
/// clipped or missing gyro, a gap: parts/unseen_rotation.hpp).
template <typename T>
std::uint32_t Qkf<T>::strapdown(const Vec3<T>& gyr_b, const Vec3<T>& acc_b, const Vec3<T>& mag_b,
                                const SampleUse<T>& use,
                                const typename parts::SampleClock<T>::Decision& clock, T dt) {
  using namespace parts;
  State& s = state_;
  std::uint32_t flags = 0;
  Vec3<T> w = s.last_w;
  bool saturated = false, blind = !use.gyr;
  T blind_rate2 =
      UnseenRotation<T>::kUnknownRate * UnseenRotation<T>::kUnknownRate + w.squaredNorm();
  if (use.gyr) {
    saturated = GyroSaturation<T>::update(coeffs_.saturation, s.saturation, gyr_b);
    w = gyr_b - s.kf.bias_b;
    if (saturated) {
      const T range =
          coeffs_.saturation.range > T(0) ? coeffs_.saturation.range : s.saturation.learnt_range;
      blind = true;
      blind_rate2 = (kSaturationExcess * range) * (kSaturationExcess * range);
      flags |= kStatusGyrSaturated;
    }
  }
  // A gap: bridged over dt, or (a long one, reported a sample late) over the unseen time before
  // this sample's own dt.
  const bool gap = clock.gap;
  const bool long_gap = clock.unseen > T(0);
  const T gap_time = long_gap ? clock.unseen : dt;
  const auto unseen =
      UnseenRotation<T>::update(s.unseen, blind, blind_rate2, gap, w.squaredNorm(), gap_time);
  MeasurementInterval<T>& iv = s.interval;
  iv.blind = iv.blind || unseen.blind;
  iv.restart = iv.restart || unseen.restart;
  Vec3<T> w_step = w;
  if (gap) {
    iv.gap = true;
    flags |= kStatusGap;
    // Over a gap the rate is known at both ends only: the trapezoid of the two, for as long as a
    // rate keeps (UnseenRotation::rotationTime), is the best guess of the rotation: exact at a
    // constant rate over a short gap; over a long one no rate is extrapolated beyond its memory.
    // A long gap's unseen time and this sample's own dt turn about the same axis: one rotation.
    const T bridge = UnseenRotation<T>::rotationTime(gap_time) + (long_gap ? dt : T(0));
    w_step = T(0.5) * (w + s.last_w) * (bridge / dt);
  }
  const Mat3<T> R = s.kf.integrate(w_step, dt);
  s.last_w = w;
  const T n2 = params_.gyr_noise * params_.gyr_noise +
               params_.gyr_scale_noise * params_.gyr_scale_noise * w.squaredNorm();
  iv.add(R, dt, n2 * dt, unseen.extra_var, use.gyr && !saturated ? &gyr_b : nullptr,
         use.acc ? &acc_b : nullptr, use.mag ? &mag_b : nullptr, s.rest.acc_lp);
  return flags;
}

/// The decisions of the last interval hold for every sample until the next one. A sample shows
/// the tilt (heading) update when its own accelerometer (magnetometer) reading goes into the
/// interval's measurement and the last interval did not reject that sensor.
template <typename T>
std::uint32_t Qkf<T>::sampleFlags(const SampleUse<T>& use) const {
  std::uint32_t sticky =
      state_.decisions & ~std::uint32_t(kStatusTiltUpdate | kStatusHeadingUpdate);
  if (!use.acc) sticky &= ~std::uint32_t(kStatusAccRejected | kStatusRest | kStatusAccUnusable);
  if (!(use.mag && use.acc))
    sticky &= ~std::uint32_t(kStatusMagRejected | kStatusMagUnusable | kStatusHardIron);
  if (use.acc && !(sticky & (kStatusAccRejected | kStatusAccUnusable))) sticky |= kStatusTiltUpdate;
  if (use.mag && use.acc && !(sticky & (kStatusMagRejected | kStatusMagUnusable)))
    sticky |= kStatusHeadingUpdate;
  if (!state_.heading_known) sticky |= kStatusHeadingUnknown;
  return sticky;
}

template <typename T>
std::uint32_t Qkf<T>::measure() {
  diag_.rest = diag_.acc_rejected = diag_.mag_rejected = false;
  diag_.tilt_weight = T(1);
#ifndef AZIMUTH_NO_INTERVAL_TAP
  state_.kf.log = tap_ ? &tap_->log : nullptr;
  if (tap_) tap_->log.n = 0;
#endif
  std::uint32_t flags = predict();
  flags |= restStep();
  flags |= tiltStep();
  flags |= fieldStep();
#ifndef AZIMUTH_NO_INTERVAL_TAP
  if (tap_) {
    const auto& kf = state_.kf;
    QkfIntervalTap<T>& t = *tap_;
    ++t.count;
    t.G = state_.interval.G;
    t.q_att = state_.interval.q_att;
    t.phi = coeffs_.phi;
    t.q_bias = coeffs_.q_bias;
    t.dx_att = kf.dx_att;
    t.dx_bias = kf.dx_bias;
  }
#endif
  return flags | commit();
}

/// The covariance prediction over the interval, and what its gaps and restarts forget.
template <typename T>
std::uint32_t Qkf<T>::predict() {
  State& s = state_;
  auto& iv = s.interval;
  // The gyro's noise at the level learnt (parts/noise_levels.hpp); what gaps and a blind gyro
  // left unknown as it is.
  iv.q_att = s.noise.beta() * iv.q_gyro + iv.q_unseen;
  s.kf.predictCovariance(iv.G, iv.q_att, coeffs_.phi, coeffs_.q_bias);
  if (iv.restart) parts::TiltMeasurement<T>::restart(s.tilt);
  if (iv.restart && iv.gap) parts::MagReference<T>::forget(s.mag);  // the field was not seen
  s.kf.capAttitudeVariance(kUnknownSigma * kUnknownSigma);
  if (iv.gap || iv.restart) renew(s.rest);
  return 0;
}

/// Rest: a bias measurement (parts/rest_gate.hpp).
template <typename T>
std::uint32_t Qkf<T>::restStep() {
  State& s = state_;
  const auto& iv = s.interval;
  if (!(params_.rest_detection && iv.fullAcc() && iv.rest_usable && !iv.gap)) {
    if (!iv.rest_usable || iv.gap) s.rest.time = T(0);
    return 0;
  }
  const auto r =
      parts::RestGate<T>::update(coeffs_.rest.p, coeffs_.rest.c, s.rest, iv, s.mag_disturbed,
                                 params_.gyr_noise, Vec3<T>(s.kf.bias_b + s.kf.dx_bias), s.kf.C);
  std::uint32_t flags = 0;
  if (r.rest) {
    diag_.rest = true;
    flags |= kStatusRest;
  }
  for (int i = 0; i < r.count; ++i)
    if (!s.kf.biasUpdate(r.axis[i], r.z[i], r.r[i])) flags |= kStatusNumericalError;
  return flags;
}

/// Tilt: the low-passed specific force (parts/tilt_measurement.hpp).
template <typename T>
std::uint32_t Qkf<T>::tiltStep() {
  using parts::TiltMeasurement;
  State& s = state_;
  const auto& iv = s.interval;
  if (!(iv.acc_dt > T(0))) return 0;
  const T di = iv.dt;
  std::uint32_t flags = 0;
  const T tilt_var = T(0.5) * (s.kf.A(0, 0) + s.kf.A(1, 1));
  const auto t = TiltMeasurement<T>::update(coeffs_.tilt.p, coeffs_.tilt.c, s.tilt,
                                            Vec3<T>(iv.acc_n / iv.acc_dt), iv.G, tilt_var, di);
  if (t.lost) {
    s.kf.resetTilt(kInitTiltSigma * kInitTiltSigma);
    flags |= kStatusTiltReacquired;
  }
  if (t.warming_up) {
    // The first kStartCorruptTime of samples may be corrupt; the warm-up low-pass weighs them
    // (T_c / t)^2 at time t (parts/tilt_measurement.hpp): the tilt, and the heading measured
    // with it, keep that share of the initial uncertainty.
    const T ratio = kStartCorruptTime / std::max(kStartCorruptTime, s.tilt.elapsed);
    const T share = ratio * ratio;
    const T floor = kInitTiltSigma * kInitTiltSigma * share * share;
    for (int i = 0; i < 3; ++i) s.kf.A(i, i) = std::max(s.kf.A(i, i), floor);
  }
  diag_.tilt_weight = t.weight;
  if (t.rejected) {
    diag_.acc_rejected = true;
    flags |= kStatusAccRejected;
  }
  if (!t.usable) return t.rejected ? flags : flags | kStatusAccUnusable;
  // Tilt innovations of an interval the gyro was blind in are no evidence of a bias; at rest the
  // rest measurement already holds what they tell of it (the tilt drifts with the same gyro
  // noise whose mean the rest measures: fusing both counts it twice). VQF also switches its
  // bias estimate from the motion to the rest measurement at rest.
  // The low-passed vector averages the attitude of the last lowpass_tau or so, which has
  // random-walked with the gyro's noise since: an error of the measurement of the present
  // attitude of variance q tau, correlated over tau, white-equivalent to 2 q tau^2 / dt.
  const T tau =
      t.warming_up ? s.tilt.elapsed * TiltMeasurement<T>::kWarmupSlope : params_.acc_lowpass_tau;
  const T q_rate = iv.q_att / di;  // [rad^2/s], as predict() used it
  const T r_lag = T(2) * q_rate * tau * tau / di;
  if (!s.kf.tiltUpdate(t.y(0), t.y(1), t.J, t.r * (coeffs_.interval_dt / di) + r_lag,
                       t.learn_bias && !iv.blind && !diag_.rest))
    return flags | kStatusNumericalError;
  // The innovation's own variance: the low-passed white noise (N^2 / 2 tau), the linear
  // acceleration the norm shows, the attitude's random walk over the low-pass's memory (q tau).
  const T r_own =
      (t.r - t.r_excess) * coeffs_.interval_dt / (T(2) * tau) + t.r_excess + q_rate * tau;
  const T nis =
      parts::NoiseLevels<T>::tilt(coeffs_.noise.p, coeffs_.noise.c, s.noise, T(0.5) * s.kf.tilt_nis,
                                  t.y.squaredNorm(), tilt_var + r_own);
  ++diag_.tilt_updates;
  diag_.tilt_nis_mean += (nis - diag_.tilt_nis_mean) / static_cast<T>(diag_.tilt_updates);
  return flags | kStatusTiltUpdate;
}

/// The magnetic field: reference and disturbance (parts/mag_reference.hpp), hard iron
/// (parts/hard_iron_gate.hpp), then the heading.
template <typename T>
std::uint32_t Qkf<T>::fieldStep() {
  using namespace parts;
  State& s = state_;
  const auto& iv = s.interval;
  if (!(iv.mag_dt > T(0))) return 0;
  const T di = iv.dt;
  std::uint32_t flags = 0;
  const Vec3<T> h_raw = iv.mag_n / iv.mag_dt;
  const Vec3<T> h_n =
      s.hard_iron.in_use ? Vec3<T>(h_raw - (iv.G_mag * s.hard_iron.offset_b) / iv.mag_dt) : h_raw;
  const auto m = MagReference<T>::update(coeffs_.mag.p, coeffs_.mag.c, s.mag, h_n, s.last_w.norm(),
                                         tiltSigma(), di);
  if (m.new_field) flags |= kStatusMagNewField;
  if (params_.hard_iron) {
    HardIronGate<T>::update(s.hard_iron, coeffs_.mag.p, s.mag, coeffs_.mag.c.k_cur, h_raw, iv.mag_b,
                            m.disturbed, s.mag_disturbed, tiltSigma(), di);
    if (s.hard_iron.in_use) flags |= kStatusHardIron;
    diag_.mag_offset_b = s.hard_iron.offset_b;
  }
  s.mag_disturbed = m.disturbed;
  if (!m.disturbed) return flags | headingStep(h_n);
  diag_.mag_rejected = true;
  return flags | kStatusMagRejected;
}

/// The heading: the tilt-compensated field azimuth (parts/heading_measurement.hpp).
template <typename T>
std::uint32_t Qkf<T>::headingStep(const Vec3<T>& h_n) {
  State& s = state_;
  const auto& iv = s.interval;
  std::uint32_t flags = 0;
  const auto& kf = s.kf;
  const auto h = parts::HeadingMeasurement<T>::update(
      coeffs_.heading.p, coeffs_.heading.c, s.heading, h_n,
      [&kf](T hx, T hy) { return kf.headingVariance(hx, hy); }, s.mag.clean_time, iv.dt);
  if (h.lost) {
    s.kf.resetHeading(kInitHeadingSigma * kInitHeadingSigma);
    flags |= kStatusHeadingReacquired;
  }
  diag_.heading_innovation = h.y;
  if (!h.usable) return flags | kStatusMagUnusable;
  const T r =
      h.r * (coeffs_.interval_dt * iv.mag_dt > T(0) ? coeffs_.interval_dt / iv.mag_dt : T(1));
  if (!s.kf.headingUpdate(h.y, h.hx, h.hy, r)) return flags | kStatusNumericalError;
  const T nis = parts::NoiseLevels<T>::heading(coeffs_.noise.p, coeffs_.noise.c, s.noise,
                                               s.kf.last_y, s.kf.last_s);
  ++diag_.heading_updates;
  diag_.heading_nis_mean += (nis - diag_.heading_nis_mean) / static_cast<T>(diag_.heading_updates);
  s.heading_known = true;
  return flags | kStatusHeadingUpdate;
}

/// Applies the interval's corrections; the tilt low-pass's memory turns with the estimate. A
/// broken state is never propagated: the filter starts again from the next usable sample.
template <typename T>
std::uint32_t Qkf<T>::commit() {
  State& s = state_;
  parts::TiltMeasurement<T>::rotate(coeffs_.tilt.p, s.tilt,
                                    s.kf.commit(kBiasBoundSigmas * params_.bias_sigma));
  renew(s.interval);
  if (s.kf.healthy()) return 0;
  reset();
  return kStatusNumericalError | kStatusNotInitialised;
}

extern template class Qkf<float>;
extern template class Qkf<double>;

}  // namespace azimuth
