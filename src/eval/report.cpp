#include "azimuth/eval/report.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <set>
#include <sstream>

#include "azimuth/core/math/types.hpp"
#include "azimuth/eval/html.hpp"
#include "azimuth/eval/plot.hpp"

namespace azimuth::eval {

namespace {
double deg(double rad) {
  return rad2deg(rad);
}

std::vector<std::string> filterOrder(const std::vector<TrialResult>& results) {
  std::vector<std::string> out;
  for (const auto& r : results)
    if (std::find(out.begin(), out.end(), r.filter) == out.end()) out.push_back(r.filter);
  return out;
}
std::string fmt(const char* f, double a, double b, double c) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), f, a, b, c);
  return buf;
}
// JSON has no NaN: a number, or null where there is none.
nlohmann::json jsonNumber(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}
std::string fmt1(const char* f, double a) {
  char buf[48];
  std::snprintf(buf, sizeof(buf), f, a);
  return buf;
}
// A CSV field, quoted when it holds a comma or a quote (filter labels such as "qkf:a=1,b=2").
std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}
std::string safeName(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-' && c != '.') c = '_';
  return s;
}
}  // namespace

std::vector<GroupMean> groupMeans(const std::vector<TrialResult>& results,
                                  const std::map<std::string, std::vector<std::string>>& groups,
                                  const Baselines& baselines) {
  std::vector<std::string> trials, group_names{"all"};
  for (const auto& r : results)
    if (std::find(trials.begin(), trials.end(), r.trial) == trials.end()) trials.push_back(r.trial);
  for (const auto& t : trials) {
    auto it = groups.find(t);
    if (it == groups.end()) continue;
    for (const auto& g : it->second)
      if (g != "all" && g != "all_trials" &&
          std::find(group_names.begin(), group_names.end(), g) == group_names.end())
        group_names.push_back(g);
  }
  auto inGroup = [&](const std::string& trial, const std::string& g) {
    if (g == "all") return true;
    auto it = groups.find(trial);
    return it != groups.end() &&
           std::find(it->second.begin(), it->second.end(), g) != it->second.end();
  };
  std::vector<GroupMean> out;
  for (const auto& g : group_names) {
    for (const auto& f : filterOrder(results)) {
      GroupMean m{g, f, {}, 0, false};
      for (const auto& r : results) {
        if (r.filter != f || !inGroup(r.trial, g)) continue;
        m.rmse.total += r.rmse.total;
        m.rmse.heading += r.rmse.heading;
        m.rmse.inclination += r.rmse.inclination;
        ++m.trials;
      }
      if (m.trials == 0) continue;
      const double n = static_cast<double>(m.trials);
      m.rmse = {m.rmse.total / n, m.rmse.heading / n, m.rmse.inclination / n};
      out.push_back(m);
    }
    for (const auto& [name, per_trial] : baselines) {
      GroupMean m{g, name, {}, 0, true};
      for (const auto& t : trials) {
        auto it = per_trial.find(t);
        if (it == per_trial.end() || !inGroup(t, g)) continue;
        m.rmse.total += deg2rad(it->second.total);
        m.rmse.heading += deg2rad(it->second.heading);
        m.rmse.inclination += deg2rad(it->second.inclination);
        ++m.trials;
      }
      if (m.trials == 0) continue;
      const double n = static_cast<double>(m.trials);
      m.rmse = {m.rmse.total / n, m.rmse.heading / n, m.rmse.inclination / n};
      out.push_back(m);
    }
  }
  return out;
}

