// The offline smoother (`qkf-offline`, run::Smoother) on simulated data with an exact reference:
// its covariance means what it says (NEES against the chi-square band), it is never less certain
// than the online filter, and on each fault of issue 25's list (a 2 s dropout, 20 corrupt first
// rows, a 1 s magnetometer glitch, a lasting change of the field) it is nowhere worse than the
// online filter it smooths.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "azimuth/core/math/so3.hpp"
#include "azimuth/core/status.hpp"
#include "azimuth/eval/metrics.hpp"
#include "azimuth/run/any_filter.hpp"
#include "azimuth/run/fuse.hpp"
#include "azimuth/run/offline.hpp"
#include "support/synthetic.hpp"

using namespace azimuth;

namespace {
using V = Vec3<double>;

synth::SyntheticConfig config(double duration, double rate = 100) {
  return synth::typicalMems(duration, rate);
}

// Edits a sample: (index, time, gyr, acc, mag) -> keep the row?
using Edit = std::function<bool(size_t, double, V&, V&, V&)>;

std::vector<io::ImuSample> samples(const std::vector<synth::SyntheticSample>& xs,
                                   const Edit& edit = {}) {
  std::vector<io::ImuSample> out;
  for (size_t k = 0; k < xs.size(); ++k) {
    io::ImuSample s;
    s.t = xs[k].t;
    s.gyr_b = xs[k].gyr_b;
    s.acc_b = xs[k].acc_b;
    s.mag_b = xs[k].mag_b;
    if (edit && !edit(k, s.t, s.gyr_b, s.acc_b, s.mag_b)) continue;
    s.line = static_cast<long>(k);  // the truth's index
    out.push_back(s);
  }
  return out;
}

struct Pass {
  std::vector<run::FusedRow> rows;
  std::vector<long> truth;  // index into xs
};

Pass online(const std::vector<io::ImuSample>& in, const std::map<std::string, double>& p = {}) {
  auto f = run::makeFilter("qkf", p);
  run::FuseOptions o;
  o.computed = run::kOutAll;
  run::Fuser fuser(*f, o);
  Pass r;
  for (const auto& s : in) {
    r.rows.push_back(fuser.next(s));
    r.truth.push_back(s.line);
  }
  return r;
}

Pass offline(const std::vector<io::ImuSample>& in, const std::map<std::string, double>& p = {},
             run::Smoother** keep = nullptr, run::SmootherOptions so = {}) {
  static std::unique_ptr<run::Smoother> kept;
  auto f = run::makeFilter("qkf-offline", p);
  run::FuseOptions o;
  o.computed = run::kOutAll;
  kept = std::make_unique<run::Smoother>(*f, o, so);
  for (const auto& s : in) kept->add(s);
  Pass r;
  kept->run([&](std::size_t k, const run::FusedRow& row) {
    r.rows.push_back(row);
    r.truth.push_back(in[k].line);
  });
  if (keep) *keep = kept.get();
  return r;
}

/// RMS of the total error [deg] over the rows with t in [t0, t1).
double rms(const Pass& r, const std::vector<synth::SyntheticSample>& xs, double t0 = 0,
           double t1 = 1e300) {
  double s = 0;
  long n = 0;
  for (size_t k = 0; k < r.rows.size(); ++k) {
    const auto& x = xs[static_cast<size_t>(r.truth[k])];
    if (x.t < t0 || x.t >= t1 || !r.rows[k].q_nb.allFinite()) continue;
    const double e = eval::orientationError(r.rows[k].q_nb, x.q_nb).total;
    s += e * e;
    ++n;
  }
  return n ? rad2deg(std::sqrt(s / static_cast<double>(n))) : std::nan("");
}
}  // namespace

