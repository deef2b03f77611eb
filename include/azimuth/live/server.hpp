// The live page (host side): a small HTTP server (Boost.Beast on Asio, one event-driven thread;
// its requests and answers are in http.hpp) that serves one page and pushes the latest
// orientation to it by server-sent events. The page has no external scripts:
// a CSS 3-D view of the sensor's body axes, a compass rose, an attitude indicator, the gyro bias,
// the status flags in words, the rate and the latency (and, during `calibrate mag --live`, the
// direction coverage and the fit's quality).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

namespace azimuth::live {

/// What the page shows. Angles in degrees for display; q_nb Hamilton, scalar first (NED).
struct LiveState {
  double t = 0;  ///< the row's time stamp [s]
  double qw = 1, qx = 0, qy = 0, qz = 0;
  double yaw_deg = 0, pitch_deg = 0, roll_deg = 0, heading_deg = 0;
  double heading_true_deg = -1;    ///< < 0: no declination given
  double bias_dps[3] = {0, 0, 0};  ///< gyro bias estimate [deg/s], NaN if none
  std::uint32_t status = 0;
  // The --outputs values, under fuse's column names: gravity_b, lin_acc_b, lin_acc_n [m/s^2],
  // tilt and heading sigma [deg], bias sigma [deg/s], hard iron [magnetometer unit].
  double gravity[3] = {0, 0, 0}, lin_acc[3] = {0, 0, 0}, lin_acc_n[3] = {0, 0, 0};
  double tilt_sigma_deg = 0, heading_sigma_deg = 0, bias_sigma_dps[3] = {0, 0, 0};
  double hard_iron[3] = {0, 0, 0};
  bool mag_disturbed = false, acc_disturbed = false;
  double rate_hz = 0;  ///< rows per second over the last second
  double latency_p50_ms = 0, latency_p99_ms = 0;
  long rows = 0, malformed = 0, lost = 0, reconnects = 0;
  bool connected = true;
  std::string source;
  // calibrate mag --live
  bool calibrating = false;
  double coverage = 0, residual = 0, norm_spread = 0;
  double min_coverage = 0.9;  ///< the coverage the fit waits for (--min-coverage)
  long samples = 0;
  std::string calibration_state;
};

/// The status bits in words, comma-separated ("tilt fused, heading fused, rest").
std::string statusWords(std::uint32_t status);
/// The state as one JSON object (what /state and the events carry).
std::string toJson(const LiveState& s);
/// The page itself (self-contained HTML).
const std::string& livePage();

/// Serves the page on HOST:PORT ("8080" alone: 127.0.0.1:8080, loopback; another address only
/// when given; IPv6 in brackets) from a thread of its own. Event readers never hold the server:
/// each is offered the latest state ~30 times a second and skips what it could not take (a slow
/// reader gets the latest state, not a queue). Throws std::invalid_argument for a bad address,
/// std::runtime_error when it cannot listen.
class LiveServer {
 public:
  explicit LiveServer(const std::string& address);
  ~LiveServer();
  LiveServer(const LiveServer&) = delete;
  LiveServer& operator=(const LiveServer&) = delete;
  /// Publishes a new state (the page is updated at most 30 times a second).
  void publish(const LiveState& s);
  std::string url() const;
  /// The server's parts (defined in server.cpp, built there by named steps).
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace azimuth::live