void printTables(std::ostream& os, const std::vector<TrialResult>& results,
                 const std::vector<GroupMean>& means, const Baselines& baselines) {
  os << "Per trial: RMSE total / heading / inclination, max total [deg]; for filters that have\n"
        "them the mean normalised innovation squared per degree of freedom of the tilt and\n"
        "heading updates (about 1 when the filter's covariance is honest)\n";
  std::string last;
  for (const auto& r : results) {
    if (r.trial != last) {
      os << r.trial << "\n";
      last = r.trial;
      for (const auto& [name, per_trial] : baselines) {
        auto it = per_trial.find(r.trial);
        if (it == per_trial.end()) continue;
        char buf[160];
        std::snprintf(buf, sizeof(buf), "  %-40s %7.2f %7.2f %7.2f\n", publishedLabel(name).c_str(),
                      it->second.total, it->second.heading, it->second.inclination);
        os << buf;
      }
    }
    char buf[200];
    std::snprintf(buf, sizeof(buf), "  %-40s %7.2f %7.2f %7.2f %7.2f", r.filter.c_str(),
                  deg(r.rmse.total), deg(r.rmse.heading), deg(r.rmse.inclination),
                  deg(r.max.total));
    os << buf;
    if (std::isfinite(r.tilt_nis) || std::isfinite(r.heading_nis)) {
      std::snprintf(buf, sizeof(buf), "   NIS tilt %.2f heading %.2f", r.tilt_nis, r.heading_nis);
      os << buf;
    }
    os << "\n";
  }
  os << "\nPer group: mean of per-trial RMSE, total / heading / inclination [deg]\n";
  last.clear();
  for (const auto& m : means) {
    if (m.group != last) {
      os << m.group << "\n";
      last = m.group;
    }
    char buf[200];
    std::snprintf(buf, sizeof(buf), "  %-40s %7.2f %7.2f %7.2f  (%zu trials)\n",
                  (m.baseline ? publishedLabel(m.filter) : m.filter).c_str(), deg(m.rmse.total),
                  deg(m.rmse.heading), deg(m.rmse.inclination), m.trials);
    os << buf;
  }
}

