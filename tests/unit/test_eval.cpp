// Scoring on tiny synthetic recordings with hand-computed answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "azimuth/core/math/frames.hpp"
#include "azimuth/core/models/attitude.hpp"
#include "azimuth/eval/html.hpp"
#include "azimuth/eval/plot.hpp"
#include "azimuth/eval/report.hpp"

using namespace azimuth;
using Q = Quaternion<double>;
using V = Vec3<double>;
namespace fs = std::filesystem;

TEST(Metrics, PureHeadingTiltAndMixedErrors) {
  const Q ref = quatFromEuler(0.3, 0.2, -0.1);
  // 10 deg about the vertical, applied in the earth frame.
  auto e = eval::orientationError(Q::exp(V(0, 0, deg2rad(10.0))) * ref, ref);
  EXPECT_NEAR(rad2deg(e.total), 10, 1e-9);
  EXPECT_NEAR(rad2deg(e.heading), 10, 1e-9);
  EXPECT_NEAR(rad2deg(e.inclination), 0, 1e-6);
  // 4 deg about a horizontal axis.
  e = eval::orientationError(Q::exp(V(deg2rad(4.0), 0, 0)) * ref, ref);
  EXPECT_NEAR(rad2deg(e.total), 4, 1e-9);
  EXPECT_NEAR(rad2deg(e.heading), 0, 1e-9);
  EXPECT_NEAR(rad2deg(e.inclination), 4, 1e-9);
  // Heading 3 deg then tilt 4 deg: heading and inclination separate exactly (swing-twist), the
  // total is the angle of the composition: cos(t/2) = cos(3/2) cos(4/2).
  e = eval::orientationError(Q::exp(V(deg2rad(4.0), 0, 0)) * Q::exp(V(0, 0, deg2rad(3.0))) * ref,
                             ref);
  EXPECT_NEAR(rad2deg(e.heading), 3, 1e-9);
  EXPECT_NEAR(rad2deg(e.inclination), 4, 1e-9);
  EXPECT_NEAR(e.total, 2 * std::acos(std::cos(deg2rad(1.5)) * std::cos(deg2rad(2.0))), 1e-12);
  // q and -q score alike.
  const auto e2 = eval::orientationError(
      -(Q::exp(V(deg2rad(4.0), 0, 0)) * Q::exp(V(0, 0, deg2rad(3.0))) * ref), ref);
  EXPECT_NEAR(e2.total, e.total, 1e-12);
  EXPECT_NEAR(e2.heading, e.heading, 1e-12);
}

namespace {
// A static recording, level, heading north (NED), whose reference differs from the truth by
// a fixed rotation `ref_offset` (earth frame) and is written in `frame`. Samples with index in
// [5, 10) have movement = 0 and index 12 has a NaN reference.
fs::path writeTrial(const std::string& name, const Q& ref_offset, NavFrame frame) {
  const fs::path dir = fs::temp_directory_path() / "azimuth_eval_test";
  fs::create_directories(dir);
  const fs::path p = dir / (name + ".csv");
  std::ofstream f(p);
  f.precision(15);
  f << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,qw,qx,qy,qz,movement,ref_valid,"
       "my_mask\n";
  const Q ref = nedToFrame(ref_offset, frame);  // truth is identity in NED
  for (int i = 0; i < 20; ++i) {
    f << 0.01 * i << ",0,0,0,0,0,-9.81,20,0,40,";
    if (i == 12)
      f << "nan,nan,nan,nan,1,0,";
    else
      f << ref.w << "," << ref.x << "," << ref.y << "," << ref.z << ","
        << (i >= 5 && i < 10 ? 0 : 1) << ",1,";
    f << (i < 3 ? 1 : 0) << "\n";
  }
  return p;
}
}  // namespace

