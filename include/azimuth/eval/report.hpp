// Tables, files and plots of an evaluation (host side): `azimuth eval` and `azimuth paper`.
#pragma once

#include <iosfwd>
#include <map>
#include <string>
#include <vector>

#include "azimuth/eval/score.hpp"

namespace azimuth::eval {

struct GroupMean {
  std::string group, filter;
  OrientationError rmse;  ///< mean of per-trial RMSE [rad]
  std::size_t trials = 0;
  bool baseline = false;  ///< published figures, not computed here
};

/// Per-group means of per-trial RMSE for our filters and for the baselines (over the trials the
/// results cover). Every trial is in group "all"; `groups` adds more.
std::vector<GroupMean> groupMeans(const std::vector<TrialResult>& results,
                                  const std::map<std::string, std::vector<std::string>>& groups,
                                  const Baselines& baselines);

/// Prints the per-trial table and the per-group table (degrees).
void printTables(std::ostream& os, const std::vector<TrialResult>& results,
                 const std::vector<GroupMean>& means, const Baselines& baselines);

/// The label of a published baseline in tables and plots ("published:vqf"), so that it cannot be
/// mistaken for one of this project's filters.
std::string publishedLabel(const std::string& name);

/// Writes results.csv, results.json, groups.csv, plots (SVG) and index.html into `dir`; the
/// failures go into results.json and the page.
void writeReport(const std::string& dir, const std::vector<TrialResult>& results,
                 const std::vector<GroupMean>& means, const Baselines& baselines,
                 const std::vector<EvalFailure>& failures = {});

}  // namespace azimuth::eval
