// The sensor zoo (sim/zoo.hpp) as a benchmark that is not BROAD: every filter on every member, with
// exact truth. Written to a temporary directory in the BROAD layout and scored by eval, the way
// `azimuth simulate zoo -o DIR` + `azimuth eval --data DIR` do.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>

#include <unistd.h>

#include "azimuth/eval/report.hpp"
#include "azimuth/sim/zoo.hpp"

namespace fs = std::filesystem;
using namespace azimuth;

namespace {
const std::vector<const char*> kFilters = {"qkf", "qkf-paper", "ekf", "cf", "madgwick", "mahony"};

struct ZooRun {
  std::vector<sim::ZooMember> members;
  std::vector<eval::TrialResult> results;
};

ZooRun zooRun() {
  ZooRun r;
  const fs::path dir =
      fs::temp_directory_path() / ("azimuth_zoo_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  sim::writeZoo(dir.string());
  r.members = sim::zooMembers();
  std::vector<eval::FilterSpec> specs;
  for (const char* n : kFilters) specs.push_back(eval::parseFilterSpec(n));
  r.results = eval::evaluate(eval::listRecordings(dir.string()), specs, eval::EvalOptions());
  fs::remove_all(dir);
  return r;
}
}  // namespace

// The default filter first of every filter on the zoo's mean total RMSE; and no member's tilt
// error above 5 deg for more than 5 s after its first 3 s, except the vehicles: their sustained
// accelerations, with idle vibration at every stop, cannot be told from gravity by an IMU alone
// (docs/qkf.md, "Known limits"); for them the excursion is only bounded, as it is for the
// consumer members (fast rotation with 1-2 % gyro scale errors, whose lever-arm accelerations
// reach 20 m/s^2). Every consumer member's heading innovations are honest (mean NIS within
// [0.5, 2]: the learnt noise levels, parts/noise_levels.hpp). (One test: the zoo is run once.)
TEST(Zoo, TheDefaultFilterIsFirstAndItsTiltExcursionsAreShort) {
  const ZooRun run = zooRun();
  std::map<std::string, double> sum;
  std::map<std::string, int> n;
  for (const auto& r : run.results) {
    sum[r.filter] += rad2deg(r.rmse.total);
    n[r.filter] += 1;
  }
  ASSERT_EQ(n["qkf"], static_cast<int>(run.members.size()));
  const double qkf = sum["qkf"] / n["qkf"];
  for (const char* f : kFilters) {
    std::printf("%-10s mean total RMSE %6.2f deg over %d members\n", f, sum[f] / n[f], n[f]);
    if (std::string(f) != "qkf") {
      EXPECT_LT(qkf, sum[f] / n[f]) << f;
    }
  }
  std::map<std::string, const sim::ZooMember*> member;
  for (const auto& m : run.members) member[m.name] = &m;
  for (const auto& r : run.results) {
    if (r.filter != "qkf") continue;
    const sim::ZooMember& m = *member.at(r.trial);
    std::printf(
        "%-40s total %5.2f deg, tilt above 5 deg for %4.1f s, NIS tilt %5.2f heading %5.2f\n",
        r.trial.c_str(), rad2deg(r.rmse.total), r.tilt_excursion_s, r.tilt_nis, r.heading_nis);
    const bool consumer = m.index > sim::kRandomZooMembers;
    if (m.motion == "vehicle") {
      EXPECT_LT(r.tilt_excursion_s, 25.0) << r.trial;  // measured at most 18.7 s
    } else if (consumer) {
      EXPECT_LT(r.tilt_excursion_s, 10.0) << r.trial;
      EXPECT_GE(r.heading_nis, 0.5) << r.trial;
      EXPECT_LE(r.heading_nis, 2.0) << r.trial;
    } else {
      EXPECT_LE(r.tilt_excursion_s, 5.0) << r.trial;
    }
  }
}
