// Every example a user copies from README.md and docs/ works as printed (issue 29.1): each line
// of a ```sh block that starts with `azimuth` is run, with the command on PATH (as
// scripts/install.sh leaves it), from a directory laid out like the checkout (examples/ and
// embedded/ beside it, ../shared/data/broad when BROAD is there), and must exit 0.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <string>
#include <vector>

#include "cli_support.hpp"

namespace {

using namespace clitest;

struct Example {
  std::string file, command;
};

/// The `azimuth` lines of the ```sh blocks of one Markdown file (continuation lines joined).
std::vector<Example> examplesOf(const fs::path& md) {
  std::vector<Example> out;
  bool in_sh = false;
  std::string pending;
  for (const auto& raw : lines(readText(md))) {
    std::string l = raw;
    while (!l.empty() && (l.back() == '\r' || l.back() == ' ')) l.pop_back();
    const std::string t = l.substr(std::min(l.find_first_not_of(' '), l.size()));
    if (t.rfind("```", 0) == 0) {
      in_sh = !in_sh && t == "```sh";
      continue;
    }
    if (!in_sh) continue;
    if (!t.empty() && t.back() == '\\') {
      pending += t.substr(0, t.size() - 1) + " ";
      continue;
    }
    const std::string cmd = pending + t;
    pending.clear();
    if (cmd.rfind("azimuth ", 0) == 0) out.push_back({md.filename().string(), cmd});
  }
  return out;
}

TEST(DocsExamples, EveryAzimuthCommandInTheShBlocksOfReadmeAndDocsRunsAsPrinted) {
  const fs::path src = AZIMUTH_SOURCE_DIR;
  std::vector<Example> all = examplesOf(src / "README.md");
  std::vector<fs::path> docs;
  for (const auto& e : fs::directory_iterator(src / "docs"))
    if (e.path().extension() == ".md") docs.push_back(e.path());
  std::sort(docs.begin(), docs.end());  // each file's examples in order, the files by name
  for (const auto& d : docs)
    for (auto& x : examplesOf(d)) all.push_back(x);
  ASSERT_GE(all.size(), 8u) << "the README's quick start alone has three";
  // A directory laid out like the checkout, next to a ../shared.
  const fs::path root = tmp("layout"), work = root / "checkout";
  fs::create_directories(work);
  for (const char* d : {"examples", "embedded"})
    if (!fs::exists(work / d)) fs::create_directory_symlink(src / d, work / d);
  const fs::path broad = AZIMUTH_BROAD_DIR;
  const bool have_broad = fs::exists(broad / "baselines.csv");
  if (have_broad && !fs::exists(root / "shared"))
    fs::create_directory_symlink(fs::canonical(broad).parent_path().parent_path(), root / "shared");
  const std::string path = fs::path(AZIMUTH_CLI).parent_path().string();
  int ran = 0;
  for (const auto& e : all) {
    if (!have_broad && e.command.find("../shared/") != std::string::npos) {
      std::printf("skipped (BROAD not at %s): %s\n", broad.c_str(), e.command.c_str());
      continue;
    }
    const fs::path script = root / "example.sh";
    std::ofstream(script) << "set -o pipefail\nexport PATH=\"" << path << ":$PATH\"\ncd " << work
                          << "\ntimeout 120 bash -c '" << e.command << "'\n";
    const Result r = runShell("bash " + script.string());
    EXPECT_EQ(r.code, 0) << e.file << ": " << e.command << "\n" << r.out.substr(0, 2000);
    ++ran;
  }
  EXPECT_GE(ran, 5);
}

// docs/cli.md is every command's --help (scripts/gen-cli-doc.sh): the option reference the README
// points to cannot drift from the command line.
TEST(DocsExamples, TheCommandLineReferenceIsEveryCommandsHelp) {
  const std::string src = AZIMUTH_SOURCE_DIR;
  const Result r = runShell(src + "/scripts/gen-cli-doc.sh " + AZIMUTH_CLI);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(readText(src + "/docs/cli.md"), r.out)
      << "docs/cli.md is stale: scripts/gen-cli-doc.sh > docs/cli.md";
  for (const char* c : {"## azimuth fuse", "## azimuth stream", "## azimuth calibrate", "--columns",
                        "exit status: 0 done"})
    EXPECT_NE(r.out.find(c), std::string::npos) << c;
}

}  // namespace