// With the sensors the filter's model describes (as DefaultFilter.CovarianceIsConsistentNeesAndNis
// sets it up), the smoothed error's NEES over the 6 states, averaged over Monte-Carlo runs, lies
// in the two-sided 95 % chi-square band at times through the recording, its last second included
// (where the smoother is the filter); and every row's smoothed sigmas are at most the online
// filter's. (Over the first 20 s, while qkf converges, its low-passed tilt measurement carries
// its own start-up errors, which the smoother takes for white noise: at 10 s the smoothed NEES
// is about 100, a systematic 0.09 deg tilt error against a 0.01 deg sigma; docs/offline.md.)
TEST(OfflineSmoother, CovarianceIsConsistentAndNeverAboveTheOnlineFilters) {
  const int runs = 24;
  const std::vector<double> times = {30, 90, 150, 210, 270, 329};
  const std::map<std::string, double> model = {{"heading_error_deg", 0.0},
                                               {"acc_rejection", 0.0},
                                               {"gyr_scale_noise", 0.0},
                                               {"bias_drift_deg", 0.0}};
  std::vector<double> per_time(times.size(), 0.0);
  double worst_ratio = 0;
  for (int seed = 1; seed <= runs; ++seed) {
    auto c = config(times.back() + 1);
    c.seed = static_cast<unsigned>(seed);
    const auto xs = synth::simulate(synth::smoothRotation(40, 40, 30), c);
    const auto in = samples(xs);
    run::Smoother* sm = nullptr;
    const Pass off = offline(in, model, &sm);
    const Pass on = online(in, model);
    size_t slot = 0;
    for (size_t k = 0; k < off.rows.size(); ++k) {
      const auto& r = off.rows[k];
      if (xs[k].t > 1 && on.rows[k].tilt_sigma > 0) {
        worst_ratio = std::max(worst_ratio, r.tilt_sigma / on.rows[k].tilt_sigma);
        worst_ratio = std::max(worst_ratio, r.heading_sigma / on.rows[k].heading_sigma);
      }
      if (slot < times.size() && xs[k].t >= times[slot] && sm->intervalEnd(k)) {
        Eigen::Matrix<double, 6, 1> x;
        x << so3::lminus(xs[k].q_nb, r.q_nb), V(c.gyr_bias - r.gyr_bias_b);
        per_time[slot] += x.dot(sm->smoothedCovariance(k).ldlt().solve(x)) / runs;
        ++slot;
      }
    }
  }
  double mean = 0;
  for (size_t i = 0; i < times.size(); ++i) {
    std::printf("smoothed NEES at %.0f s: %.2f\n", times[i], per_time[i]);
    mean += per_time[i] / static_cast<double>(times.size());
    EXPECT_LT(per_time[i], 7.46 * 1.3) << times[i];  // single instants: wider
    EXPECT_GT(per_time[i], 4.69 / 1.3) << times[i];
  }
  // Mean of 24 chi-square(6) / 24, i.e. chi2(144) / 24: the 95 % band is [4.69, 7.46].
  EXPECT_GT(mean, 4.69);
  EXPECT_LT(mean, 7.46);
  std::printf("largest smoothed / online sigma: %.4f\n", worst_ratio);
  EXPECT_LE(worst_ratio, 1.0 + 1e-3);
}

// Each fault of issue 25's list, against the online filter over the same rows: the smoothed RMS
// error is at most the online one over the whole recording and over the stretch of the fault and
// the seconds after it. A lasting change of the field is the next test.
TEST(OfflineSmoother, NoWorseThanOnlineOnEachFault) {
  auto c = config(120);
  const auto xs = synth::simulate(synth::smoothRotation(40, 40, 30), c);
  struct Fault {
    const char* name;
    Edit edit;
    double t0, t1;  // the fault and the seconds after it
  };
  const std::vector<Fault> faults = {
      {"2 s dropout", [](size_t, double t, V&, V&, V&) { return !(t >= 50 && t < 52); }, 50, 57},
      {"20 corrupt first rows",
       [](size_t k, double, V&, V& a, V& m) {
         if (k < 20) {
           a *= 3.0;
           m *= 0.2;
         }
         return true;
       },
       0, 10},
      {"1 s magnetometer glitch",
       [](size_t, double t, V&, V&, V& m) {
         if (t >= 60 && t < 61) m += V(30, -20, 10);
         return true;
       },
       60, 65},
  };
  for (const auto& f : faults) {
    const auto in = samples(xs, f.edit);
    const Pass on = online(in), off = offline(in);
    const double all_on = rms(on, xs), all_off = rms(off, xs);
    const double near_on = rms(on, xs, f.t0, f.t1), near_off = rms(off, xs, f.t0, f.t1);
    std::printf("%-30s whole %.3f -> %.3f deg, %.0f-%.0f s %.3f -> %.3f deg\n", f.name, all_on,
                all_off, f.t0, f.t1, near_on, near_off);
    EXPECT_LE(all_off, all_on) << f.name;
    EXPECT_LE(near_off, near_on) << f.name;
  }
}

