// The q-KF over the real BROAD recordings (../shared/data/broad). Skipped, saying so, when the
// data is not present (set AZIMUTH_BROAD_DIR to point elsewhere).
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "azimuth/core/math/frames.hpp"
#include "azimuth/core/math/so3.hpp"
#include "azimuth/core/status.hpp"
#include "azimuth/eval/report.hpp"
#include "azimuth/run/fuse.hpp"

namespace fs = std::filesystem;
using namespace azimuth;

namespace {
fs::path broadDir() {
  const char* env = std::getenv("AZIMUTH_BROAD_DIR");
  return env ? fs::path(env) : fs::path(AZIMUTH_BROAD_DIR);
}
/// AZIMUTH_BROAD_TRIALS=N limits the tests to the first N recordings (the sanitizer tier runs
/// two); the assertions on the means over all trials then do not apply.
std::size_t trialLimit() {
  const char* env = std::getenv("AZIMUTH_BROAD_TRIALS");
  return env ? static_cast<std::size_t>(std::strtoul(env, nullptr, 10)) : 0;
}
std::vector<fs::path> trials() {
  std::vector<fs::path> out;
  const fs::path d = broadDir();
  if (!fs::is_directory(d)) return out;
  for (const auto& e : fs::directory_iterator(d))
    if (e.path().string().size() > 7 &&
        e.path().string().substr(e.path().string().size() - 7) == ".csv.gz")
      out.push_back(e.path());
  std::sort(out.begin(), out.end());
  if (trialLimit() > 0 && out.size() > trialLimit()) out.resize(trialLimit());
  return out;
}
}  // namespace

// The path a user runs (`azimuth fuse --frame enu`, run::fuseStream with the default filter) on
// every recording: every row finite and initialised, and each trial scored against its ENU
// reference within 1 deg of VQF's published figure for that trial (a frame or sign error, NED
// for ENU or q for q^-1, gives 90-180 deg), the mean below VQF's published mean.
TEST(Broad, FuseEnuRunsOnEveryRecordingAndScores) {
  const auto files = trials();
  if (files.empty()) GTEST_SKIP() << "BROAD data not found at " << broadDir() << ": skipped";
  EXPECT_EQ(files.size(), trialLimit() > 0 ? std::min<std::size_t>(trialLimit(), 20) : 20u);
  const auto baselines = eval::loadBaselines((broadDir() / "baselines.csv").string());
  const auto& vqf = baselines.at("vqf");
  double sum_total = 0, sum_vqf = 0;
  for (const auto& file : files) {
    io::ImuCsvReader in(file.string());
    ASSERT_TRUE(in.hasMag());
    ASSERT_TRUE(in.hasReference());
    auto filter = run::makeFilter("qkf");
    run::FuseOptions opt;
    opt.frame = NavFrame::kEnu;
    eval::ErrorStats stats;
    long non_finite = 0;
    const auto sum = run::fuseStream(in, *filter, opt, [&](const run::FusedRow& r) {
      if (!r.q_nb.allFinite()) ++non_finite;
      if (r.in->movement && r.in->has_ref) stats.add(eval::orientationError(r.q_nb, r.in->q_ref));
    });
    EXPECT_EQ(non_finite, 0) << file;
    EXPECT_GT(sum.rows, 40000) << file;
    EXPECT_EQ(sum.not_initialised, 0) << file;
    const auto e = stats.rmse();
    const std::string trial = eval::trialName(file.string());
    ASSERT_EQ(vqf.count(trial), 1u) << trial;
    const double published = vqf.at(trial).total;
    std::printf("%-48s total %6.2f heading %6.2f inclination %6.2f deg (VQF published %.2f)\n",
                file.filename().string().c_str(), rad2deg(e.total), rad2deg(e.heading),
                rad2deg(e.inclination), published);
    EXPECT_LT(rad2deg(e.total), published + 1.0) << trial;
    sum_total += rad2deg(e.total);
    sum_vqf += published;
  }
  if (trialLimit() > 0) return;
  EXPECT_LT(sum_total, sum_vqf) << "mean total above VQF's published mean";
}

