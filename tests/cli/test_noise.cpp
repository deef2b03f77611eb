// azimuth calibrate noise as a user runs it (issue 27.4): a zoo sensor lying still, its Allan fits
// printed and written, and the parameters taken up by fuse only with --use-noise.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cli/cli_support.hpp"

using namespace clitest;

TEST(CalibrateNoise, TheFitsArePrintedWrittenAndUsedByFuseWithUseNoise) {
  const std::string rest = tmp("rest.csv.gz").string(), cal = tmp("noise.json").string();
  Result r = runCli("simulate zoo-rest --member 3 --duration 120 -o " + rest);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("its noise densities: gyro 0.003947 deg/s/sqrt(Hz)"), std::string::npos)
      << r.out;
  r = runCli("calibrate noise " + rest + " -o " + cal + " --page " + tmp("noise.html").string());
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* s :
       {"noise: 99960 samples at 833 Hz over 120.0 s at rest",
        "  sensor axis  N (white density)  B (bias instability)  K (rate random walk)",
        "  gyr    x ", "  mag    z ",
        "the default filter's parameters for this sensor: "
        "gyr_noise_deg=0.00395",
        "wrote "})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << "\n" << r.out;
  const auto doc = nlohmann::json::parse(readText(cal));
  EXPECT_EQ(doc["noise"]["axes"].size(), 9u);
  EXPECT_NEAR(doc["noise"]["parameters"]["gyr_noise_deg"].get<double>() / 0.003947, 1, 0.05);
  // fuse: said to be there; used with --use-noise; --param still wins.
  const std::string truth = tmp("truth.csv").string();
  ASSERT_EQ(runCli("simulate random-motion --duration 5 -o " + tmp("raw.csv").string() +
                   " --truth " + truth)
                .code,
            0);
  r = runCli("fuse " + truth + " --calibration " + cal + " -o " + tmp("a.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("holds the sensor's measured noise (calibrate noise); --use-noise makes "
                       "it qkf's parameters"),
            std::string::npos)
      << r.out;
  r = runCli("fuse " + truth + " --calibration " + cal + " --use-noise --param acc_noise=0.01 -o " +
             tmp("b.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("fuse: noise parameters from " + cal + ": bias_drift_deg="),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("gyr_noise_deg=0.00395"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("; --param given for acc_noise"), std::string::npos) << r.out;
  EXPECT_NE(readText(tmp("a.csv")), readText(tmp("b.csv")));
  // Refusals a user can act on.
  r = runCli("fuse " + truth + " --use-noise -o " + tmp("c.csv").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("--use-noise: give --calibration FILE with a noise section"),
            std::string::npos)
      << r.out;
  r = runCli("calibrate noise " + truth + " -o " + tmp("n2.json").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("calibrate noise: "), std::string::npos) << r.out;
}
