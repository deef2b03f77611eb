// `azimuth paper`: reproduces the experiments of Chu et al. 2017 on the simulator — the
// calibration sessions and their results (Table 1, k_m, b_m, Table 3, eq. 17, Fig. 1), the
// heading accuracy of three magnetometer calibrations (Table 4, Fig. 2), and the fusion modes
// (Mode 1 static, Mode 2(a) roll-dynamic, Mode 2(b) pitch-dynamic; Table 5, Figs. 3-5) — and
// prints every figure computed on the spot beside the paper's own, labelled as such.
#pragma once

#include <iosfwd>
#include <string>

namespace azimuth::paper_report {

struct Options {
  std::string out_dir = "paper-output";
  unsigned seed = 1;
};

/// Runs everything, prints the tables to `os`, writes CSV data, SVG plots and index.html into
/// out_dir. Returns 0.
int run(const Options& o, std::ostream& os);

}  // namespace azimuth::paper_report
