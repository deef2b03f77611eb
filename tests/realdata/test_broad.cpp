// The q-KF over the real BROAD recordings (../shared/data/broad). Skipped, saying so, when the
// data is not present (set AZIMUTH_BROAD_DIR to point elsewhere).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "azimuth/eval/metrics.hpp"
#include "azimuth/run/fuse.hpp"

namespace fs = std::filesystem;
using namespace azimuth;

namespace {
fs::path broadDir() {
  const char* env = std::getenv("AZIMUTH_BROAD_DIR");
  return env ? fs::path(env) : fs::path(AZIMUTH_BROAD_DIR);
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
  return out;
}
}  // namespace

TEST(Broad, FuseEnuRunsOnEveryRecordingAndScores) {
  const auto files = trials();
  if (files.empty()) GTEST_SKIP() << "BROAD data not found at " << broadDir() << ": skipped";
  EXPECT_EQ(files.size(), 20u);
  double sum_total = 0;
  for (const auto& file : files) {
    io::ImuCsvReader in(file.string());
    ASSERT_TRUE(in.hasMag());
    ASSERT_TRUE(in.hasReference());
    auto filter = run::makeFilter("qkf");
    run::FuseOptions opt;
    opt.frame = NavFrame::kEnu;
    opt.rate_hz = 2000.0 / 7.0;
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
    std::printf("%-48s total %6.2f heading %6.2f inclination %6.2f deg\n",
                file.filename().string().c_str(), rad2deg(e.total), rad2deg(e.heading),
                rad2deg(e.inclination));
    EXPECT_TRUE(std::isfinite(e.total));
    // Even the plain paper filter keeps every trial below 60 deg RMSE; a frame or sign error
    // (NED vs ENU, q vs q^-1) gives errors near 90-180 deg.
    EXPECT_LT(rad2deg(e.total), 60.0) << file;
    sum_total += rad2deg(e.total);
  }
  const double mean = sum_total / static_cast<double>(files.size());
  std::printf("plain q-KF mean total RMSE over %zu trials: %.2f deg\n", files.size(), mean);
  EXPECT_LT(mean, 15.0);
}