TEST(Broad, EvalOfEveryFilterAgreesWithThePublishedBaselines) {
  const auto files = trials();
  if (files.empty()) GTEST_SKIP() << "BROAD data not found at " << broadDir() << ": skipped";
  std::vector<std::string> paths;
  for (const auto& f : files) paths.push_back(f.string());
  std::vector<eval::FilterSpec> specs;
  for (const char* n : {"qkf", "qkf-paper", "ekf", "cf", "madgwick", "mahony"})
    specs.push_back(eval::parseFilterSpec(n));
  eval::EvalOptions o;
  o.rate_hz = 2000.0 / 7.0;
  const auto results = eval::evaluate(paths, specs, o);
  const auto baselines = eval::loadBaselines((broadDir() / "baselines.csv").string());
  const auto means = eval::groupMeans(results, {}, baselines);
  std::map<std::string, eval::OrientationError> mean;
  for (const auto& m : means) mean[m.filter + (m.baseline ? "*" : "")] = m.rmse;
  for (const auto& [k, v] : mean)
    std::printf("%-10s total %5.2f heading %5.2f inclination %5.2f deg\n", k.c_str(),
                rad2deg(v.total), rad2deg(v.heading), rad2deg(v.inclination));
  // No recording more than 1 deg worse than VQF's (measured: at most 0.59 deg, trial 04).
  const auto& vqf = baselines.at("vqf");
  for (const auto& r : results) {
    if (r.filter != "qkf" || !vqf.count(r.trial)) continue;
    EXPECT_LT(rad2deg(r.rmse.total), vqf.at(r.trial).total + 1.0) << r.trial;  // [deg]
  }
  if (trialLimit() > 0) {
    std::printf("AZIMUTH_BROAD_TRIALS=%zu: per-trial checks only\n", trialLimit());
    return;
  }
  // Same algorithms and parameters as published (Madgwick beta 0.12, Mahony Kp 0.74, Ki 0.0012):
  // means within 0.5 deg (our Madgwick fixes the field-reference factor of two).
  EXPECT_NEAR(rad2deg(mean["madgwick"].total), rad2deg(mean["madgwick*"].total), 0.5);
  EXPECT_NEAR(rad2deg(mean["mahony"].total), rad2deg(mean["mahony*"].total), 0.5);
  // The paper's ranking: its q-KF beats the EKF (whose magnetometer also tilts it).
  EXPECT_LT(mean["qkf-paper"].total, mean["ekf"].total);
  // The default filter far ahead of the paper's q-KF and ahead of the best published filter,
  // VQF, on total and heading; its inclination within 0.1 deg of VQF's.
  EXPECT_LT(mean["qkf"].total, 0.5 * mean["qkf-paper"].total);
  EXPECT_LT(mean["qkf"].total, mean["vqf*"].total);
  EXPECT_LT(mean["qkf"].heading, mean["vqf*"].heading);
  EXPECT_LT(rad2deg(mean["qkf"].inclination), rad2deg(mean["vqf*"].inclination) + 0.1);
  // The tuning protocol (splits.csv): defaults are tuned on half 1 and the zoo; on half 2, the
  // half they are validated on, the mean of the three errors beats VQF's published one.
  const auto split = eval::loadSplit((broadDir() / "splits.csv").string());
  double ours = 0, theirs = 0;
  int n2 = 0;
  for (const auto& r : results) {
    const auto it = split.find(r.trial);
    if (r.filter != "qkf" || it == split.end() || it->second.front() != "half 2") continue;
    const auto& v = vqf.at(r.trial);
    ours += rad2deg(r.rmse.total + r.rmse.heading + r.rmse.inclination) / 3;
    theirs += (v.total + v.heading + v.inclination) / 3;  // published in deg
    ++n2;
  }
  EXPECT_EQ(n2, 10);
  std::printf("half 2 (out-of-sample): mean of total, heading, inclination %.2f deg (VQF %.2f)\n",
              ours / n2, theirs / n2);
  EXPECT_LT(ours, theirs);
}