TEST(Eval, ScoresAHeadingOffsetInEnuAndNed) {
  const Q offset = Q::exp(V(0, 0, deg2rad(7.0)));
  for (NavFrame frame : {NavFrame::kEnu, NavFrame::kNed}) {
    const fs::path p = writeTrial(frame == NavFrame::kEnu ? "head_enu" : "head_ned", offset, frame);
    eval::EvalOptions o;
    o.ref_frame = frame;
    const auto r = eval::evaluateTrial(p.string(), eval::parseFilterSpec("qkf"), o);
    EXPECT_EQ(r.rows, 20u);
    EXPECT_EQ(r.scored, 14u);  // 20 - 5 masked - 1 NaN reference
    EXPECT_NEAR(rad2deg(r.rmse.heading), 7, 1e-6);
    EXPECT_NEAR(rad2deg(r.rmse.inclination), 0, 1e-6);
    EXPECT_NEAR(rad2deg(r.max.total), 7, 1e-6);
  }
}

TEST(Eval, MaskColumnSelectsTheScoredSamples) {
  const fs::path p = writeTrial("tilt_mask", Q::exp(V(0, deg2rad(2.0), 0)), NavFrame::kEnu);
  eval::EvalOptions o;
  o.mask_column = "my_mask";
  const auto r = eval::evaluateTrial(p.string(), eval::parseFilterSpec("qkf"), o);
  EXPECT_EQ(r.scored, 3u);
  EXPECT_NEAR(rad2deg(r.rmse.inclination), 2, 1e-6);
  o.mask_column = "no_such_column";
  EXPECT_THROW(eval::evaluateTrial(p.string(), eval::parseFilterSpec("qkf"), o), std::exception);
}

// A static, level recording heading north whose reference heading is i degrees at row i
// (20 rows); `unscored_row` has movement = 0.
namespace {
fs::path writeHeadingRamp(const std::string& name, int unscored_row = -1) {
  const fs::path dir = fs::temp_directory_path() / "azimuth_eval_test";
  fs::create_directories(dir);
  const fs::path p = dir / (name + ".csv");
  std::ofstream f(p);
  f.precision(15);
  f << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z,mag_x,mag_y,mag_z,qw,qx,qy,qz,movement\n";
  for (int i = 0; i < 20; ++i) {
    const Q ref = nedToFrame(Q::exp(V(0, 0, deg2rad(static_cast<double>(i)))), NavFrame::kEnu);
    f << 0.01 * i << ",0,0,0,0,0,-9.81,20,0,40," << ref.w << "," << ref.x << "," << ref.y << ","
      << ref.z << "," << (i == unscored_row ? 0 : 1) << "\n";
  }
  return p;
}
}  // namespace

// --imu-lag N: row k's estimate is scored against row k-N's reference; the first N rows have
// none.
TEST(Eval, ImuLagScoresAgainstAnEarlierReferenceRow) {
  const fs::path p = writeHeadingRamp("lag");
  auto rms = [](int n) {  // rms of 0, 1, ..., n - 1 [deg]
    double s = 0;
    for (int j = 0; j < n; ++j) s += j * j;
    return std::sqrt(s / n);
  };
  eval::EvalOptions o;
  for (unsigned lag : {0u, 3u}) {
    o.imu_lag = lag;
    const auto r = eval::evaluateTrial(p.string(), eval::parseFilterSpec("qkf"), o);
    EXPECT_EQ(r.scored, 20u - lag);
    EXPECT_NEAR(rad2deg(r.rmse.heading), rms(20 - static_cast<int>(lag)), 1e-3) << lag;
  }
}

// The reference scored against itself N rows late: every scored row is N degrees off, and the
// first N rows have no late reference.
TEST(Eval, DelayedReferenceScoresTheReferenceAgainstItselfLate) {
  const fs::path p = writeHeadingRamp("late", 10);
  const auto r = eval::scoreDelayedReference(p.string(), 2, {});
  EXPECT_EQ(r.rows, 20u);
  EXPECT_EQ(r.scored, 17u);  // rows 2..19 without row 10 (movement = 0)
  EXPECT_NEAR(rad2deg(r.rmse.heading), 2, 1e-9);
  EXPECT_NEAR(rad2deg(r.rmse.inclination), 0, 1e-6);
  EXPECT_EQ(r.filter, "reference, 2 rows late");
  EXPECT_NEAR(eval::scoreDelayedReference(p.string(), 0, {}).rmse.total, 0.0, 1e-6);
}

