// azimuth simulate, azimuth paper and azimuth filters.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>

#include "azimuth/io/imu_csv.hpp"
#include "azimuth/paper/paper.hpp"
#include "azimuth/paper/values.hpp"
#include "azimuth/sim/simulator.hpp"
#include "azimuth/sim/zoo.hpp"
#include "cli_common.hpp"

namespace azimuth_cli {

namespace {
struct SimulateArgs {
  std::string scenario, raw_out = "raw.csv", truth_out;
  unsigned seed = 1;
  double duration = 0;
  double rate_hz = 0;  ///< 0: the sensors' default (100 Hz)
  int zoo_count = azimuth::sim::kZooMembers;
  int member = 1;
};
int simulateZooRest(const SimulateArgs& a) {
  const auto members = azimuth::sim::zooMembers(a.seed, std::max(a.zoo_count, a.member));
  const auto m = azimuth::sim::atRest(members[static_cast<std::size_t>(a.member - 1)],
                                      a.duration > 0 ? a.duration : 600.0);
  const auto rows = azimuth::sim::simulateZooMember(m);
  azimuth::io::ReferenceCsvWriter w(a.raw_out, {9, 10});
  for (const auto& r : rows) w.row(r.t, r.gyr, r.acc, r.mag, r.q_nb, r.movement);
  w.close();
  std::fprintf(stderr,
               "simulate: %s at rest, %zu samples at %g Hz (%g s) -> %s; its noise densities: gyro "
               "%.4g deg/s/sqrt(Hz), acc %.4g m/s^2/sqrt(Hz), mag %.4g uT/sqrt(Hz); bias drift "
               "%.4g deg/s/sqrt(s); magnetometer in %s\n",
               m.name.c_str(), rows.size(), m.rate_hz, m.duration_s, a.raw_out.c_str(),
               m.gyr_noise_dps, m.acc_noise, m.mag_noise_uT, m.bias_drift_dps, m.mag_unit.c_str());
  return 0;
}

struct FiltersArgs {
  bool markdown = false, status = false, c_header = false;
  std::string name;
};
}  // namespace

Command addSimulate(CLI::App& app) {
  auto a = std::make_shared<SimulateArgs>();
  std::string scen_help = "scenario:";
  for (const auto& [n, d] : azimuth::sim::scenarioList()) scen_help += "\n  " + n + ": " + d;
  scen_help +=
      "\n  zoo: the sensor zoo, -o names a directory: one recording per simulated sensor and "
      "motion (BROAD layout, score with azimuth eval --data DIR) and zoo.csv"
      "\n  zoo-rest: zoo member --member N's sensor lying still for --duration s (600 by default; "
      "BROAD layout, the member's units): a recording for azimuth calibrate noise";
  auto* simc =
      app.add_subcommand("simulate", "simulate sensors and platform: raw readings and truth");
  simc->add_option("SCENARIO", a->scenario, scen_help)->required();
  simc->add_option("-o,--output", a->raw_out, "raw readings [LSB] with session columns")
      ->capture_default_str();
  simc->add_option("--truth", a->truth_out,
                   "truth in the BROAD layout (SI readings, reference in ENU)");
  simc->add_option("--seed", a->seed, "random seed")->capture_default_str();
  simc->add_option("--duration", a->duration, "duration [s] of the motion scenarios (0 = default)")
      ->check(finiteIn(0, 86400));
  simc->add_option("--rate", a->rate_hz,
                   "sample rate [Hz] of the motion scenarios (0 = the sensors' 100 Hz)")
      ->check(finiteIn(0, 10000));
  simc->add_option("--count", a->zoo_count, "zoo: number of members")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  simc->add_option("--member", a->member, "zoo-rest: the zoo member (1-based, of --count)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  simc->footer(scen_help);
  return {simc, [a] {
            if (a->scenario == "zoo") {
              const int n = azimuth::sim::writeZoo(a->raw_out, a->seed, a->zoo_count);
              std::fprintf(stderr, "simulate: zoo of %d recordings (seed %u) -> %s/\n", n, a->seed,
                           a->raw_out.c_str());
              return 0;
            }
            if (a->scenario == "zoo-rest") return simulateZooRest(*a);
            auto s = azimuth::paper::sensors();
            s.seed = a->seed;
            if (a->rate_hz > 0) s.rate_hz = a->rate_hz;
            const auto sc = azimuth::sim::runScenario(a->scenario, s, {}, a->duration);
            azimuth::sim::writeRawCsv(a->raw_out, sc.samples);
            if (!a->truth_out.empty()) azimuth::sim::writeTruthCsv(a->truth_out, sc.samples);
            std::fprintf(stderr, "simulate: %s, %zu samples -> %s%s%s\n", sc.name.c_str(),
                         sc.samples.size(), a->raw_out.c_str(), a->truth_out.empty() ? "" : ", ",
                         a->truth_out.c_str());
            return 0;
          }};
}

Command addPaper(CLI::App& app) {
  auto po = std::make_shared<azimuth::paper_report::Options>();
  auto* paperc = app.add_subcommand("paper", "reproduce the paper's experiments on the simulator");
  paperc->add_option("-o,--output,--out", po->out_dir, "output directory")->capture_default_str();
  paperc->add_option("--seed", po->seed, "random seed")->capture_default_str();
  return {paperc, [po] { return azimuth::paper_report::run(*po, std::cout); }};
}

Command addFilters(CLI::App& app) {
  auto a = std::make_shared<FiltersArgs>();
  auto* filters = app.add_subcommand("filters", "list the filters and their parameters");
  filters->add_option("NAME", a->name, "one filter's parameters");
  filters->add_flag("--markdown", a->markdown,
                    "the parameter tables as Markdown (docs/parameters.md)");
  filters->add_flag("--status", a->status,
                    "the bits of fuse's status column (with --markdown: docs/status.md)");
  filters->add_flag("--c-header", a->c_header,
                    "the C API's parameter structs and status bits "
                    "(include/azimuth/azimuth_params.h)");
  return {filters, [a] {
            std::cout << (a->c_header   ? cParamsHeader()
                          : a->status   ? statusHelp(a->markdown)
                          : a->markdown ? filterMarkdown()
                                        : filterHelp(a->name));
            return 0;
          }};
}

}  // namespace azimuth_cli