// A lasting change of the field (another place's, 20 % stronger and turned by 14 deg): qkf
// rejects it, then after 20 s of turning takes it for its new reference (MAG_NEW_FIELD) and turns
// to the new north. Before that the smoother is at most the online error (the headings after the
// new reference do not reach back across it); after it both follow the new north, the smoother
// sooner (docs/offline.md: a known limit, as the new north is where the magnetometer says it is).
TEST(OfflineSmoother, ALastingChangeOfTheFieldDoesNotReachBack) {
  auto c = config(120);
  const auto xs = synth::simulate(synth::smoothRotation(40, 40, 30), c);
  const auto in = samples(xs, [&xs](size_t k, double t, V&, V&, V& m) {
    if (t >= 70) m += xs[k].q_nb.conjugate().rotate(V(6, 8, 10));  // [uT, NED], for good
    return true;
  });
  const Pass on = online(in), off = offline(in);
  double accepted = 0;
  for (size_t k = 0; k < on.rows.size() && accepted == 0; ++k)
    if (on.rows[k].status & kStatusMagNewField) accepted = xs[static_cast<size_t>(on.truth[k])].t;
  std::printf("new field accepted at %.2f s\n", accepted);
  ASSERT_GT(accepted, 75.0);
  for (double t0 = 0; t0 + 5 <= accepted; t0 += 5) {
    const double e_on = rms(on, xs, t0, t0 + 5), e_off = rms(off, xs, t0, t0 + 5);
    EXPECT_LE(e_off, std::max(e_on, 0.07)) << t0;  // 0.07 deg: the noise floor of 5 s
  }
  const double after_on = rms(on, xs, accepted + 15, 120),
               after_off = rms(off, xs, accepted + 15, 120);
  std::printf("from %.0f s: online %.2f, smoothed %.2f deg (the new north)\n", accepted + 15,
              after_on, after_off);
  EXPECT_NEAR(after_off, after_on, 1.5);
}

// Hindsight: a field disturbed from 40 s to 60 s (a magnet passing), which the online filter
// rejects only once it has seen it begin. The rejection the reversed pass adds covers the
// disturbance's start; without hindsight the smoother uses those rows.
TEST(OfflineSmoother, HindsightRejectsTheStartOfADisturbance) {
  auto c = config(100);
  const auto xs = synth::simulate(synth::smoothRotation(40, 40, 30), c);
  const auto in = samples(xs, [&xs](size_t k, double t, V&, V&, V& m) {
    const V h_n = V(15, -10, 5) * std::min(1.0, (t - 40) / 2.0);  // [uT, NED], fading in over 2 s
    if (t >= 40 && t < 60) m += xs[k].q_nb.conjugate().rotate(h_n);
    return true;
  });
  run::Smoother* sm = nullptr;
  const Pass with = offline(in, {}, &sm);
  const auto summary = sm->smootherSummary();
  const Pass without = offline(in, {}, nullptr, run::SmootherOptions{false});
  const Pass on = online(in);
  std::printf("rejected rows: forward %ld, reversed %ld, withheld %ld\n",
              summary.mag_rejected_forward, summary.mag_rejected_backward, summary.mag_withheld);
  EXPECT_GT(summary.mag_withheld, summary.mag_rejected_forward);
  const double e_with = rms(with, xs, 38, 65), e_without = rms(without, xs, 38, 65),
               e_on = rms(on, xs, 38, 65);
  std::printf("around the disturbance: online %.3f, smoothed %.3f, with hindsight %.3f deg\n", e_on,
              e_without, e_with);
  EXPECT_LE(e_with, e_without);
  EXPECT_LE(e_with, e_on);
}