TEST(Eval, GroupsBaselinesAndReportFiles) {
  const fs::path a = writeTrial("ga", Q::exp(V(0, 0, deg2rad(2.0))), NavFrame::kEnu);
  const fs::path b = writeTrial("gb", Q::exp(V(0, 0, deg2rad(4.0))), NavFrame::kEnu);
  const auto results = eval::evaluate(
      {a.string(), b.string()}, {eval::parseFilterSpec("qkf"), eval::parseFilterSpec("cf")}, {});
  ASSERT_EQ(results.size(), 4u);
  const auto groups = eval::groupsFromPatterns({"ga", "gb"}, {"second=*b", "none=x?*"});
  const fs::path base = a.parent_path() / "base.csv";
  std::ofstream(base)
      << "trial,groups,pub_total_deg,pub_heading_deg,pub_inclination_deg\nga,x,1,1,0\ngb,x,3,3,0\n";
  const auto baselines = eval::loadBaselines(base.string());
  const auto means = eval::groupMeans(results, groups, baselines);
  auto find = [&](const std::string& g, const std::string& f) {
    for (const auto& m : means)
      if (m.group == g && m.filter == f) return m;
    ADD_FAILURE() << g << " " << f;
    return eval::GroupMean{};
  };
  EXPECT_NEAR(rad2deg(find("all", "qkf").rmse.heading), 3, 1e-6);  // mean of 2 and 4
  EXPECT_NEAR(rad2deg(find("second", "qkf").rmse.heading), 4, 1e-6);
  EXPECT_EQ(groups.count("ga"), 0u);  // matches neither pattern
  EXPECT_NEAR(rad2deg(find("all", "pub").rmse.total), 2, 1e-12);
  EXPECT_TRUE(find("all", "pub").baseline);
  const fs::path out = a.parent_path() / "report";
  eval::writeReport(out.string(), results, means, baselines);
  for (const char* f : {"results.csv", "results.json", "groups.csv", "index.html",
                        "plots/groups_total.svg", "plots/error_ga.svg"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  std::ifstream csv(out / "results.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(
      header.rfind(
          "trial,filter,total_rmse_deg,heading_rmse_deg,inclination_rmse_deg,total_max_deg", 0),
      0u);
}

// Every text that goes into HTML or SVG is escaped by one function; a table cell such as Table 1's
// "<x_m x_b" once opened a tag that swallowed the page.
TEST(Html, TextIsEscapedInTablesPagesAndPlots) {
  EXPECT_EQ(eval::escapeXml("<x_m & 'b' \"c\">"), "&lt;x_m &amp; &#39;b&#39; &quot;c&quot;&gt;");
  eval::HtmlTable t;
  t.caption = "a < b";
  t.header = {"<h>"};
  t.rows = {{{"<x_m x_b", true, false, false}}};
  const std::string html = eval::toHtml(t);
  EXPECT_EQ(html.find("<x_m"), std::string::npos);
  EXPECT_NE(html.find("&lt;x_m x_b"), std::string::npos);
  EXPECT_NE(html.find("class='best'"), std::string::npos);
  eval::LineChart c{"t<1", "x&y", "y", {}, 400, 300};
  c.series.push_back({"s<", {0, 1, 2, 3, 4}, {0, 1, std::nan(""), 3, 4}, "", false});
  c.series.push_back({"pts", {0, 1}, {1, 2}, "", false, true});
  const std::string svg = eval::toSvg(c);
  EXPECT_EQ(svg.find("t<1"), std::string::npos);
  EXPECT_NE(svg.find("t&lt;1"), std::string::npos);
  // The NaN leaves a gap: the path moves twice (M) instead of drawing across.
  const auto d = svg.find(" d='");
  ASSERT_NE(d, std::string::npos);
  const std::string path = svg.substr(d, svg.find('\'', d + 4) - d);
  EXPECT_EQ(std::count(path.begin(), path.end(), 'M'), 2) << path;
  // Markers are circles (two points and the legend's), without a line.
  std::size_t circles = 0;
  for (std::size_t i = 0; (i = svg.find("<circle", i)) != std::string::npos; ++i) ++circles;
  EXPECT_EQ(circles, 3u);
}