namespace {

std::string label(const GroupMean& m) {
  // Our filters by name, published baselines so that they cannot be taken for ours.
  return m.baseline ? publishedLabel(m.filter) : m.filter;
}

template <typename V>
std::size_t indexOf(const V& v, const typename V::value_type& x) {
  return static_cast<std::size_t>(std::find(v.begin(), v.end(), x) - v.begin());
}

template <typename V>
void addUnique(V& v, const typename V::value_type& x) {
  if (std::find(v.begin(), v.end(), x) == v.end()) v.push_back(x);
}

std::string cellText(double t, double h, double i) {
  return fmt("%.2f / %.2f / %.2f", t, h, i);
}

/// The rows and columns of the report: trials and groups in order of appearance, and the filters
/// (ours, then the published baselines, by label).
struct ReportAxes {
  std::vector<std::string> trials, groups, filters;
  ReportAxes(const std::vector<TrialResult>& results, const std::vector<GroupMean>& means) {
    for (const auto& r : results) addUnique(trials, r.trial);
    for (const auto& m : means) {
      addUnique(groups, m.group);
      addUnique(filters, label(m));
    }
  }
};

void writeResultsCsv(const std::string& dir, const std::vector<TrialResult>& results) {
  namespace fs = std::filesystem;
  {
    std::ostringstream f;
    f << "trial,filter,total_rmse_deg,heading_rmse_deg,inclination_rmse_deg,total_max_deg,"
         "heading_max_deg,inclination_max_deg,tilt_excursion_s,scored_samples,rows,tilt_nis,"
         "heading_nis\n";
    for (const auto& r : results) {
      f << csvField(r.trial) << "," << csvField(r.filter) << ","
        << fmt("%.4f,%.4f,%.4f", deg(r.rmse.total), deg(r.rmse.heading), deg(r.rmse.inclination))
        << ","
        << fmt("%.4f,%.4f,%.4f", deg(r.max.total), deg(r.max.heading), deg(r.max.inclination))
        << "," << fmt1("%.3f", r.tilt_excursion_s) << "," << r.scored << "," << r.rows << ","
        << fmt1("%.4f", r.tilt_nis) << "," << fmt1("%.4f", r.heading_nis) << "\n";
    }
    writeFile((fs::path(dir) / "results.csv").string(), f.str());
  }
}

void writeGroupsCsv(const std::string& dir, const std::vector<GroupMean>& means) {
  namespace fs = std::filesystem;
  {
    std::ostringstream f;
    f << "group,filter,trials,total_rmse_deg,heading_rmse_deg,inclination_rmse_deg,published\n";
    for (const auto& m : means)
      f << csvField(m.group) << "," << csvField(m.filter) << "," << m.trials << ","
        << fmt("%.4f,%.4f,%.4f", deg(m.rmse.total), deg(m.rmse.heading), deg(m.rmse.inclination))
        << "," << (m.baseline ? 1 : 0) << "\n";
    writeFile((fs::path(dir) / "groups.csv").string(), f.str());
  }
}

void writeResultsJson(const std::string& dir, const std::vector<TrialResult>& results,
                      const std::vector<GroupMean>& means,
                      const std::vector<EvalFailure>& failures) {
  namespace fs = std::filesystem;
  {
    nlohmann::json j;
    j["units"] = "deg";
    for (const auto& r : results)
      j["trials"].push_back({{"trial", r.trial},
                             {"filter", r.filter},
                             {"total_rmse_deg", deg(r.rmse.total)},
                             {"heading_rmse_deg", deg(r.rmse.heading)},
                             {"inclination_rmse_deg", deg(r.rmse.inclination)},
                             {"total_max_deg", deg(r.max.total)},
                             {"heading_max_deg", deg(r.max.heading)},
                             {"inclination_max_deg", deg(r.max.inclination)},
                             {"tilt_excursion_s", r.tilt_excursion_s},
                             {"scored_samples", r.scored},
                             {"rows", r.rows},
                             {"tilt_nis", jsonNumber(r.tilt_nis)},
                             {"heading_nis", jsonNumber(r.heading_nis)}});
    for (const auto& m : means)
      j["groups"].push_back({{"group", m.group},
                             {"filter", m.filter},
                             {"trials", m.trials},
                             {"published", m.baseline},
                             {"total_rmse_deg", deg(m.rmse.total)},
                             {"heading_rmse_deg", deg(m.rmse.heading)},
                             {"inclination_rmse_deg", deg(m.rmse.inclination)}});
    j["failures"] = nlohmann::json::array();
    for (const auto& f : failures)
      j["failures"].push_back({{"trial", f.trial}, {"filter", f.filter}, {"reason", f.reason}});
    writeFile((fs::path(dir) / "results.json").string(), j.dump(2) + "\n");
  }
}

/// Error over time per trial: one plot each; returns their files.
std::vector<std::string> trialPlots(const std::string& dir, const std::vector<TrialResult>& results,
                                    const ReportAxes& axes) {
  namespace fs = std::filesystem;
  std::vector<std::string> pages;
  for (const auto& t : axes.trials) {
    LineChart c;
    c.title = t + ": total orientation error";
    c.x_label = "time [s]";
    c.y_label = "error [deg]";
    for (const auto& r : results) {
      if (r.trial != t) continue;
      Series s{r.filter, r.t, {}, "", false};
      for (double v : r.total) s.y.push_back(deg(v));
      c.series.push_back(std::move(s));
    }
    const std::string file = "plots/error_" + safeName(t) + ".svg";
    writeFile((fs::path(dir) / file).string(), toSvg(c));
    pages.push_back(file);
  }
  return pages;
}

/// Group means per filter, and the heading / inclination split over all trials; their files.
std::vector<std::string> groupCharts(const std::string& dir, const std::vector<GroupMean>& means,
                                     const ReportAxes& axes) {
  namespace fs = std::filesystem;
  const auto& groups = axes.groups;
  const auto& filters = axes.filters;
  BarChart b;
  b.title = "Mean total RMSE per group";
  b.y_label = "total RMSE [deg]";
  b.categories = groups;
  for (const auto& f : filters) {
    Series s{f, {}, std::vector<double>(groups.size(), std::nan("")), "", false};
    for (const auto& m : means)
      if (label(m) == f) s.y[indexOf(groups, m.group)] = deg(m.rmse.total);
    b.series.push_back(std::move(s));
  }
  writeFile((fs::path(dir) / "plots/groups_total.svg").string(), toSvg(b));
  // The split of the error over all trials: heading and inclination beside each other.
  BarChart split;
  split.title = "Heading and inclination RMSE, mean over all trials";
  split.y_label = "RMSE [deg]";
  split.categories = filters;
  Series h{"heading", {}, std::vector<double>(filters.size(), std::nan("")), "#1f77b4", false};
  Series i{"inclination", {}, std::vector<double>(filters.size(), std::nan("")), "#ff7f0e", false};
  for (const auto& m : means) {
    if (m.group != "all") continue;
    const std::size_t fi = indexOf(filters, label(m));
    h.y[fi] = deg(m.rmse.heading);
    i.y[fi] = deg(m.rmse.inclination);
  }
  split.series = {h, i};
  writeFile((fs::path(dir) / "plots/split_all.svg").string(), toSvg(split));
  return {"plots/groups_total.svg", "plots/split_all.svg"};
}

/// Rows = groups, columns = every filter and baseline; each cell total / heading / inclination,
/// the lowest total of the row marked.
HtmlTable groupTable(const std::vector<GroupMean>& means, const ReportAxes& axes) {
  HtmlTable gt;
  gt.caption = "Mean of per-trial RMSE per group, total / heading / inclination [deg]";
  gt.header = {"group", "trials"};
  for (const auto& f : axes.filters) gt.header.push_back(f);
  for (const auto& g : axes.groups) {
    std::vector<HtmlCell> row(axes.filters.size() + 2);
    row[0].text = g;
    double best = 1e300;
    int best_i = -1;
    for (const auto& m : means) {
      if (m.group != g) continue;
      const std::size_t fi = indexOf(axes.filters, label(m));
      auto& c = row[fi + 2];
      c.text = cellText(deg(m.rmse.total), deg(m.rmse.heading), deg(m.rmse.inclination));
      c.numeric = true;
      c.reference = m.baseline;
      if (!m.baseline) row[1] = {std::to_string(m.trials), false, true, false};
      if (m.rmse.total < best) {
        best = m.rmse.total;
        best_i = static_cast<int>(fi) + 2;
      }
    }
    if (best_i >= 0) row[static_cast<std::size_t>(best_i)].best = true;
    gt.rows.push_back(row);
  }
  return gt;
}

/// The filters' mean normalised innovation squared per degree of freedom, tilt / heading, per
/// trial; empty when no filter reports them.
HtmlTable innovationTable(const std::vector<TrialResult>& results, const ReportAxes& axes) {
  HtmlTable t;
  t.caption = "Mean normalised innovation squared per degree of freedom, tilt / heading (1 for an "
              "honest covariance)";
  std::vector<std::string> filters;
  for (const auto& r : results)
    if (std::isfinite(r.tilt_nis) || std::isfinite(r.heading_nis)) addUnique(filters, r.filter);
  if (filters.empty()) return t;
  t.header = {"trial"};
  for (const auto& f : filters) t.header.push_back(f);
  for (const auto& trial : axes.trials) {
    std::vector<HtmlCell> row(filters.size() + 1);
    row[0].text = trial;
    for (const auto& r : results)
      if (r.trial == trial && indexOf(filters, r.filter) < filters.size())
        row[indexOf(filters, r.filter) + 1] = {fmt("%.2f / %.2f", r.tilt_nis, r.heading_nis, 0),
                                               false, true, false};
    t.rows.push_back(row);
  }
  return t;
}

/// Rows = trials, columns = every filter and baseline, as groupTable.
HtmlTable trialTable(const std::vector<TrialResult>& results, const Baselines& baselines,
                     const ReportAxes& axes) {
  HtmlTable tt;
  tt.caption = "RMSE per trial, total / heading / inclination [deg]";
  tt.header = {"trial"};
  for (const auto& f : axes.filters) tt.header.push_back(f);
  for (const auto& t : axes.trials) {
    std::vector<HtmlCell> row(axes.filters.size() + 1);
    row[0].text = t;
    double best = 1e300;
    std::size_t best_i = 0;
    const auto put = [&](const std::string& f, double tot, double h, double inc, bool published) {
      const std::size_t fi = indexOf(axes.filters, f);
      if (fi == axes.filters.size()) return;
      row[fi + 1] = {cellText(tot, h, inc), false, true, published};
      if (tot < best) {
        best = tot;
        best_i = fi + 1;
      }
    };
    for (const auto& r : results)
      if (r.trial == t)
        put(r.filter, deg(r.rmse.total), deg(r.rmse.heading), deg(r.rmse.inclination), false);
    for (const auto& [name, per_trial] : baselines) {
      const auto it = per_trial.find(t);
      if (it != per_trial.end())
        put(publishedLabel(name), it->second.total, it->second.heading, it->second.inclination,
            true);
    }
    if (best_i > 0) row[best_i].best = true;
    tt.rows.push_back(row);
  }
  return tt;
}

}  // namespace

