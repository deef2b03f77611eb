// The report pages as a user sees them: `azimuth paper` and `azimuth eval` pages rendered in a
// real headless browser (Debian's chromium). A probe script injected into a copy of each page
// waits for the load event and records the rendered text (innerText, so text the browser swallowed
// as a tag is missing), whether every image decoded, and every error event or console error.
// Skipped, saying so, where no browser is installed ($AZIMUTH_CHROMIUM names one).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdlib>

#include "cli_support.hpp"

using namespace clitest;

namespace {

std::string findBrowser() {
  if (const char* env = std::getenv("AZIMUTH_CHROMIUM")) return env;
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"})
    if (fs::exists(p)) return p;
  return "";
}

struct Rendered {
  std::vector<std::string> images_ok, images_broken, errors;
  std::string text;
};

std::string unescape(std::string s) {
  const std::pair<const char*, const char*> ents[] = {{"&lt;", "<"},    {"&gt;", ">"},
                                                      {"&quot;", "\""}, {"&#39;", "'"},
                                                      {"&nbsp;", " "},  {"&amp;", "&"}};
  for (const auto& [from, to] : ents)
    for (std::size_t i = 0; (i = s.find(from, i)) != std::string::npos; i += std::string(to).size())
      s.replace(i, std::string(from).size(), to);
  return s;
}

/// Renders `page` (an HTML file) in the browser and returns what the probe saw.
Rendered render(const std::string& browser, const fs::path& page) {
  std::string html = readText(page);
  const std::string head =
      "<script>window.__errors=[];window.addEventListener('error',function(e){__errors.push("
      "String(e.message||(e.target&&(e.target.src||e.target.href))||'error'));},true);"
      "var __ce=console.error;console.error=function(){__errors.push('console.error: '+"
      "Array.prototype.join.call(arguments,' '));__ce.apply(console,arguments);};</script>";
  const std::string tail =
      "<script>window.addEventListener('load',function(){var im=[].slice.call(document.images)"
      ".map(function(i){return (i.complete&&i.naturalWidth>0?'OK ':'BROKEN ')+i.getAttribute("
      "'src');});var t=document.body.innerText;var p=document.createElement('pre');p.id="
      "'azimuth-probe';p.textContent='IMAGES\\n'+im.join('\\n')+'\\nERRORS\\n'+__errors.join("
      "'\\n')+'\\nTEXT\\n'+t;document.body.appendChild(p);});</script>";
  const auto h = html.find("<head>");
  const auto b = html.rfind("</body>");
  EXPECT_NE(h, std::string::npos);
  EXPECT_NE(b, std::string::npos);
  if (h == std::string::npos || b == std::string::npos) return {};
  html.insert(b, tail);
  html.insert(h + 6, head);
  const fs::path probe = page.parent_path() / "probe.html";
  std::ofstream(probe) << html;
  const fs::path dom = page.parent_path() / "probe_dom.html";
  const std::string cmd = browser +
                          " --headless --no-sandbox --disable-gpu --allow-file-access-from-files"
                          " --virtual-time-budget=10000 --dump-dom 'file://" +
                          fs::absolute(probe).string() + "' > '" + dom.string() + "' 2>/dev/null";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const std::string out = readText(dom);
  fs::remove(probe);
  const auto at = out.find("<pre id=\"azimuth-probe\">");
  EXPECT_NE(at, std::string::npos) << "the probe did not run: " << out.substr(0, 300);
  if (at == std::string::npos) return {};
  const auto end = out.find("</pre>", at);
  const std::string probe_text = unescape(out.substr(at + 24, end - at - 24));
  Rendered r;
  const auto images = probe_text.find("IMAGES\n"), errors = probe_text.find("\nERRORS\n"),
             text = probe_text.find("\nTEXT\n");
  for (const auto& l : lines(probe_text.substr(images + 7, errors - images - 7))) {
    if (l.rfind("OK ", 0) == 0) r.images_ok.push_back(l.substr(3));
    if (l.rfind("BROKEN ", 0) == 0) r.images_broken.push_back(l.substr(7));
  }
  for (const auto& l : lines(probe_text.substr(errors + 8, text - errors - 8)))
    if (!l.empty()) r.errors.push_back(l);
  r.text = probe_text.substr(text + 6);
  return r;
}

}  // namespace

