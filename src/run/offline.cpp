#include "azimuth/run/offline.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <stdexcept>

#include "azimuth/core/filters/qkf.hpp"
#include "azimuth/core/math/linalg.hpp"
#include "azimuth/core/status.hpp"

namespace azimuth::run {

namespace {

constexpr std::uint8_t kMaskMag = 1, kMaskAcc = 2, kBackMag = 4, kBackAcc = 8;

/// Events after which the smoothing does not reach back, so that the intervals before and after
/// are smoothed apart: the covariance was reset (a re-acquisition, a restart). A switch of the
/// hard-iron offset cuts too (forward()); a new reference field cuts the heading only (smooth()).
constexpr std::uint32_t kCutEvents = kStatusInitialised | kStatusNotInitialised |
                                     kStatusTiltReacquired | kStatusHeadingReacquired |
                                     kStatusNumericalError;

/// The readings as given (raw), kept for the passes: the time in double, the readings in float
/// (24 bits: more than a MEMS sensor's 16; the smoother's qkf passes see them as the online filter
/// does to 6e-8 of each).
struct Reading {
  double t;
  float gyr[3], acc[3], mag[3];
};

/// One row of the smoothed pass: its attitude, status and the interval it lies in (the index of
/// the interval end at or after it; the number of intervals after the last one).
struct Row {
  double q[4];  ///< q_nb, NED (NaN: no attitude)
  std::uint32_t status;
  std::uint32_t knot;
};

/// One interval's end. The smoother's own Kalman filter re-solves qkf's linearised problem about
/// qkf's trajectory (every measurement with its full gain, docs/offline.md); its states are
/// corrections of qkf's: xi relative to qkf's prediction for the interval end, so that qkf's own
/// estimate there is dx. After the backward pass, P holds the smoothed covariance and delta the
/// smoothed correction of xi. Covariances and corrections in float: they are small quantities,
/// and a float's 7 digits are more than they need.
struct Knot {
  std::uint32_t row;
  float A[6], B[9], C[6];  ///< P = [[A, B], [B^T, C]]; A, C symmetric: xx, yy, zz, xy, xz, yz
  float xi[6];             ///< the re-solved estimate, relative to qkf's prediction
  float dx[6];             ///< qkf's corrections of the interval (its estimate, likewise)
  float c[6];              ///< the re-solved filter's correction at this end (xi less prediction)
  float delta[6];          ///< the smoothed correction of xi
  float b[3];              ///< qkf's bias after the interval [rad/s]
  float G[9];              ///< sum R dt of the interval [s]
  float q_att, phi, q_bias;
  bool cut;  ///< the interval began or ended with a reset: not smoothed across
  /// qkf took a new field for its reference in the interval: the heading and the bias it teaches
  /// are not smoothed across (the headings after it are of another reference); the tilt is.
  bool new_field;
};

void packSym(const Mat3<double>& M, float* p) {
  const double v[6] = {M(0, 0), M(1, 1), M(2, 2), M(0, 1), M(0, 2), M(1, 2)};
  for (int i = 0; i < 6; ++i) p[i] = static_cast<float>(v[i]);
}
Mat3<double> unpackSym(const float* p) {
  Mat3<double> M;
  M << p[0], p[3], p[4], p[3], p[1], p[5], p[4], p[5], p[2];
  return M;
}
void pack(const Mat3<double>& M, float* p) {
  for (int i = 0; i < 9; ++i) p[i] = static_cast<float>(M(i / 3, i % 3));
}
Mat3<double> unpack(const float* p) {
  Mat3<double> M;
  for (int i = 0; i < 9; ++i) M(i / 3, i % 3) = p[i];
  return M;
}
Vec3<double> vec3(const float* v) {
  return Vec3<double>(v[0], v[1], v[2]);
}
void put(const Vec3<double>& x, float* v) {
  for (int i = 0; i < 3; ++i) v[i] = static_cast<float>(x[i]);
}
Mat6 covariance(const Knot& k) {
  Mat6 P;
  const Mat3<double> B = unpack(k.B);
  P << unpackSym(k.A), B, B.transpose(), unpackSym(k.C);
  return P;
}
void setCovariance(Knot& k, const Mat6& P) {
  const Mat6 S = 0.5 * (P + P.transpose());
  packSym(S.topLeftCorner<3, 3>(), k.A);
  pack(S.topRightCorner<3, 3>(), k.B);
  packSym(S.bottomRightCorner<3, 3>(), k.C);
}
Vec6 vec6(const float* v) {
  Vec6 x;
  for (int i = 0; i < 6; ++i) x[i] = v[i];
  return x;
}
void put6(const Vec6& x, float* v) {
  for (int i = 0; i < 6; ++i) v[i] = static_cast<float>(x[i]);
}
Mat6 transition(const Knot& k) {
  Mat6 F = Mat6::Identity();
  F.topRightCorner<3, 3>() = -unpack(k.G);
  F.bottomRightCorner<3, 3>() *= k.phi;
  return F;
}
Mat6 processNoise(const Knot& k) {
  Vec6 q;
  q << Vec3<double>::Constant(k.q_att), Vec3<double>::Constant(k.q_bias);
  return q.asDiagonal();
}

/// The re-solved filter's step into interval end `k` from the one before (posterior P, estimate
/// relative to qkf's estimate there `a`): the prediction, then every logged measurement of the
/// interval with its full gain, but the heading (tilt) measurements when `withheld` has kMaskMag
/// (kMaskAcc). Sets k.xi, k.c and P.
void resolveStep(Knot& k, const parts::KfMeasurementLog<double>& log, const Vec6& a, Mat6& P,
                 std::uint8_t withheld) {
  const Mat6 F = transition(k);
  const Vec6 pred = F * a;
  Vec6 x = pred;
  P = F * P * F.transpose() + processNoise(k);
  for (int m = 0; m < log.n; ++m) {
    Vec6 h;
    for (int i = 0; i < 6; ++i) h[i] = log.h[m][i];
    // The three kinds of measurement (parts/attitude_kf.hpp): heading h = (hx, hy, 1 | 0),
    // tilt (1, 0, 0 | J) or (0, 1, 0 | J), rest (0 | u).
    const bool heading = h[2] != 0, tilt = !heading && (h[0] != 0 || h[1] != 0);
    if ((heading && (withheld & kMaskMag)) || (tilt && (withheld & kMaskAcc))) continue;
    const Vec6 u = P * h;
    const double s = h.dot(u) + log.r[m];
    if (!(s > 0)) continue;
    x += u * ((log.y[m] - h.dot(x)) / s);
    P -= u * u.transpose() / s;
    P = 0.5 * (P + P.transpose());
  }
  put6(x, k.xi);
  put6(Vec6(x - pred), k.c);
}

/// The smoother's step on one stored interval end (rtsStep on its unpacked terms).
void smoothStep(Knot& k, const Knot& next) {
  Vec6 delta;
  Mat6 Ps;
  if (!rtsStep(covariance(k), transition(next), processNoise(next), vec6(next.c), vec6(next.delta),
               covariance(next), delta, Ps))
    return;  // delta 0, P^s = P: the re-solved filter's estimate
  put6(delta, k.delta);
  setCovariance(k, Ps);
}

}  // namespace

bool rtsStep(const Mat6& P, const Mat6& F, const Mat6& Q, const Vec6& dx_next,
             const Vec6& delta_next, const Mat6& Ps_next, Vec6& delta, Mat6& Ps) {
  Mat6 Pm = F * P * F.transpose() + Q;
  Pm = 0.5 * (Pm + Pm.transpose());
  Mat6 Ct = F * P;  // (P F^T)^T, solved in place: Pm^-1 F P = C^T
  delta.setZero();
  Ps = P;
  if (!choleskySolve(Pm, Ct)) return false;
  const Mat6 C = Ct.transpose();
  delta = C * (dx_next + delta_next);
  Ps = P + C * (Ps_next - Pm) * C.transpose();
  Ps = 0.5 * (Ps + Ps.transpose());
  return true;
}

const std::size_t Smoother::kBytesPerRow = sizeof(Reading) + sizeof(Row) + 1;
const std::size_t Smoother::kBytesPerInterval = sizeof(Knot);

struct Smoother::Impl {
  Qkf<double>::Params params;
  FuseOptions options;
  SmootherOptions so;
  // Deques: they grow without copying (a vector's doubling would hold twice a long recording).
  std::deque<Reading> in;
  std::deque<Row> rows;
  std::deque<Knot> knots;
  std::deque<std::uint8_t> mask;
  FuseSummary sum;