void writeReport(const std::string& dir, const std::vector<TrialResult>& results,
                 const std::vector<GroupMean>& means, const Baselines& baselines,
                 const std::vector<EvalFailure>& failures) {
  namespace fs = std::filesystem;
  fs::create_directories(fs::path(dir) / "plots");
  writeResultsCsv(dir, results);
  writeGroupsCsv(dir, means);
  writeResultsJson(dir, results, means, failures);
  const ReportAxes axes(results, means);
  const std::vector<std::string> pages = trialPlots(dir, results, axes);
  const std::vector<std::string> group_pages = groupCharts(dir, means, axes);

  HtmlPage page;
  page.title = "Orientation errors";
  page.raw(
      "<p>RMSE over the scored samples (movement = 1, valid reference), the BROAD recipe "
      "(docs/evaluation.md). Columns named <i>published:&hellip;</i> are figures published "
      "with the data set, not computed here. &#9733; marks the lowest total of a row. Files: "
      "<a href='results.csv'>results.csv</a>, <a href='results.json'>results.json</a>, "
      "<a href='groups.csv'>groups.csv</a>.</p>\n");
  if (!failures.empty()) {
    HtmlTable ft;
    ft.caption = std::to_string(failures.size()) + " runs could not be scored";
    ft.header = {"trial", "filter", "reason"};
    for (const auto& f : failures) ft.rows.push_back({{f.trial}, {f.filter}, {f.reason}});
    page.h2("Failures");
    page.raw(toHtml(ft));
  }
  page.h2("Group means");
  page.raw(toHtml(groupTable(means, axes)));
  page.raw(figureHtml("Mean total RMSE per group; heading and inclination over all trials",
                      group_pages));
  page.h2("Per trial");
  page.raw(toHtml(trialTable(results, baselines, axes)));
  const HtmlTable nis = innovationTable(results, axes);
  if (!nis.rows.empty()) {
    page.h2("Self-consistency");
    page.raw(toHtml(nis));
  }
  page.h2("Error over time");
  page.paragraph(
      "Total orientation error of each filter, the maximum of each plotted bin; gaps where no "
      "sample is scored.");
  for (std::size_t k = 0; k < pages.size(); ++k) page.raw(figureHtml(axes.trials[k], {pages[k]}));
  writeFile((fs::path(dir) / "index.html").string(), page.str());
}

std::string publishedLabel(const std::string& name) {
  return "published:" + name;
}

}  // namespace azimuth::eval
