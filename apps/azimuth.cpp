// The azimuth command line: one subcommand per file (apps/cmd_*.cpp), thin over the libraries.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <vector>

#include "azimuth/io/output.hpp"
#include "cli_common.hpp"

int main(int argc, char** argv) {
  namespace cli = azimuth_cli;
  CLI::App app{"azimuth: magnetic orientation from magnetometer, accelerometer and gyroscope",
               "azimuth"};  // the name in every usage line, however it was started
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("azimuth ") + AZIMUTH_VERSION);
  const std::vector<cli::Command> commands = {
      cli::addFuse(app),      cli::addStream(app),   cli::addReplay(app),
      cli::addCalibrate(app), cli::addSimulate(app), cli::addPaper(app),
      cli::addEval(app),      cli::addAblate(app),   cli::addFilters(app)};
  app.footer(
      "exit status: 0 done; 1 the run failed (the reason on stderr: an unreadable input, units "
      "that do not fit, an output with no orientation in it); 2 a usage error (an unknown option, "
      "a bad or missing value)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version end the parse with status 0; every other parse error is a usage
    // error, 2, as most tools use it (CLI11 would return its own codes, 105 and up).
    return app.exit(e) == 0 ? 0 : 2;
  }
  // An interrupted batch run leaves no temporary output behind (the live commands install their
  // own stop handlers, and finish their outputs on the way out).
  azimuth::io::installTemporaryCleanup();
  try {
    for (const auto& c : commands)
      if (*c.app) return c.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "azimuth: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
