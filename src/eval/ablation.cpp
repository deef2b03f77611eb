#include "azimuth/eval/ablation.hpp"

#include <cstdio>
#include <ostream>

#include "azimuth/run/any_filter.hpp"

namespace azimuth::eval {

std::vector<AblationRow> ablate(const std::string& filter, const std::vector<std::string>& dirs,
                                const EvalOptions& o) {
  std::vector<FilterSpec> specs{parseFilterSpec(filter)};
  for (const auto& p : run::filterInfo(filter).params)
    if (p.is_switch || p.zero_is_off) {
      if (p.default_value == 0.0) continue;  // already off
      specs.push_back(parseFilterSpec(filter + ":" + p.name + "=0"));
    }
  std::vector<AblationRow> rows(specs.size());
  for (size_t j = 0; j < specs.size(); ++j)
    rows[j].variant = j == 0 ? "defaults" : specs[j].label.substr(filter.size() + 1);
  for (const auto& dir : dirs) {
    const auto files = listRecordings(dir);
    const auto results = evaluate(files, specs, o);
    for (size_t j = 0; j < specs.size(); ++j) {
      OrientationError sum;
      double worst = 0;
      std::size_t n = 0;
      for (const auto& r : results) {
        if (r.filter != specs[j].label) continue;
        sum.total += r.rmse.total;
        sum.heading += r.rmse.heading;
        sum.inclination += r.rmse.inclination;
        worst = std::max(worst, r.tilt_excursion_s);
        ++n;
      }
      const double k = n ? 1.0 / static_cast<double>(n) : 0.0;
      rows[j].means.push_back({sum.total * k, sum.heading * k, sum.inclination * k});
      rows[j].worst_excursion.push_back(worst);
    }
  }
  return rows;
}

void printAblation(std::ostream& os, const std::vector<AblationRow>& rows,
                   const std::vector<std::string>& dir_names) {
  os << "| variant |";
  for (const auto& d : dir_names) os << " " << d << " total / heading / inclination [deg] | change | longest tilt excursion > 5 deg [s] |";
  os << "\n|---|";
  for (size_t i = 0; i < dir_names.size(); ++i) os << "---|---|---|";
  os << "\n";
  char buf[128];
  for (const auto& r : rows) {
    os << "| " << r.variant << " |";
    for (size_t i = 0; i < r.means.size(); ++i) {
      std::snprintf(buf, sizeof(buf), " %.2f / %.2f / %.2f | %+.2f | %.1f |", rad2deg(r.means[i].total),
                    rad2deg(r.means[i].heading), rad2deg(r.means[i].inclination),
                    rad2deg(r.means[i].total - rows.front().means[i].total), r.worst_excursion[i]);
      os << buf;
    }
    os << "\n";
  }
}

}  // namespace azimuth::eval
