// The tilt measurement and acceleration handling (heap-free).
//
// The accelerometer measures specific force f_b = R^T (a_n - g_n): gravity plus the linear
// acceleration a_n. Rotated into the navigation frame and low-passed there (second-order
// Butterworth, time constant lowpass_tau), the linear acceleration averages out, because velocity
// is bounded: whatever speeds the body up slows it down again. The low-passed vector should point
// up; the rotation that makes it do so is the tilt innovation y. Its noise has the sensor noise's
// density at low frequencies (the low-pass has unit gain there) and less above its cut-off, so the
// white-noise variance r = N_a^2 / (dt |f|^2) per sample (f the low-passed vector, about g) is a
// bound the filter can rely on (docs/qkf.md).
//
// What the low-pass cannot average out (a vehicle speeding up, a long turn) shows as innovations
// beyond their expected spread s^2 = P_tilt + r + error_scale^2 per axis (error_scale: the residual
// linear acceleration after the low-pass that motion normally leaves, as an angle). Their weight is
// reduced as by a Cauchy likelihood (r grows by 1 + |y|^2 / (kRobustScale^2 2 s^2)). An innovation
// beyond kRejectSigmas of the spread is either an acceleration or an error of the filter's own
// tilt, and the norm of the low-passed vector tells which: over an interval in which velocity
// returns, the vertical acceleration averages to zero, so the low-passed specific force has the
// norm of gravity (learnt, g_ref, so that a scale error of the sensor does not matter) whatever the
// motion, unless a sustained acceleration adds to it (1 m/s^2 adds 0.5 %). Beyond kNormTolerance
// of g_ref it is an acceleration: the sample is rejected; it neither moves the tilt nor, like any
// sample whose weight is reduced more than kBiasLearnFactor, teaches the bias (a sustained
// acceleration would otherwise be learnt as gyro bias). Rejection has a bounded life: after
// max_reject_time of it (net of kForgiveRate per second accepted since) the acceleration is taken
// for gravity. Within kNormTolerance the filter's tilt is wrong: after kConfirmTime it forgets
// its tilt (lost) and re-acquires it.
//
// The low-pass lags: the low-passed vector shows the attitude error of the last few seconds, not
// of this instant, so an error of the gyro bias e, which has turned into attitude error at the
// rate R e since, shows up as y = (d + J e)_xy with J = sum_j h_j sum_(i>j) R_i dt_i = S - LP(S)
// (h the low-pass's weights, S the running sum of R dt). J is computed without S (which grows
// without bound) by a recursion on the interval's increment G = sum R dt (docs/qkf.md):
// Butterworth J = (1 - b0) G - s1, s1 <- a1 J - (b2 - a2) G + s2, s2 <- a2 J; warm-up
// J <- (1 - k) (J + G) for a first-order low-pass of gain k.
//
// Start-up (warm-up): for the first lowpass_tau / kWarmupSlope seconds a first-order low-pass
// whose time constant grows with the elapsed time t (kWarmupSlope t, at least kWarmupTau) takes
// the Butterworth's place, and no weight is reduced. A sample taken at time s then weighs about
// (s / t)^(1 / kWarmupSlope) at time t, so that a few corrupt first samples fade within a
// fraction of a second instead of steering the low-pass for several of its time constants; the
// filter keeps its tilt uncertain meanwhile (warming_up) and follows. The Butterworth then starts
// from the warm-up's output. restart() begins a new warm-up (after a gap).
#pragma once

#include "azimuth/core/math/lowpass.hpp"

namespace azimuth::parts {

template <typename T>
struct TiltMeasurement {
  static constexpr T kRobustScale = T(3);
  static constexpr T kRejectSigmas = T(4);
  static constexpr T kBiasLearnFactor = T(1.5);
  static constexpr T kNormTolerance = T(0.003);
  static constexpr T kConfirmTime = T(0.5);  ///< [s]
  static constexpr T kNormTau = T(30);       ///< [s] learning of g_ref
  static constexpr T kForgiveRate = T(0.5);  ///< [s of rejection per s accepted]
  static constexpr T kWarmupTau = T(0.05);   ///< [s]
  static constexpr T kWarmupSlope = T(0.5);  ///< warm-up time constant per second elapsed
  /// Below this fraction of g the low-passed specific force has no direction (free fall).
  static constexpr T kMinGravityFraction = T(0.5);
  static constexpr T kSeriesCos = T(0.999);