// The main job's page: every table and figure of the paper, in its order, rendered as text (an
// unescaped '<' in a table once made the browser drop Tables 1, 3, 4 and 5), every plot decoded.
TEST(ReportPages, PaperPageShowsEveryTableAndFigureInTheBrowser) {
  const std::string browser = findBrowser();
  if (browser.empty()) GTEST_SKIP() << "no chromium found (install Debian's chromium): skipped";
  const fs::path out = tmp("paper");
  const Result r = runCli("paper --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const Rendered page = render(browser, out / "index.html");
  EXPECT_TRUE(page.errors.empty()) << page.errors.front();
  EXPECT_TRUE(page.images_broken.empty()) << page.images_broken.front();
  EXPECT_GE(page.images_ok.size(), 20u);  // Figs. 1, 2 and 3 x 6 panels of Figs. 3-5
  // Headings in the paper's order (Fig. 4 roll before Fig. 5 pitch, as the paper numbers them).
  std::size_t last = 0;
  for (const char* h : {"Table 1:", "Fig. 1:", "Table 3:", "Eq. 17:", "Table 4:", "Fig. 2:",
                        "Fig. 3:", "Fig. 4:", "Fig. 5:", "Table 5:"}) {
    const auto at = page.text.find(h, last);
    EXPECT_NE(at, std::string::npos) << h << " missing or out of order";
    if (at != std::string::npos) last = at;
  }
  // A known figure of each table, as the run reported it (summary.json).
  const auto summary = nlohmann::json::parse(readText(out / "summary.json"));
  ASSERT_TRUE(summary.contains("shown"));
  for (const auto& [key, value] : summary["shown"].items())
    EXPECT_NE(page.text.find(value.get<std::string>()), std::string::npos)
        << key << " = " << value << " not rendered";
  EXPECT_FALSE(summary["shown"]["table5_qkf_paper_static"].get<std::string>().empty());
}

// The eval page: the tables of numbers with every filter beside the published baselines (named
// published:...), the plots decoded.
TEST(ReportPages, EvalPageShowsItsTablesInTheBrowser) {
  const std::string browser = findBrowser();
  if (browser.empty()) GTEST_SKIP() << "no chromium found (install Debian's chromium): skipped";
  const fs::path data = tmp("zoo");
  ASSERT_EQ(runCli("simulate zoo --count 2 -o " + data.string()).code, 0);
  std::vector<std::string> trials;
  for (const auto& e : fs::directory_iterator(data)) {
    const std::string n = e.path().filename().string();
    if (n.size() > 7 && n.substr(n.size() - 7) == ".csv.gz")
      trials.push_back(n.substr(0, n.size() - 7));
  }
  ASSERT_EQ(trials.size(), 2u);
  // Published figures for the first trial, in the BROAD baselines layout.
  std::ofstream(data / "baselines.csv")
      << "trial,groups,vqf_total_deg,vqf_heading_deg,vqf_inclination_deg\n"
      << trials[0] << ",demo,1.25,1.00,0.75\n";
  const fs::path out = tmp("evalout");
  const Result r =
      runCli("eval --data " + data.string() + " --filter qkf --filter madgwick --baselines " +
             (data / "baselines.csv").string() + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const Rendered page = render(browser, out / "index.html");
  EXPECT_TRUE(page.errors.empty()) << page.errors.front();
  EXPECT_TRUE(page.images_broken.empty()) << page.images_broken.front();
  EXPECT_GE(page.images_ok.size(), 4u);  // two group charts and one per trial
  for (const char* h : {"Group means", "Per trial", "Error over time", "published:vqf", "qkf",
                        "madgwick", "1.25 / 1.00 / 0.75"})
    EXPECT_NE(page.text.find(h), std::string::npos) << h;
  for (const auto& t : trials) EXPECT_NE(page.text.find(t), std::string::npos) << t;
  // Each trial's qkf figure, from results.csv, appears as rendered.
  std::istringstream csv(readText(out / "results.csv"));
  std::string line;
  int found = 0;
  while (std::getline(csv, line)) {
    // trial,filter,total,heading,inclination,...
    std::vector<std::string> f;
    std::istringstream fields(line);
    for (std::string x; std::getline(fields, x, ',');) f.push_back(x);
    if (f.size() < 5 || f[1] != "qkf") continue;
    char want[64];
    std::snprintf(want, sizeof(want), "%.2f / %.2f / %.2f", std::stod(f[2]), std::stod(f[3]),
                  std::stod(f[4]));
    EXPECT_NE(page.text.find(want), std::string::npos) << want;
    ++found;
  }
  EXPECT_EQ(found, 2);
}

// The calibrate noise page: the three sensors' Allan charts (inline SVG, with their titles and
// legends as text) and the tables of the fits and the parameters, rendered without an error.
TEST(ReportPages, NoisePageShowsTheAllanChartsAndTheFitsInTheBrowser) {
  const std::string browser = findBrowser();
  if (browser.empty()) GTEST_SKIP() << "no chromium found (install Debian's chromium): skipped";
  const fs::path rest = tmp("rest.csv.gz"), page = tmp("noise.html");
  ASSERT_EQ(runCli("simulate zoo-rest --member 5 --duration 90 -o " + rest.string()).code, 0);
  const Result r = runCli("calibrate noise " + rest.string() + " -o " + tmp("n.json").string() +
                          " --page " + page.string());
  ASSERT_EQ(r.code, 0) << r.out;
  const Rendered shown = render(browser, page);
  EXPECT_TRUE(shown.errors.empty()) << shown.errors.front();
  for (const char* s : {"Gyroscope: Allan deviation", "Accelerometer: Allan deviation",
                        "Magnetometer: Allan deviation", "x measured", "z fit", "white N/sqrt(tau)",
                        "Fits per axis", "The default filter's noise parameters", "gyr_noise_deg"})
    EXPECT_NE(shown.text.find(s), std::string::npos) << s << " not rendered";
  // The charts are drawn: points and lines in each of the three SVGs.
  const std::string html = readText(page);
  std::size_t svgs = 0, circles = 0;
  for (std::size_t i = 0; (i = html.find("<svg", i)) != std::string::npos; ++i) ++svgs;
  for (std::size_t i = 0; (i = html.find("<circle", i)) != std::string::npos; ++i) ++circles;
  EXPECT_EQ(svgs, 3u);
  EXPECT_GT(circles, 9u * 20);
}
