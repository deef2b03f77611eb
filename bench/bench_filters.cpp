// Speed of the filters: one update in float and double, and `fuse` over one BROAD trial.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <random>

#include "azimuth/core/filters.hpp"
#include "azimuth/run/fuse.hpp"

namespace {

template <typename F>
void BM_Update(benchmark::State& state) {
  using T = typename F::Scalar;
  using V = azimuth::Vec3<T>;
  std::mt19937 rng(1);
  std::normal_distribution<T> n(0, 1);
  std::vector<V> g(1024), a(1024), m(1024);
  for (size_t i = 0; i < g.size(); ++i) {
    g[i] = V(T(0.1) * n(rng), T(0.1) * n(rng), T(0.1) * n(rng));
    a[i] = V(T(0.1) * n(rng), T(0.1) * n(rng), T(-9.81) + T(0.1) * n(rng));
    m[i] = V(T(20) + n(rng), n(rng), T(40) + n(rng));
  }
  F f;
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.update(g[i], a[i], m[i], T(0.0035)));
    i = (i + 1) & 1023;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK_TEMPLATE(BM_Update, azimuth::Qkf<float>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Qkf<double>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::AdaptiveQkf<float>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::AdaptiveQkf<double>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Ekf<float>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Ekf<double>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Complementary<float>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Complementary<double>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Madgwick<float>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Madgwick<double>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Mahony<float>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Mahony<double>);

void BM_FuseBroadTrial(benchmark::State& state) {
  const char* env = std::getenv("AZIMUTH_BROAD_DIR");
  const std::filesystem::path file = std::filesystem::path(env ? env : AZIMUTH_BROAD_DIR) /
                                     "01_undisturbed_slow_rotation_A.csv.gz";
  if (!std::filesystem::exists(file)) {
    state.SkipWithError(("BROAD trial not found: " + file.string() + " (skipped)").c_str());
    return;
  }
  long rows = 0;
  for (auto _ : state) {
    auto filter = azimuth::run::makeFilter("qkf");
    azimuth::run::FuseOptions opt;
    opt.frame = azimuth::NavFrame::kEnu;
    const auto sum = azimuth::run::fuseToCsv(file.string(), "/dev/null", *filter, opt);
    rows = sum.rows;
  }
  state.counters["rows"] = static_cast<double>(rows);
  state.SetItemsProcessed(state.iterations() * rows);
}
BENCHMARK(BM_FuseBroadTrial)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
