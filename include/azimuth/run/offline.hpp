// The offline smoother (host side): `fuse --offline`, `eval --filter qkf-offline`, Python's
// Filter.smooth. docs/offline.md derives it.
//
// A Rauch-Tung-Striebel smoother over the default filter's own error state (attitude in n, gyro
// bias in b): qkf runs forward, unchanged, and at the end of each measurement interval its tap
// (core Qkf's) gives the interval's prediction terms, corrections and measurements; a Kalman
// filter of the smoother's own re-solves that linearised problem about qkf's trajectory with every
// measurement's full gain, and the backward pass carries what the later intervals learnt back
// through the same model. Rows between interval ends take the correction interpolated along the
// strapdown path they lie on. With hindsight, the decisions about the field and about
// accelerations are made twice: qkf also runs over the recording reversed in time, and where a
// stretch it rejected meets one the forward pass rejected, the whole stretch is withheld from the
// re-solve, so a disturbance is rejected from its start to its end.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "azimuth/io/imu_csv.hpp"
#include "azimuth/run/fuse.hpp"

namespace azimuth::run {

struct SmootherOptions {
  /// Decisions with hindsight: a stretch of rows that qkf run over the reversed recording
  /// rejected (a magnetic disturbance, a sustained acceleration), where it meets rows that qkf run
  /// forward rejected, is withheld from the re-solve with those rows.
  bool hindsight = true;
};

struct SmootherSummary {
  long intervals = 0;  ///< measurement intervals smoothed
  long cuts = 0;       ///< intervals the smoothing does not cross (a re-acquisition, a restart)
  long mag_rejected_forward = 0, mag_rejected_backward = 0;  ///< rows, the decision passes
  long acc_rejected_forward = 0, acc_rejected_backward = 0;
  long mag_withheld = 0, acc_withheld = 0;  ///< rows withheld from the smoothed pass
};

/// Collects a recording's samples, then smooths them with qkf. Memory: kBytesPerRow per row and
/// kBytesPerInterval per measurement interval (qkf measures at most 40 times a second: every
/// sample at 40 Hz and below, every 3rd at 100 Hz), nothing else grows with the recording.
class Smoother {
 public:
  /// `filter` names the parameters (AnyFilter::parameters) of qkf or qkf-offline; another filter
  /// is refused (std::invalid_argument): only qkf keeps the covariance the smoother needs.
  Smoother(const AnyFilter& filter, const FuseOptions& options, const SmootherOptions& so = {});
  ~Smoother();
  Smoother(const Smoother&) = delete;
  Smoother& operator=(const Smoother&) = delete;
  /// One sample, raw as read (the calibration is applied in each pass).
  void add(const io::ImuSample& s);
  std::size_t size() const;
  /// Runs the passes and calls sink(k, row) for every row k in order; row.in is a sample with the
  /// time and raw readings of row k (nothing else of the input is kept). The summary counts the
  /// rows and the smoothed pass's gaps.
  FuseSummary run(const std::function<void(std::size_t, const FusedRow&)>& sink);
  const SmootherSummary& smootherSummary() const { return ss_; }
  /// After run(): whether row k ends a measurement interval, and the smoothed covariance of the
  /// error state [attitude in n (rad); bias (rad/s)] there (of the next interval end for other
  /// rows). For tests and diagnostics.
  bool intervalEnd(std::size_t k) const;
  Eigen::Matrix<double, 6, 6> smoothedCovariance(std::size_t k) const;

  static const std::size_t kBytesPerRow;
  static const std::size_t kBytesPerInterval;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  SmootherSummary ss_;
};

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
/// One backward step of the Rauch-Tung-Striebel smoother in correction form (docs/offline.md).
/// Given the forward covariance P after step j, the model into step j + 1 (x' = F x + w, w ~ N(0,
/// Q)), the forward correction dx_next at j + 1 (posterior minus prediction) and the smoothed
/// correction delta_next and covariance Ps_next of j + 1: the gain C = P F^T (F P F^T + Q)^-1,
/// delta = C (dx_next + delta_next) (the smoothed state is the forward one plus delta) and
/// Ps = P + C (Ps_next - F P F^T - Q) C^T. False (delta 0, Ps = P) when the prediction's
/// covariance is not positive definite.
bool rtsStep(const Mat6& P, const Mat6& F, const Mat6& Q, const Vec6& dx_next,
             const Vec6& delta_next, const Mat6& Ps_next, Vec6& delta, Mat6& Ps);

/// Reads every sample of `in`, smooths them (Smoother) and calls `sink` once per row in order;
/// row.in is the sample as read (kept for the sink: eval's references).
FuseSummary smoothStream(io::ImuCsvReader& in, const AnyFilter& filter, const FuseOptions& options,
                         const std::function<void(const FusedRow&)>& sink);

}  // namespace azimuth::run
