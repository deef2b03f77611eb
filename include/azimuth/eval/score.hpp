// Scoring filters on recordings with a reference orientation, the BROAD way (host side):
// each filter runs over each trial from its first sample with one parameter set; errors are
// taken on the samples with movement = 1 (or a named mask column) and a valid reference.
#pragma once

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "azimuth/core/math/frames.hpp"
#include "azimuth/eval/metrics.hpp"

namespace azimuth::eval {

/// A filter and its parameters, parsed from "name" or "name:key=value,key=value".
struct FilterSpec {
  std::string name;
  std::map<std::string, double> params;
  std::string label;  ///< the spec as given; names the filter in tables and files
};
FilterSpec parseFilterSpec(const std::string& spec);

struct EvalOptions {
  NavFrame ref_frame = NavFrame::kEnu;  ///< earth frame of the reference quaternions
  double rate_hz = 0;                   ///< > 0: dt = 1/rate instead of time-stamp differences
  std::string mask_column;              ///< empty: "movement" when present, else every sample
  std::size_t plot_points = 1500;       ///< error samples kept per trial for plots
  unsigned jobs = 0;                    ///< worker threads; 0 = the machine's cores
  bool progress = false;                ///< progress line on standard error
  /// The IMU rows lag the reference by this many rows: the estimate of row k is scored against
  /// the reference (and mask) of row k - imu_lag. 0 (the default) is how published figures are
  /// computed; a measured synchronisation offset is a property of the recording, not the filter.
  unsigned imu_lag = 0;
  /// An inclination error above this [rad] counts towards the longest excursion of a trial.
  double tilt_limit = deg2rad(5.0);
};

struct TrialResult {
  std::string trial, filter;
  OrientationError rmse, max;  ///< [rad]
  std::size_t scored = 0, rows = 0;
  /// Longest stretch of scored samples with the inclination error above EvalOptions::tilt_limit
  /// [s].
  double tilt_excursion_s = 0;
  /// The filter's mean normalised innovation squared per degree of freedom over the trial, of
  /// its tilt and heading updates (NaN for filters without them; about 1 when consistent).
  double tilt_nis = std::nan(""), heading_nis = std::nan("");
  std::vector<double> t, total, heading, inclination;  ///< decimated error series [s], [rad]
};

/// Trial name of a recording file: the file name without .csv / .csv.gz.
std::string trialName(const std::string& path);
/// The recordings (*.csv, *.csv.gz) of a directory, sorted, without the metadata tables
/// baselines.csv, zoo.csv and splits.csv and eval's own results.csv and groups.csv. Throws if
/// there are none. An entry that cannot be
/// examined (a symbolic-link loop, a dangling link, no permission) is skipped and, when `skipped`
/// is given, listed there with the reason.
std::vector<std::string> listRecordings(const std::string& dir,
                                        std::vector<std::string>* skipped = nullptr);

TrialResult evaluateTrial(const std::string& file, const FilterSpec& filter, const EvalOptions& o);
/// The reference itself, `delay` rows late, scored like a filter's output (rows where the row
/// is scored and the late reference is valid): the error floor of an estimator that is exact
/// but `delay` rows late, i.e. what a synchronisation offset of that many rows costs every
/// filter. Labelled delayedReferenceLabel(delay).
TrialResult scoreDelayedReference(const std::string& file, unsigned delay, const EvalOptions& o);
std::string delayedReferenceLabel(unsigned delay);

/// Every filter on every file, in parallel; results ordered by file, then filter. Throws the
/// first error.
std::vector<TrialResult> evaluate(const std::vector<std::string>& files,
                                  const std::vector<FilterSpec>& filters, const EvalOptions& o);

/// The same, going on past failures: results[i] and errors[i] for file i / filters.size(),
/// filter i % filters.size(); errors[i] is empty where the run succeeded (else results[i] holds
/// only the trial and filter names).
struct EvalRun {
  std::vector<TrialResult> results;
  std::vector<std::string> errors;
};
EvalRun evaluateEach(const std::vector<std::string>& files, const std::vector<FilterSpec>& filters,
                     const EvalOptions& o);

/// A recording (or a filter on it) that could not be scored, and why.
struct EvalFailure {
  std::string trial, filter, reason;
};

/// trial -> group names, from a CSV with columns `trial` and `groups` ('|'-separated), such as
/// ../shared/data/broad/baselines.csv.
std::map<std::string, std::vector<std::string>> loadGroups(const std::string& path);
/// trial -> "half N": the tuning protocol's split, a CSV with columns `trial` and `half` (such as
/// ../shared/data/broad/splits.csv; any label, "1" and "2" there). Defaults are tuned on one
/// half and validated on the other, so each figure can say whether it is in-sample.
std::map<std::string, std::vector<std::string>> loadSplit(const std::string& path);
/// Groups from NAME=PATTERN rules: a trial belongs to NAME when its name matches the glob
/// PATTERN ('*' any characters, '?' one), e.g. magnets=*magnet*.
std::map<std::string, std::vector<std::string>> groupsFromPatterns(
    const std::vector<std::string>& trials, const std::vector<std::string>& rules);

/// Published per-trial figures [deg]: filter -> trial -> errors. From a CSV with `trial` and
/// columns named <filter>_total_deg, <filter>_heading_deg, <filter>_inclination_deg.
using Baselines = std::map<std::string, std::map<std::string, OrientationError>>;
Baselines loadBaselines(const std::string& path);

}  // namespace azimuth::eval
