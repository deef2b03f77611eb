// Speed of the filters: one update in float and double, and `fuse` over one BROAD trial.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "azimuth/core/filters.hpp"
#include "azimuth/io/csv.hpp"
#include "azimuth/io/imu_csv.hpp"
#include "azimuth/run/fuse.hpp"
#include "azimuth/run/offline.hpp"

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
BENCHMARK_TEMPLATE(BM_Update, azimuth::PaperQkf<float>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::PaperQkf<double>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Qkf<float>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Qkf<double>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Ekf<float>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Ekf<double>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Complementary<float>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Complementary<double>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Madgwick<float>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Madgwick<double>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Mahony<float>);
BENCHMARK_TEMPLATE(BM_Update, azimuth::Mahony<double>);

// One update per sample over a BROAD recording (trial 02, 286 Hz, loaded once), every filter in
// float and double: the figure to set beside ../shared/tools/peer-bench/run.sh on the same trial.
struct Recording {
  std::vector<azimuth::Vec3<double>> g, a, m;
  double dt = 0.0035;
  std::string error;
};
const Recording& broadTrial() {
  static const Recording r = [] {
    Recording rec;
    const char* env = std::getenv("AZIMUTH_BROAD_DIR");
    const std::filesystem::path file = std::filesystem::path(env ? env : AZIMUTH_BROAD_DIR) /
                                       "02_undisturbed_slow_rotation_B.csv.gz";
    if (!std::filesystem::exists(file)) {
      rec.error = "BROAD trial not found: " + file.string() + " (skipped)";
      return rec;
    }
    azimuth::io::ImuCsvReader in(file.string());
    azimuth::io::ImuSample s;
    while (in.next(s)) {
      rec.g.push_back(s.gyr_b);
      rec.a.push_back(s.acc_b);
      rec.m.push_back(s.mag_b);
    }
    rec.dt = 7.0 / 2000.0;
    return rec;
  }();
  return r;
}

template <typename F>
void BM_UpdateBroad(benchmark::State& state) {
  using T = typename F::Scalar;
  const Recording& r = broadTrial();
  if (!r.error.empty()) {
    state.SkipWithError(r.error.c_str());
    return;
  }
  std::vector<azimuth::Vec3<T>> g, a, m;
  for (size_t i = 0; i < r.g.size(); ++i) {
    g.push_back(r.g[i].cast<T>());
    a.push_back(r.a[i].cast<T>());
    m.push_back(r.m[i].cast<T>());
  }
  std::uint32_t sink = 0;
  for (auto _ : state) {
    F f;  // a fresh filter and one pass over the recording, as peer-bench times its peers
    for (size_t i = 0; i < g.size(); ++i) sink ^= f.update(g[i], a[i], m[i], i ? T(r.dt) : T(0));
    benchmark::DoNotOptimize(f.quaternion());
  }
  benchmark::DoNotOptimize(sink);
  state.SetItemsProcessed(state.iterations() * static_cast<long>(g.size()));
  state.counters["ns_per_update"] =
      benchmark::Counter(static_cast<double>(state.iterations() * g.size()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK_TEMPLATE(BM_UpdateBroad, azimuth::Qkf<float>)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_UpdateBroad, azimuth::Qkf<double>)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_UpdateBroad, azimuth::PaperQkf<float>)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_UpdateBroad, azimuth::PaperQkf<double>)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_UpdateBroad, azimuth::Ekf<float>)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_UpdateBroad, azimuth::Complementary<float>)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_UpdateBroad, azimuth::Madgwick<float>)->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_UpdateBroad, azimuth::Mahony<float>)->Unit(benchmark::kMillisecond);