  struct Params {
    T lowpass_tau = T(2);           ///< [s]; 0 = the raw accelerometer
    T noise_density = T(0.003);     ///< N_a [m/s^2/sqrt(Hz)]
    bool robust = true;             ///< weight reduction and bounded rejection
    T error_scale = deg2rad(T(1));  ///< [rad] residual linear acceleration after the low-pass
    T max_reject_time = T(20);      ///< [s] of rejection, then the tilt is re-acquired
  };
  struct Coefficients {
    Butterworth2Coefficients<T> lp;
    T k_norm = T(0);     ///< gain of the g_ref learning
    T noise_var = T(0);  ///< N_a^2 / dt [m^2/s^4]
    T dt = T(0);
  };
  struct State {
    Butterworth2State<T> lp;
    Vec3<T> warm = Vec3<T>::Zero();  ///< the warm-up low-pass's output [m/s^2]
    T elapsed = T(0);                ///< since the (re)start [s]
    T g_ref = T(0);                  ///< learnt norm of the low-passed specific force [m/s^2]
    Eigen::Matrix<T, 2, 3> J = Eigen::Matrix<T, 2, 3>::Zero();  ///< lag Jacobian (rows x, y) [s]
    Eigen::Matrix<T, 2, 3> js1 = Eigen::Matrix<T, 2, 3>::Zero(),
                           js2 = Eigen::Matrix<T, 2, 3>::Zero();
    Eigen::Matrix<T, 2, 3> J_pending = Eigen::Matrix<T, 2, 3>::Zero();  ///< lag handed over [s]
    T error_time = T(0);  ///< large innovations with the norm of gravity [s]
    T reject_time = T(0);
    bool started = false, warm_done = false;
  };
  struct Decision {
    bool usable = false;     ///< y and r are a measurement
    bool rejected = false;   ///< beyond kRejectSigmas: not fused
    bool learn_bias = true;  ///< clean enough to teach the bias
    bool lost = false;       ///< rejected too long: forget the tilt
    bool warming_up = false;
    Eigen::Matrix<T, 2, 1> y = Eigen::Matrix<T, 2, 1>::Zero();  ///< (d + J e)_xy [rad]
    Eigen::Matrix<T, 2, 3> J = Eigen::Matrix<T, 2, 3>::Zero();  ///< bias columns of H [s]
    T r = T(0);                                                 ///< variance per axis [rad^2]
    T r_excess = T(0);  ///< of it, the linear acceleration the low-passed norm shows [rad^2]
    T weight = T(1);    ///< 1 / the factor on r
  };

  static Coefficients setup(const Params& p, T dt) {
    Coefficients c;
    if (p.lowpass_tau > T(0)) c.lp = Butterworth2Coefficients<T>::make(p.lowpass_tau, dt);
    c.noise_var = p.noise_density * p.noise_density / dt;
    c.dt = dt;
    c.k_norm = T(1) - fmath::exp(-dt / kNormTau);
    return c;
  }
  /// The coefficients changed (a new sample period): restart the Butterworth from its output.
  static void adapt(const Coefficients& c, State& s) {
    if (s.warm_done) s.lp.reset(c.lp, s.lp.y);
  }
  static void restart(State& s) {
    s.J.setZero();
    s.J_pending.setZero();
    s.js1.setZero();
    s.js2.setZero();
    s.started = s.warm_done = false;
    s.elapsed = T(0);
    s.reject_time = s.error_time = T(0);
  }
  static bool warmingUp(const Params& p, const State& s) {
    return p.lowpass_tau > T(0) && !s.warm_done;
  }

  /// acc_n = R(q) f_b [m/s^2], the specific force in n with the current attitude (the interval's
  /// mean); G = sum R dt [s] over the interval; tilt_var the filter's tilt variance (mean of the
  /// two horizontal axes) [rad^2]; dt [s].
  AZIMUTH_INLINE static Decision update(const Params& p, const Coefficients& c, State& s,
                                        const Vec3<T>& acc_n, const Mat3<T>& G, T tilt_var, T dt) {
    Decision d;
    d.warming_up = warmingUp(p, s);
    const Vec3<T> f = lowpass(p, c, s, acc_n, G, dt);
    d.J = s.J;
    s.started = true;
    s.elapsed += dt;
    const T n2 = f.squaredNorm();
    const T g2 = kStandardGravity<T> * kStandardGravity<T>;
    if (!(n2 > kMinGravityFraction * kMinGravityFraction * g2)) return d;
    const T inv_n = innovation(c, f, n2, d);
    // The warm-up follows the accelerometer closely; what it sees is no evidence of a bias.
    d.learn_bias = !d.warming_up;
    const T norm = T(1) / inv_n;
    if (!(s.g_ref > T(0))) s.g_ref = norm;
    // A low-passed vector whose norm is not gravity's still holds that much linear acceleration,
    // and about as much across it: a per-axis variance the measurement cannot be better than.
    const T excess = (norm - s.g_ref) / s.g_ref;
    d.r_excess = excess * excess;
    d.r += d.r_excess;
    if (d.warming_up) {
      s.g_ref = norm;
      return d;
    }
    judge(p, c, s, norm, tilt_var, dt, d);
    return d;
  }