// A start-up that corrupt samples cannot poison, on real data: trial 02 with its first two
// accelerometer rows replaced by a reading 37 deg off the vertical. After 3 s the tilt equals the
// clean run's to 1 deg (the clean run's accuracy is the test above's).
TEST(Broad, CorruptFirstAccelerometerRowsFadeWithinThreeSeconds) {
  const auto files = trials();
  if (files.empty()) GTEST_SKIP() << "BROAD data not found at " << broadDir() << ": skipped";
  const fs::path file = files.size() > 1 ? files[1] : files[0];  // 02_undisturbed_slow_rotation_B
  std::vector<io::ImuSample> xs;
  {
    io::ImuCsvReader in(file.string());
    io::ImuSample s;
    while (in.next(s)) xs.push_back(s);
  }
  ASSERT_GT(xs.size(), 3000u);
  auto clean = run::makeFilter("qkf");
  auto bad = run::makeFilter("qkf");
  const Vec3<double> up_n(0, 0, -1);
  double worst_after_3s = 0, first_error = 0;
  for (std::size_t k = 0; k < xs.size(); ++k) {
    const auto& s = xs[k];
    const double dt = k == 0 ? 1.0 / 286.0 : s.t - xs[k - 1].t;
    Vec3<double> acc = s.acc_b;
    if (k < 2) acc = so3::exp<double>(Vec3<double>(deg2rad(37.0), 0, 0)).rotate(s.acc_b);
    clean->update(s.gyr_b, s.acc_b, s.mag_b, dt);
    bad->update(s.gyr_b, acc, s.mag_b, dt);
    // Angle between the two estimates' vertical in the body frame.
    const Vec3<double> a = clean->quaternion().conjugate().rotate(up_n);
    const Vec3<double> b = bad->quaternion().conjugate().rotate(up_n);
    const double angle = rad2deg(std::atan2(a.cross(b).norm(), a.dot(b)));
    if (k == 0) first_error = angle;
    if (s.t - xs[0].t > 3.0) worst_after_3s = std::max(worst_after_3s, angle);
  }
  std::printf("tilt difference: %.1f deg at the start, at most %.3f deg after 3 s\n", first_error,
              worst_after_3s);
  EXPECT_GT(first_error, 30.0);  // the corruption did reach the filter
  EXPECT_LT(worst_after_3s, 1.0);
}

// Corrupt first rows never switch the hard-iron subtraction on (issue 24.4): the first 20 rows
// with the accelerometer x3 and the magnetometer x0.2 (a sensor settling). On every undisturbed
// recording, where the clean run never subtracts a hard iron, the corrupt run does not either
// (the filter before switched it on 26 s later and kept it, up to 4.6 deg of heading), and its
// heading error is the clean run's within 0.3 deg (two starts differ by a few tenths on the fast
// recordings).
TEST(Broad, CorruptFirstRowsNeverSwitchTheHardIronOn) {
  const auto files = trials();
  if (files.empty()) GTEST_SKIP() << "BROAD data not found at " << broadDir() << ": skipped";
  int checked = 0;
  for (const auto& file : files) {
    if (file.filename().string().find("undisturbed") == std::string::npos) continue;
    io::ImuCsvReader in(file.string());
    auto clean = run::makeFilter("qkf");
    auto bad = run::makeFilter("qkf");
    eval::ErrorStats clean_e, bad_e;
    long clean_hi = 0, bad_hi = 0, k = 0;
    double t_prev = 0;
    io::ImuSample s;
    while (in.next(s)) {
      const double dt = k == 0 ? 0.0 : s.t - t_prev;
      t_prev = s.t;
      const bool corrupt = k++ < 20;
      clean_hi += (clean->update(s.gyr_b, s.acc_b, s.mag_b, dt) & kStatusHardIron) != 0;
      bad_hi += (bad->update(s.gyr_b, corrupt ? Vec3<double>(3.0 * s.acc_b) : s.acc_b,
                             corrupt ? Vec3<double>(0.2 * s.mag_b) : s.mag_b, dt) &
                 kStatusHardIron) != 0;
      if (s.movement && s.has_ref) {
        clean_e.add(
            eval::orientationError(nedToFrame(clean->quaternion(), NavFrame::kEnu), s.q_ref));
        bad_e.add(eval::orientationError(nedToFrame(bad->quaternion(), NavFrame::kEnu), s.q_ref));
      }
    }
    if (clean_hi > 0) continue;
    ++checked;
    std::printf("%-48s hard-iron rows %ld; heading %.2f deg (clean %.2f)\n",
                file.filename().string().c_str(), bad_hi, rad2deg(bad_e.rmse().heading),
                rad2deg(clean_e.rmse().heading));
    EXPECT_EQ(bad_hi, 0) << file;
    EXPECT_NEAR(rad2deg(bad_e.rmse().heading), rad2deg(clean_e.rmse().heading), 0.3) << file;
  }
  if (trialLimit() == 0) {
    EXPECT_GE(checked, 8);
  }
}

