// Time of each calibration fit on 10,000 samples of a simulated session.
#include <benchmark/benchmark.h>

#include "azimuth/calib/fits.hpp"
#include "azimuth/paper/sessions.hpp"
#include "azimuth/paper/values.hpp"
#include "azimuth/sim/simulator.hpp"

namespace {
using namespace azimuth;

std::vector<sim::Sample> first(std::vector<sim::Sample> v, std::size_t n) {
  while (v.size() < n)
    v.insert(v.end(), v.begin(), v.begin() + static_cast<long>(std::min(v.size(), n - v.size())));
  v.resize(n);
  return v;
}

void BM_MagFit(benchmark::State& state) {
  const auto method = static_cast<calib::MagMethod>(state.range(0));
  const auto sc = sim::runScenario(
      method == calib::MagMethod::kErrorSeparation ? "mag-turntable" : "mag-free-rotation",
      paper::sensors(), {});
  const auto xs = first(sc.samples, 10000);
  const calib::MagSession s = paper::magSession(xs);
  for (auto _ : state) benchmark::DoNotOptimize(calib::calibrateMag(s, method));
  state.SetLabel(calib::magMethodName(method));
  state.counters["samples"] = static_cast<double>(s.raw.size());
}
BENCHMARK(BM_MagFit)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

void BM_AccelSixPosition(benchmark::State& state) {
  const auto xs = sim::runScenario("accel-six-position", paper::sensors(), {}).samples;
  calib::AccelSession s;
  for (std::size_t i = 0; s.raw.size() < 10000; i = (i + 1) % xs.size()) {
    s.raw.push_back(xs[i].acc_raw);
    s.position.push_back(xs[i].position);
  }
  for (auto _ : state) benchmark::DoNotOptimize(calib::calibrateAccel(s));
  state.counters["samples"] = static_cast<double>(s.raw.size());
}
BENCHMARK(BM_AccelSixPosition)->Unit(benchmark::kMillisecond);

void BM_GyroRates(benchmark::State& state) {
  const auto xs = first(sim::runScenario("gyro-rates", paper::sensors(), {}).samples, 10000);
  const calib::GyroSession s = paper::gyroSession(xs);
  for (auto _ : state) benchmark::DoNotOptimize(calib::calibrateGyro(s));
  state.counters["samples"] = static_cast<double>(s.raw.size());
}
BENCHMARK(BM_GyroRates)->Unit(benchmark::kMillisecond);

void BM_Segmentation(benchmark::State& state) {
  const auto xs = sim::runScenario("accel-six-position", paper::sensors(), {}).samples;
  std::vector<Vec3<double>> raw;
  for (std::size_t i = 0; raw.size() < 10000; i = (i + 1) % xs.size()) raw.push_back(xs[i].acc_raw);
  for (auto _ : state) benchmark::DoNotOptimize(calib::findSteadySegments(raw, 20, 100));
}
BENCHMARK(BM_Segmentation)->Unit(benchmark::kMillisecond);
}  // namespace
