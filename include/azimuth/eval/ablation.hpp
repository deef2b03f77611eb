// Ablation (host side): a filter with each of its features switched off in turn, scored on one
// or more data sets. A feature is a parameter that is a switch, or one whose 0 means off.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "azimuth/eval/score.hpp"

namespace azimuth::eval {

struct AblationRow {
  std::string variant;                  ///< "defaults" or "name=0"
  std::vector<OrientationError> means;  ///< per data set: mean of per-trial RMSE [rad]
  std::vector<double> worst_excursion;  ///< per data set: longest tilt excursion [s]
};

/// Scores `filter` with its defaults and with each feature off, on every data directory.
std::vector<AblationRow> ablate(const std::string& filter, const std::vector<std::string>& dirs,
                                const EvalOptions& o);

/// The rows as a Markdown table (degrees; the change of the mean total against the defaults).
void printAblation(std::ostream& os, const std::vector<AblationRow>& rows,
                   const std::vector<std::string>& dir_names);

}  // namespace azimuth::eval