  void readings(std::size_t k, Vec3<double>& g, Vec3<double>& a, Vec3<double>& m) const {
    const Reading& r = in[k];
    g = Vec3<double>(r.gyr[0], r.gyr[1], r.gyr[2]);
    a = Vec3<double>(r.acc[0], r.acc[1], r.acc[2]);
    m = Vec3<double>(r.mag[0], r.mag[1], r.mag[2]);
    prepareReadings(options, g, a, m);
  }
  double dt(std::size_t k) const {
    if (k == 0) return 0.0;
    return options.rate_hz > 0 ? 1.0 / options.rate_hz : in[k].t - in[k - 1].t;
  }
  void decideForward(SmootherSummary& ss);
  void forward();
  void decideBackward(SmootherSummary& ss);
  void smooth(SmootherSummary& ss);
  void output(std::size_t k, FusedRow& row) const;
};

/// The decisions of qkf run forward: the rows it rejects the field or the accelerometer of.
void Smoother::Impl::decideForward(SmootherSummary& ss) {
  Qkf<double> f(params);
  for (std::size_t k = 0; k < in.size(); ++k) {
    Vec3<double> g, a, m;
    readings(k, g, a, m);
    const std::uint32_t st = f.update(g, a, m, dt(k));
    ss.mag_rejected_forward += (st & kStatusMagRejected) != 0;
    ss.acc_rejected_forward += (st & kStatusAccRejected) != 0;
    if (st & kStatusMagRejected) mask[k] |= kMaskMag;
    if (st & kStatusAccRejected) mask[k] |= kMaskAcc;
  }
}

/// The forward pass: qkf over the rows, keeping each row's attitude, and at each interval's end
/// its state and the re-solved filter's step (without the measurements withheld).
void Smoother::Impl::forward() {
  Qkf<double> f(params);
  QkfIntervalTap<double> tap;
  f.setIntervalTap(&tap);
  rows.resize(in.size());
  knots.clear();
  sum = FuseSummary{};
  std::uint32_t seen = 0, events = 0;
  bool new_field = false;
  Mat6 P = Mat6::Zero();    // the re-solved filter's covariance at the last interval end
  Vec6 rel = Vec6::Zero();  // and its estimate relative to qkf's there
  const auto& clock = f.state().clock;
  for (std::size_t k = 0; k < in.size(); ++k) {
    Vec3<double> g, a, m;
    readings(k, g, a, m);
    const std::uint32_t st = f.update(g, a, m, dt(k));
    Row& r = rows[k];
    const Quaternion<double> q =
        st & kStatusNotInitialised ? Quaternion<double>(std::nan(""), 0, 0, 0) : f.quaternion();
    r.q[0] = q.w, r.q[1] = q.x, r.q[2] = q.y, r.q[3] = q.z;
    r.status = st;
    r.knot = static_cast<std::uint32_t>(knots.size());
    events |= st & kCutEvents;
    new_field = new_field || (st & kStatusMagNewField);
    // The hard-iron offset switched on or off: the fields measured on either side are corrected
    // differently, and a wrong offset would bend the headings before it.
    if (k > 0 && ((st ^ rows[k - 1].status) & kStatusHardIron)) events |= kStatusHardIron;
    if ((st & kStatusGap) && clock.nominal > 0) {
      ++sum.gaps;
      sum.gap_s += clock.last_gap;
      sum.lost_rows += std::max(0L, std::lround(clock.last_gap / clock.nominal));
    }
    if (tap.count == seen) continue;
    seen = tap.count;
    const auto& kf = f.state().kf;
    Knot n{};
    n.row = static_cast<std::uint32_t>(k);
    Vec6 dx;
    dx << tap.dx_att, tap.dx_bias;
    put6(dx, n.dx);
    put(kf.bias_b, n.b);
    pack(tap.G, n.G);
    n.q_att = static_cast<float>(tap.q_att);
    n.phi = static_cast<float>(tap.phi);
    n.q_bias = static_cast<float>(tap.q_bias);
    n.cut = events != 0 || knots.empty();
    n.new_field = new_field;
    new_field = false;
    events = 0;
    if (n.cut) {  // a segment starts: the re-solved filter takes qkf's estimate and covariance
      P << kf.A, kf.B, kf.B.transpose(), kf.C;
      put6(dx, n.xi);
    } else {
      resolveStep(n, tap.log, rel, P, mask.empty() ? 0 : mask[k]);
    }
    rel = vec6(n.xi) - dx;
    setCovariance(n, P);
    knots.push_back(n);
  }
  sum.period_s = options.rate_hz > 0 ? 1.0 / options.rate_hz : clock.nominal;
}

/// The decisions with hindsight: qkf over the recording reversed in time (row k follows row
/// k + 1 after dt = t[k + 1] - t[k], turned by the negated rate of that interval, which the
/// forward pass read at row k + 1); a stretch it rejects is withheld where it meets one the
/// forward pass rejected.
void Smoother::Impl::decideBackward(SmootherSummary& ss) {
  Qkf<double> f(params);
  Vec3<double> g_next = Vec3<double>::Zero();
  for (std::size_t i = in.size(); i-- > 0;) {
    Vec3<double> g, a, m;
    readings(i, g, a, m);
    const bool last = i + 1 == in.size();
    const Vec3<double> w = last ? Vec3<double>(-g) : Vec3<double>(-g_next);
    const std::uint32_t st = f.update(w, a, m, last ? 0.0 : dt(i + 1));
    g_next = g;
    ss.mag_rejected_backward += (st & kStatusMagRejected) != 0;
    ss.acc_rejected_backward += (st & kStatusAccRejected) != 0;
    if (st & kStatusMagRejected) mask[i] |= kBackMag;
    if (st & kStatusAccRejected) mask[i] |= kBackAcc;
  }
  // A rejection the reversed pass saw is kept where it meets one of the forward pass: the
  // disturbance's start, which the forward pass could only see begin after it had. One the
  // forward pass never made is not taken up (each pass judges the field against what it learnt
  // before, and the two learn in different orders).
  for (const auto& [back, fwd] : {std::pair{kBackMag, kMaskMag}, std::pair{kBackAcc, kMaskAcc}}) {
    std::size_t k = 0;
    while (k < mask.size()) {
      if (!(mask[k] & back)) {
        ++k;
        continue;
      }
      std::size_t e = k;
      bool meets = false;
      for (; e < mask.size() && (mask[e] & back); ++e) meets = meets || (mask[e] & fwd);
      if (meets)
        for (std::size_t i = k; i < e; ++i) mask[i] |= fwd;
      k = e;
    }
  }
  for (std::uint8_t& x : mask) x &= kMaskMag | kMaskAcc;
}

/// The backward pass of the smoother over the interval ends.
void Smoother::Impl::smooth(SmootherSummary& ss) {
  ss.intervals = static_cast<long>(knots.size());
  ss.cuts = 0;
  for (std::size_t j = knots.size(); j-- > 1;) {
    Knot& k = knots[j - 1];
    const Knot& next = knots[j];
    if (next.cut) {
      ++ss.cuts;
      continue;
    }
    const Mat6 P = covariance(k);
    smoothStep(k, next);
    if (next.new_field) {
      Mat6 Ps = covariance(k);
      for (int i = 2; i < 6; ++i) {
        k.delta[i] = 0;
        Ps.row(i) = P.row(i);
        Ps.col(i) = P.col(i);
      }
      setCovariance(k, Ps);
    }
  }
}

/// Row k of the smoothed pass: its forward attitude and bias with the smoothed correction of the
/// interval it lies in, interpolated in time between the interval's two ends along the strapdown
/// path (the correction of the interval's start, and that of its end before its measurements).
void Smoother::Impl::output(std::size_t k, FusedRow& row) const {
  const Row& r = rows[k];
  Vec3<double> g, a, m;
  readings(k, g, a, m);
  row.status = r.status;
  // Withheld with hindsight: rejected, as the status says of the smoothed estimate.
  const std::uint8_t w = mask.empty() ? 0 : mask[k];
  if ((w & kMaskMag) && (row.status & kStatusHeadingUpdate))
    row.status = (row.status & ~std::uint32_t(kStatusHeadingUpdate)) | kStatusMagRejected;
  if ((w & kMaskAcc) && (row.status & kStatusTiltUpdate))
    row.status = (row.status & ~std::uint32_t(kStatusTiltUpdate)) | kStatusAccRejected;
  // The smoothed correction of qkf's estimate after interval end i, and of its prediction for i.
  const auto ofEstimate = [&](std::size_t i) {
    return Vec6(vec6(knots[i].xi) + vec6(knots[i].delta) - vec6(knots[i].dx));
  };
  const auto ofPrediction = [&](std::size_t i) {
    return Vec6(vec6(knots[i].xi) + vec6(knots[i].delta));
  };
  Vec6 d = Vec6::Zero();
  Vec3<double> bias = Vec3<double>::Zero();
  Mat3<double> P = Mat3<double>::Zero();
  const std::size_t j = r.knot;
  if (j >= knots.size()) {  // after the last interval's end: on qkf's path from there
    if (!knots.empty()) {
      d = ofEstimate(knots.size() - 1);
      bias = vec3(knots.back().b);
      P = unpackSym(knots.back().A);
    }
  } else if (knots[j].row == k) {
    d = ofEstimate(j);
    bias = vec3(knots[j].b);
    P = unpackSym(knots[j].A);
  } else if (j == 0) {  // before the first end: on qkf's path to it
    d = ofPrediction(0);
    bias = vec3(knots[0].b) - vec3(knots[0].dx + 3);
    P = unpackSym(knots[0].A);
  } else {
    const Knot &start = knots[j - 1], &end = knots[j];
    bias = vec3(start.b);
    P = unpackSym(start.A);
    if (!end.cut) {  // along qkf's path from one end to the next
      const double t0 = in[start.row].t, t1 = in[end.row].t;
      const double f = t1 > t0 ? std::clamp((in[k].t - t0) / (t1 - t0), 0.0, 1.0) : 1.0;
      const Vec6 d0 = ofEstimate(j - 1);
      d.head<3>() = (1 - f) * d0.head<3>() + f * ofPrediction(j).head<3>();
      d.tail<3>() = d0.tail<3>();
      P = (1 - f) * P + f * unpackSym(end.A);
    }
  }
  const Vec3<double> d_att = d.head<3>(), d_bias = d.tail<3>();
  const Quaternion<double> q(r.q[0], r.q[1], r.q[2], r.q[3]);
  const Quaternion<double> qs =
      std::isfinite(r.q[0])
          ? so3::lplus(q, d_att).normalized()
          : Quaternion<double>(std::nan(""), std::nan(""), std::nan(""), std::nan(""));
  fillAttitude(row, qs, a, options, options.outputs | options.computed);
  row.gyr_bias_b = bias + d_bias;
  // No interval ended (a recording shorter than one), or no attitude on this row: no covariance.
  if (knots.empty() || !std::isfinite(r.q[0])) P.setConstant(std::nan(""));
  row.tilt_sigma = std::sqrt(std::max(P(0, 0), P(1, 1)));
  row.heading_sigma = std::sqrt(P(2, 2));
  const Knot& kb = j < knots.size() ? knots[j] : (knots.empty() ? Knot{} : knots.back());
  row.bias_sigma_b = knots.empty() ? Vec3<double>::Constant(std::nan(""))
                                   : Vec3<double>(unpackSym(kb.C).diagonal().cwiseSqrt());
  row.hard_iron_b = Vec3<double>::Constant(std::nan(""));
}

Smoother::Smoother(const AnyFilter& filter, const FuseOptions& options, const SmootherOptions& so)
    : impl_(std::make_unique<Impl>()) {
  if (filter.name() != "qkf" && filter.name() != "qkf-offline")
    throw std::invalid_argument("filter '" + filter.name() +
                                "' cannot be smoothed (--offline): only qkf keeps the covariance "
                                "the smoother needs");
  for (const auto& [name, value] : filter.parameters()) {
    const ParamCheck c = setParam(impl_->params, name.c_str(), value);
    if (!c.ok()) throw std::invalid_argument("qkf parameter '" + name + "' refused");
  }
  impl_->options = options;
  impl_->so = so;
}

Smoother::~Smoother() = default;

std::size_t Smoother::size() const {
  return impl_->in.size();
}

bool Smoother::intervalEnd(std::size_t k) const {
  const Impl& m = *impl_;
  const std::size_t j = m.rows.at(k).knot;
  return j < m.knots.size() && m.knots[j].row == k;
}

Mat6 Smoother::smoothedCovariance(std::size_t k) const {
  const Impl& m = *impl_;
  if (m.knots.empty()) return Mat6::Constant(std::nan(""));
  const std::size_t j = std::min<std::size_t>(m.rows.at(k).knot, m.knots.size() - 1);
  return covariance(m.knots[j]);
}

void Smoother::add(const io::ImuSample& s) {
  Reading r;
  r.t = s.t;
  for (int i = 0; i < 3; ++i) {
    r.gyr[i] = static_cast<float>(s.gyr_b[i]);
    r.acc[i] = static_cast<float>(s.acc_b[i]);
    r.mag[i] = static_cast<float>(s.mag_b[i]);
  }
  impl_->in.push_back(r);
}

FuseSummary Smoother::run(const std::function<void(std::size_t, const FusedRow&)>& sink) {
  Impl& m = *impl_;
  ss_ = SmootherSummary{};
  m.mask.assign(m.so.hindsight ? m.in.size() : 0, 0);
  if (m.so.hindsight) {
    m.decideForward(ss_);
    m.decideBackward(ss_);
    for (const std::uint8_t x : m.mask) {
      ss_.mag_withheld += (x & kMaskMag) != 0;
      ss_.acc_withheld += (x & kMaskAcc) != 0;
    }
  }
  m.forward();
  m.smooth(ss_);
  FuseSummary sum = m.sum;
  io::ImuSample s;
  for (std::size_t k = 0; k < m.in.size(); ++k) {
    FusedRow row;
    m.output(k, row);
    countStatus(sum, row.status);
    const Reading& r = m.in[k];
    s.t = r.t;
    s.gyr_b = Vec3<double>(r.gyr[0], r.gyr[1], r.gyr[2]);
    s.acc_b = Vec3<double>(r.acc[0], r.acc[1], r.acc[2]);
    s.mag_b = Vec3<double>(r.mag[0], r.mag[1], r.mag[2]);
    row.in = &s;
    sink(k, row);
  }
  return sum;
}

FuseSummary smoothStream(io::ImuCsvReader& in, const AnyFilter& filter, const FuseOptions& options,
                         const std::function<void(const FusedRow&)>& sink) {
  Smoother sm(filter, options);
  std::vector<io::ImuSample> samples;
  io::ImuSample s;
  while (in.next(s)) {
    samples.push_back(s);
    sm.add(s);
  }
  FuseSummary sum = sm.run([&](std::size_t k, const FusedRow& r) {
    FusedRow row = r;
    row.in = &samples[k];
    sink(row);
  });
  sum.has_mag = in.hasMag() && !options.ignore_mag;
  sum.mag_scale = options.mag_scale;
  return sum;
}

}  // namespace azimuth::run