// The offline smoother (qkf-offline, eval as a user runs it) on every recording: each trial
// within 1 deg of VQF's published (online) figure, and the means ahead of VQF's published means
// on all three errors, on all 20 and on half 2 (the half the smoother's choices were validated
// on). VQF's own offline smoother is run beside it by bench/offline_bench.sh (docs/offline.md);
// its figures are not in baselines.csv.
TEST(Broad, OfflineSmootherBeatsThePublishedFiguresOnEveryMean) {
  const auto files = trials();
  if (files.empty()) GTEST_SKIP() << "BROAD data not found at " << broadDir() << ": skipped";
  std::vector<std::string> paths;
  for (const auto& f : files) paths.push_back(f.string());
  eval::EvalOptions o;
  o.rate_hz = 2000.0 / 7.0;
  const auto results = eval::evaluate(paths, {eval::parseFilterSpec("qkf-offline")}, o);
  const auto baselines = eval::loadBaselines((broadDir() / "baselines.csv").string());
  const auto& vqf = baselines.at("vqf");
  const auto split = eval::loadSplit((broadDir() / "splits.csv").string());
  double ours[2][3] = {}, theirs[2][3] = {};
  int n[2] = {};
  for (const auto& r : results) {
    ASSERT_EQ(vqf.count(r.trial), 1u) << r.trial;
    const auto& v = vqf.at(r.trial);
    EXPECT_LT(rad2deg(r.rmse.total), v.total + 1.0) << r.trial;
    const auto it = split.find(r.trial);
    const bool half2 = it != split.end() && it->second.front() == "half 2";
    for (int h = 0; h < (half2 ? 2 : 1); ++h) {
      ours[h][0] += rad2deg(r.rmse.total);
      ours[h][1] += rad2deg(r.rmse.heading);
      ours[h][2] += rad2deg(r.rmse.inclination);
      theirs[h][0] += v.total;
      theirs[h][1] += v.heading;
      theirs[h][2] += v.inclination;
      ++n[h];
    }
  }
  if (trialLimit() > 0) return;
  ASSERT_EQ(n[0], 20);
  ASSERT_EQ(n[1], 10);
  for (int h = 0; h < 2; ++h) {
    std::printf("%s: qkf-offline %.2f / %.2f / %.2f deg, VQF published %.2f / %.2f / %.2f\n",
                h ? "half 2" : "all 20", ours[h][0] / n[h], ours[h][1] / n[h], ours[h][2] / n[h],
                theirs[h][0] / n[h], theirs[h][1] / n[h], theirs[h][2] / n[h]);
    for (int m = 0; m < 3; ++m) EXPECT_LT(ours[h][m], theirs[h][m]) << h << " " << m;
  }
}
