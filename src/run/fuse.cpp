#include "azimuth/run/fuse.hpp"

#include "azimuth/io/output.hpp"

#include <cmath>

#include "azimuth/core/status.hpp"
#include "azimuth/io/csv.hpp"

namespace azimuth::run {

FuseSummary fuseStream(io::ImuCsvReader& in, AnyFilter& filter, const FuseOptions& options,
                       const std::function<void(const FusedRow&)>& sink) {
  filter.reset();
  FuseSummary sum;
  sum.has_mag = in.hasMag() && !options.ignore_mag;
  io::ImuSample s;
  double t_prev = 0;
  bool first = true;
  const double nan = std::nan("");
  while (in.next(s)) {
    const double dt = first ? 0.0 : (options.rate_hz > 0 ? 1.0 / options.rate_hz : s.t - t_prev);
    first = false;
    t_prev = s.t;
    FusedRow row;
    row.in = &s;
    options.calibration.apply(s.gyr_b, s.acc_b, s.mag_b);
    if (options.ignore_mag) s.mag_b.setConstant(nan);
    row.status = filter.update(s.gyr_b, s.acc_b, s.mag_b, dt);
    ++sum.rows;
    if (row.status & kStatusNotInitialised) {
      ++sum.not_initialised;
      row.q_nb = Quaternion<double>(nan, nan, nan, nan);
      row.euler = {nan, nan, nan};
      row.heading = nan;
    } else {
      const Quaternion<double> q_ned = filter.quaternion();
      row.q_nb = nedToFrame(q_ned, options.frame);
      row.euler = eulerFromQuat(row.q_nb);
      const double yaw_ned =
          options.frame == NavFrame::kNed ? row.euler.yaw : eulerFromQuat(q_ned).yaw;
      row.heading = wrapTwoPi(yaw_ned);
    }
    row.gyr_bias_b = filter.gyroBias();
    if (row.status & kStatusGyrMissing) ++sum.gyr_missing;
    if (row.status & kStatusAccMissing) ++sum.acc_missing;
    if (row.status & kStatusMagMissing) ++sum.mag_missing;
    if (row.status & kStatusTiltUpdate) ++sum.tilt_updates;
    if (row.status & kStatusHeadingUpdate) ++sum.heading_updates;
    sink(row);
  }
  return sum;
}

FuseSummary fuseToCsv(const std::string& in_path, const std::string& out_path, AnyFilter& filter,
                      const FuseOptions& options) {
  io::refuseSameFile({in_path}, out_path);  // before anything is opened
  io::ImuCsvReader in(in_path);
  io::CsvWriter out(out_path);
  out.writeHeader({"t_s", "qw", "qx", "qy", "qz", "yaw_deg", "pitch_deg", "roll_deg", "heading_deg",
                   "bias_x", "bias_y", "bias_z", "status"});
  const FuseSummary sum = fuseStream(in, filter, options, [&out](const FusedRow& r) {
    out.field(r.in->t, 12);
    out.field(r.q_nb.w);
    out.field(r.q_nb.x);
    out.field(r.q_nb.y);
    out.field(r.q_nb.z);
    out.field(rad2deg(r.euler.yaw), 8);
    out.field(rad2deg(r.euler.pitch), 8);
    out.field(rad2deg(r.euler.roll), 8);
    out.field(rad2deg(r.heading), 8);
    out.field(r.gyr_bias_b.x(), 6);
    out.field(r.gyr_bias_b.y(), 6);
    out.field(r.gyr_bias_b.z(), 6);
    out.field(static_cast<long>(r.status));
    out.endRow();
  });
  out.close();
  return sum;
}

}  // namespace azimuth::run
