#include "azimuth/run/fuse.hpp"

#include "azimuth/io/output.hpp"

#include <cmath>

#include "azimuth/core/status.hpp"
#include "azimuth/io/csv.hpp"

namespace azimuth::run {

Fuser::Fuser(AnyFilter& filter, const FuseOptions& options) : filter_(filter), options_(options) {
  filter_.reset();
}

FusedRow Fuser::update(Vec3<double> gyr_b, Vec3<double> acc_b, Vec3<double> mag_b, double dt) {
  const double nan = std::nan("");
  FusedRow row;
  options_.calibration.apply(gyr_b, acc_b, mag_b);
  if (options_.ignore_mag) mag_b.setConstant(nan);
  row.status = filter_.update(gyr_b, acc_b, mag_b, dt);
  ++sum_.rows;
  if (row.status & kStatusNotInitialised) {
    ++sum_.not_initialised;
    row.q_nb = Quaternion<double>(nan, nan, nan, nan);
    row.euler = {nan, nan, nan};
    row.heading = nan;
  } else {
    const Quaternion<double> q_ned = filter_.quaternion();
    row.q_nb = nedToFrame(q_ned, options_.frame);
    row.euler = eulerFromQuat(row.q_nb);
    const double yaw_ned =
        options_.frame == NavFrame::kNed ? row.euler.yaw : eulerFromQuat(q_ned).yaw;
    row.heading = wrapTwoPi(yaw_ned);
  }
  row.gyr_bias_b = filter_.gyroBias();
  if (row.status & kStatusGyrMissing) ++sum_.gyr_missing;
  if (row.status & kStatusAccMissing) ++sum_.acc_missing;
  if (row.status & kStatusMagMissing) ++sum_.mag_missing;
  if (row.status & kStatusTiltUpdate) ++sum_.tilt_updates;
  if (row.status & kStatusHeadingUpdate) ++sum_.heading_updates;
  return row;
}

FusedRow Fuser::next(const io::ImuSample& s) {
  const double dt = first_ ? 0.0 : (options_.rate_hz > 0 ? 1.0 / options_.rate_hz : s.t - t_prev_);
  first_ = false;
  t_prev_ = s.t;
  FusedRow row = update(s.gyr_b, s.acc_b, s.mag_b, dt);
  row.in = &s;
  return row;
}

FuseSummary fuseStream(io::ImuCsvReader& in, AnyFilter& filter, const FuseOptions& options,
                       const std::function<void(const FusedRow&)>& sink) {
  Fuser fuser(filter, options);
  io::ImuSample s;
  while (in.next(s)) sink(fuser.next(s));
  FuseSummary sum = fuser.summary();
  sum.has_mag = in.hasMag() && !options.ignore_mag;
  return sum;
}

FuseSummary fuseToCsv(const std::string& in_path, const std::string& out_path, AnyFilter& filter,
                      const FuseOptions& options) {
  io::refuseSameFile({in_path}, out_path);  // before anything is opened
  io::ImuCsvReader in(in_path);
  io::CsvWriter out(out_path);
  out.writeHeader({"t_s", "qw", "qx", "qy", "qz", "yaw_deg", "pitch_deg", "roll_deg", "heading_deg",
                   "bias_x", "bias_y", "bias_z", "status"});
  const int dq = options.digits;
  const FuseSummary sum = fuseStream(in, filter, options, [&out, dq](const FusedRow& r) {
    out.field(r.in->t, 12);
    out.field(r.q_nb.w, dq);
    out.field(r.q_nb.x, dq);
    out.field(r.q_nb.y, dq);
    out.field(r.q_nb.z, dq);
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
