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
// (docs/qkf.md, "Known limits"); for them the excursion is only bounded. (One test: the zoo
// is run once.)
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
  EXPECT_LT(qkf, 3.0);  // measured 2.75 deg

  std::map<std::string, std::string> motion;
  for (const auto& m : run.members) motion[m.name] = m.motion;
  for (const auto& r : run.results) {
    if (r.filter != "qkf") continue;
    if (r.tilt_excursion_s > 0)
      std::printf("%-28s tilt above 5 deg for %.1f s\n", r.trial.c_str(), r.tilt_excursion_s);
    if (motion.at(r.trial) == "vehicle") {
      EXPECT_LT(r.tilt_excursion_s, 25.0) << r.trial;  // measured at most 18.7 s
    } else {
      EXPECT_LE(r.tilt_excursion_s, 5.0) << r.trial;
    }
  }
}