 private:
  /// The low-passed specific force: the warm-up's first-order low-pass, then the Butterworth;
  /// the lag Jacobian J follows each (see the file's comment).
  AZIMUTH_INLINE static Vec3<T> lowpass(const Params& p, const Coefficients& c, State& s,
                                        const Vec3<T>& acc_n, const Mat3<T>& G, T dt) {
    const Eigen::Matrix<T, 2, 3> Gh = G.template topRows<2>();
    if (warmingUp(p, s)) {
      if (!s.started) {  // the low-pass starts at this sample: no lag yet
        s.warm = acc_n;
        s.J.setZero();
      } else {
        const T k = std::min(T(1), dt / std::max(kWarmupTau, s.elapsed * kWarmupSlope));
        s.warm += k * (acc_n - s.warm);
        s.J = (T(1) - k) * (s.J + Gh);
      }
      const Vec3<T> f = s.warm;
      if (s.elapsed * kWarmupSlope >= p.lowpass_tau) {
        // The Butterworth starts from the warm-up's output as if its whole past had been that,
        // so its lag is the warm-up's: in steady state at that past, plus the step from it to
        // the present, J, which its first step takes as an increment.
        s.lp.reset(c.lp, s.warm);
        s.js1.setZero();
        s.js2.setZero();
        s.J_pending = s.J;
        s.warm_done = true;
      }
      return f;
    }
    if (!(p.lowpass_tau > T(0))) return acc_n;
    const Vec3<T> f = s.lp.filter(c.lp, acc_n);
    const Eigen::Matrix<T, 2, 3> inc = Gh + s.J_pending;
    s.J_pending.setZero();
    const Eigen::Matrix<T, 2, 3> J = (T(1) - c.lp.b0) * inc - s.js1;
    s.js1 = c.lp.a1 * J - (c.lp.b2 - c.lp.a2) * inc + s.js2;
    s.js2 = c.lp.a2 * J;
    s.J = J;
    return f;
  }

  /// The rotation taking f's direction onto up (y) and its white-noise variance (r); returns
  /// 1 / |f| (n2 = |f|^2).
  AZIMUTH_INLINE static T innovation(const Coefficients& c, const Vec3<T>& f, T n2, Decision& d) {
    const T inv_n = T(1) / std::sqrt(n2);
    const Vec3<T> u = f * inv_n;
    // Rotation taking u onto up = (0, 0, -1): axis u x up = (-u_y, u_x, 0), angle acos(-u_z).
    const T sn = std::sqrt(u.x() * u.x() + u.y() * u.y());
    // Below kSeriesCos's angle (2.6 deg), angle / sin(angle) = 1 + sin^2 / 6 to 1e-7.
    const T scale = (-u.z() > kSeriesCos) ? T(1) + sn * sn / T(6)
                                          : (sn > T(0) ? fastAtan2(sn, -u.z()) / sn : T(1));
    d.y << -u.y() * scale, u.x() * scale;
    d.r = c.noise_var * inv_n * inv_n;
    d.usable = true;
    return inv_n;
  }

  /// The robust weight, rejection of a sustained acceleration and the lost tilt (bounded lives),
  /// and the learning of g_ref while the innovation is small.
  AZIMUTH_INLINE static void judge(const Params& p, const Coefficients& c, State& s, T norm,
                                   T tilt_var, T dt, Decision& d) {
    bool large = false;
    if (p.robust) {
      const T spread2 = T(2) * (tilt_var + d.r + p.error_scale * p.error_scale);
      const T y2 = d.y.squaredNorm();
      const T w = T(1) + y2 / (kRobustScale * kRobustScale * spread2);
      d.weight = T(1) / w;
      d.r *= w;
      d.learn_bias = w < kBiasLearnFactor;
      large = y2 > kRejectSigmas * kRejectSigmas * spread2;
    }
    const bool accelerating = std::fabs(norm - s.g_ref) > kNormTolerance * s.g_ref;
    if (large && accelerating) {
      d.rejected = true;
      d.usable = false;
      s.reject_time += dt;
      if (s.reject_time > p.max_reject_time) {
        d.lost = true;
        s.reject_time = T(0);
      }
    } else {
      s.reject_time = std::max(T(0), s.reject_time - kForgiveRate * dt);
    }
    if (large && !accelerating) {
      s.error_time += dt;
      if (s.error_time > kConfirmTime) {
        d.lost = true;
        s.error_time = T(0);
      }
    } else {
      s.error_time = T(0);
    }
    if (!large) s.g_ref += c.k_norm * (norm - s.g_ref);
  }

 public:
  /// The filter turned its attitude by the small rotation vector d_n [rad]: turn the low-pass's
  /// memory with it, so that it keeps holding the specific force in the corrected frame.
  static void rotate(const Params& p, State& s, const Vec3<T>& d_n) {
    if (warmingUp(p, s))
      s.warm += d_n.cross(s.warm);
    else if (p.lowpass_tau > T(0))
      s.lp.rotateSmall(d_n);
  }
};

}  // namespace azimuth::parts