// The offline smoother (qkf-offline) over the same trial: the readings added, the passes run and
// every row made (not written), ns per row: the figure to set beside peer-bench's vqf-offline on
// the same trial (bench/offline_bench.sh runs both).
void BM_SmoothBroad(benchmark::State& state) {
  const Recording& r = broadTrial();
  if (!r.error.empty()) {
    state.SkipWithError(r.error.c_str());
    return;
  }
  auto filter = azimuth::run::makeFilter("qkf-offline");
  azimuth::run::FuseOptions opt;
  opt.rate_hz = 1.0 / r.dt;
  double sink = 0;
  for (auto _ : state) {
    azimuth::run::Smoother sm(*filter, opt);
    azimuth::io::ImuSample s;
    for (size_t i = 0; i < r.g.size(); ++i) {
      s.t = static_cast<double>(i) * r.dt;
      s.gyr_b = r.g[i];
      s.acc_b = r.a[i];
      s.mag_b = r.m[i];
      sm.add(s);
    }
    sm.run([&](std::size_t, const azimuth::run::FusedRow& row) { sink += row.q_nb.w; });
  }
  benchmark::DoNotOptimize(sink);
  state.SetItemsProcessed(state.iterations() * static_cast<long>(r.g.size()));
  state.counters["ns_per_row"] =
      benchmark::Counter(static_cast<double>(state.iterations() * r.g.size()),
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_SmoothBroad)->Unit(benchmark::kMillisecond);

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

// The CSV path of `azimuth fuse` on plain text (the trial decompressed once into a temporary
// file): reading alone, writing alone (13 fields per row as fuse writes them), and the whole of
// fuse with the default filter and with the cheapest one. items_per_second = rows per second.
const std::string& plainTrial() {
  static const std::string path = [] {
    const char* env = std::getenv("AZIMUTH_BROAD_DIR");
    const std::filesystem::path gz = std::filesystem::path(env ? env : AZIMUTH_BROAD_DIR) /
                                     "02_undisturbed_slow_rotation_B.csv.gz";
    if (!std::filesystem::exists(gz)) return std::string();
    const std::string out =
        (std::filesystem::temp_directory_path() / "azimuth_bench_trial02.csv").string();
    azimuth::io::CsvReader in(gz.string());
    azimuth::io::CsvWriter w(out);
    w.writeHeader(in.header());
    while (in.next()) {
      for (std::size_t i = 0; i < in.fieldCount(); ++i)
        w.field(std::string(in.field(static_cast<int>(i))));
      w.endRow();
    }
    w.close();
    return out;
  }();
  return path;
}

void BM_ReadImuCsv(benchmark::State& state) {
  if (plainTrial().empty()) return state.SkipWithError("BROAD trial 02 not found (skipped)");
  long rows = 0;
  for (auto _ : state) {
    azimuth::io::ImuCsvReader in(plainTrial());
    azimuth::io::ImuSample s;
    rows = 0;
    while (in.next(s)) ++rows;
    benchmark::DoNotOptimize(s);
  }
  state.SetItemsProcessed(state.iterations() * rows);
}
BENCHMARK(BM_ReadImuCsv)->Unit(benchmark::kMillisecond);

void BM_WriteFusedCsv(benchmark::State& state) {
  const long rows = 53240;
  for (auto _ : state) {
    azimuth::io::CsvWriter w("/dev/null");
    for (long k = 0; k < rows; ++k) {
      const double t = 0.0035 * static_cast<double>(k), c = std::cos(t), s = std::sin(t);
      w.field(t, 12);
      for (double q : {c, 0.1 * s, -0.2 * s, 0.97 * s}) w.field(q, 9);
      for (double a : {57.3 * t, 3.1 * s, -1.7 * c, 180.0 + 57.3 * t}) w.field(a, 8);
      for (double b : {1.2e-3 * s, -4.5e-4 * c, 2.2e-5}) w.field(b, 6);
      w.field(static_cast<long>(384));
      w.endRow();
    }
    w.close();
  }
  state.SetItemsProcessed(state.iterations() * rows);
}
BENCHMARK(BM_WriteFusedCsv)->Unit(benchmark::kMillisecond);

void BM_FusePlainCsv(benchmark::State& state, const char* filter_name) {
  if (plainTrial().empty()) return state.SkipWithError("BROAD trial 02 not found (skipped)");
  long rows = 0;
  for (auto _ : state) {
    auto filter = azimuth::run::makeFilter(filter_name);
    azimuth::run::FuseOptions opt;
    rows = azimuth::run::fuseToCsv(plainTrial(), "/dev/null", *filter, opt).rows;
  }
  state.SetItemsProcessed(state.iterations() * rows);
}
BENCHMARK_CAPTURE(BM_FusePlainCsv, qkf, "qkf")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FusePlainCsv, mahony, "mahony")->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
