#include "azimuth/live/server.hpp"

#include <httplib.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "azimuth/core/status.hpp"

namespace azimuth::live {

namespace {
std::string num(double v, int digits = 6) {
  if (!std::isfinite(v)) return "null";
  char b[40];
  std::snprintf(b, sizeof b, "%.*g", digits, v);
  return b;
}
std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    if (c == '<') {  // the state is also embedded in the page's script: no "</script>" inside
      o += "\\u003c";
      continue;
    }
    o += c;
  }
  return o + "\"";
}
}  // namespace

std::string statusWords(std::uint32_t s) {
  std::string out;
  for (const auto& b : kStatusBits)
    if (s & b.bit) out += (out.empty() ? "" : ", ") + std::string(b.label);
  return out;
}

std::string toJson(const LiveState& s) {
  std::string j = "{";
  j += "\"t\":" + num(s.t, 12) + ",\"q\":[" + num(s.qw, 9) + "," + num(s.qx, 9) + "," +
       num(s.qy, 9) + "," + num(s.qz, 9) + "]";
  j += ",\"yaw\":" + num(s.yaw_deg) + ",\"pitch\":" + num(s.pitch_deg) +
       ",\"roll\":" + num(s.roll_deg) + ",\"heading\":" + num(s.heading_deg);
  j += ",\"heading_true\":" +
       (s.heading_true_deg < 0 ? std::string("null") : num(s.heading_true_deg));
  j += ",\"bias\":[" + num(s.bias_dps[0], 4) + "," + num(s.bias_dps[1], 4) + "," +
       num(s.bias_dps[2], 4) + "]";
  const auto v3 = [](const double* v, int d) {
    return "[" + num(v[0], d) + "," + num(v[1], d) + "," + num(v[2], d) + "]";
  };
  j += ",\"gravity\":" + v3(s.gravity, 5) + ",\"lin_acc\":" + v3(s.lin_acc, 5) +
       ",\"lin_acc_n\":" + v3(s.lin_acc_n, 5) + ",\"tilt_sigma_deg\":" + num(s.tilt_sigma_deg, 4) +
       ",\"heading_sigma_deg\":" + num(s.heading_sigma_deg, 4) +
       ",\"bias_sigma\":" + v3(s.bias_sigma_dps, 4) + ",\"hard_iron\":" + v3(s.hard_iron, 5) +
       ",\"mag_disturbed\":" + (s.mag_disturbed ? "true" : "false") +
       ",\"acc_disturbed\":" + (s.acc_disturbed ? "true" : "false");
  j += ",\"status\":" + std::to_string(s.status) +
       ",\"status_words\":" + quoted(statusWords(s.status));
  j += ",\"rate_hz\":" + num(s.rate_hz, 5) + ",\"latency_p50_ms\":" + num(s.latency_p50_ms, 4) +
       ",\"latency_p99_ms\":" + num(s.latency_p99_ms, 4);
  j += ",\"rows\":" + std::to_string(s.rows) + ",\"malformed\":" + std::to_string(s.malformed) +
       ",\"lost\":" + std::to_string(s.lost) + ",\"reconnects\":" + std::to_string(s.reconnects);
  j += std::string(",\"connected\":") + (s.connected ? "true" : "false") +
       ",\"source\":" + quoted(s.source);
  j += std::string(",\"calibrating\":") + (s.calibrating ? "true" : "false");
  if (s.calibrating)
    j += ",\"coverage\":" + num(s.coverage, 4) + ",\"min_coverage\":" + num(s.min_coverage, 4) +
         ",\"residual\":" + num(s.residual, 4) + ",\"norm_spread\":" + num(s.norm_spread, 4) +
         ",\"samples\":" + std::to_string(s.samples) +
         ",\"calibration_state\":" + quoted(s.calibration_state);
  return j + "}";
}

/// Workers of the page's server: 100 event readers and the page's own requests.
constexpr std::size_t kWorkers = 128;

struct LiveServer::Impl {
  httplib::Server server;
  std::thread thread;
  std::string host;
  int port = 0;
  std::mutex m;
  std::condition_variable cv;
  std::string json = "{}";
  std::uint64_t version = 0;
  bool stopping = false;
};

namespace {
bool isLoopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}
bool isWildcard(const std::string& host) {
  return host == "0.0.0.0" || host == "::";
}
/// The Host header values that name this server: a page reached under another name is a DNS
/// rebinding (a web page's script talking to the user's loopback) and is refused. A wildcard
/// bind answers to any name (and is warned about when it is made).
bool hostAllowed(const std::string& header, const std::string& host, int port) {
  if (isWildcard(host)) return true;
  const std::string p = ":" + std::to_string(port);
  const std::string self = host.find(':') != std::string::npos ? "[" + host + "]" : host;
  if (header == self + p || header == self) return true;
  return isLoopback(host) &&
         (header == "localhost" + p || header == "127.0.0.1" + p || header == "[::1]" + p);
}

/// [HOST]:PORT for an IPv6 address, HOST:PORT, or PORT alone (loopback).
void parseAddress(const std::string& address, std::string& host, int& port_number) {
  const std::size_t colon = address.rfind(':');
  host = colon == std::string::npos ? "127.0.0.1" : address.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  else if (host.find(':') != std::string::npos)
    throw std::invalid_argument("--serve '" + address +
                                "': an IPv6 address goes in brackets, [::1]:PORT");
  const std::string port = colon == std::string::npos ? address : address.substr(colon + 1);
  std::size_t used = 0;
  try {
    port_number = std::stoi(port, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != port.size() || port_number < 1 || port_number > 65535 || host.empty())
    throw std::invalid_argument("--serve '" + address + "': expected [HOST:]PORT (PORT 1-65535)");
}

/// Workers and timeouts, the security headers and the Host check.
void guard(LiveServer::Impl& im) {
  // Every reader of /events holds a worker while it reads: enough workers for 100 readers and
  // the page's own requests; a peer that sends nothing is dropped after 5 s.
  im.server.new_task_queue = [] { return new httplib::ThreadPool(kWorkers); };
  im.server.set_read_timeout(5, 0);
  im.server.set_write_timeout(5, 0);
  // Nothing but the page itself: no framing, no scripts or styles from elsewhere, no sniffing.
  im.server.set_default_headers(
      {{"Content-Security-Policy",
        "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; "
        "connect-src 'self'; img-src 'self' data:; frame-ancestors 'none'; base-uri 'none'; "
        "form-action 'none'"},
       {"X-Content-Type-Options", "nosniff"},
       {"X-Frame-Options", "DENY"},
       {"Referrer-Policy", "no-referrer"}});
  im.server.set_pre_routing_handler([&im](const httplib::Request& req, httplib::Response& res) {
    if (hostAllowed(req.get_header_value("Host"), im.host, im.port))
      return httplib::Server::HandlerResponse::Unhandled;
    res.status = 421;  // Misdirected Request
    res.set_content("this server answers to " + im.host + ":" + std::to_string(im.port) + "\n",
                    "text/plain");
    return httplib::Server::HandlerResponse::Handled;
  });
}

/// The page, the latest state, and the stream of states.
void routes(LiveServer::Impl& im) {
  im.server.Get("/", [&im](const httplib::Request&, httplib::Response& res) {
    std::string page = livePage();
    const std::string mark = "/*INITIAL_STATE*/null";
    const std::size_t at = page.find(mark);
    if (at != std::string::npos) {
      std::lock_guard<std::mutex> lock(im.m);
      page.replace(at, mark.size(), im.json);
    }
    res.set_content(page, "text/html; charset=utf-8");
  });
  im.server.Get("/state", [&im](const httplib::Request&, httplib::Response& res) {
    std::lock_guard<std::mutex> lock(im.m);
    res.set_content(im.json, "application/json");
  });
  im.server.Get("/events", [&im](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-cache");
    auto seen = std::make_shared<std::uint64_t>(0);
    res.set_chunked_content_provider(
        "text/event-stream", [&im, seen](size_t, httplib::DataSink& sink) {
          std::string msg;
          {
            std::unique_lock<std::mutex> lock(im.m);
            im.cv.wait_for(lock, std::chrono::seconds(1),
                           [&] { return im.stopping || im.version != *seen; });
            if (im.stopping) return false;
            if (im.version != *seen) {
              *seen = im.version;
              msg = "data: " + im.json + "\n\n";
            } else {
              msg = ": keep-alive\n\n";
            }
          }
          if (!sink.write(msg.data(), msg.size())) return false;
          std::this_thread::sleep_for(std::chrono::milliseconds(33));  // at most ~30 updates/s
          return true;
        });
  });
}

}  // namespace

LiveServer::LiveServer(const std::string& address) : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  parseAddress(address, im.host, im.port);
  guard(im);
  routes(im);
  if (!im.server.bind_to_port(im.host.c_str(), im.port))
    throw std::runtime_error("--serve: cannot listen on " + im.host + ":" +
                             std::to_string(im.port) +
                             " (in use, or not an address of this machine?)");
  im.thread = std::thread([&im] { im.server.listen_after_bind(); });
  if (!isLoopback(im.host))
    std::fprintf(
        stderr,
        "azimuth: warning: --serve %s: the page is reachable from other machines%s; anyone "
        "who reaches port %d can read the orientation stream\n",
        address.c_str(), isWildcard(im.host) ? " (every network interface)" : "", im.port);
}

LiveServer::~LiveServer() {
  {
    std::lock_guard<std::mutex> lock(impl_->m);
    impl_->stopping = true;
  }
  impl_->cv.notify_all();
  impl_->server.stop();
  if (impl_->thread.joinable()) impl_->thread.join();
}

void LiveServer::publish(const LiveState& s) {
  std::string j = toJson(s);
  {
    std::lock_guard<std::mutex> lock(impl_->m);
    impl_->json = std::move(j);
    ++impl_->version;
  }
  impl_->cv.notify_all();
}

std::string LiveServer::url() const {
  const std::string& h = impl_->host;
  return "http://" + (h.find(':') != std::string::npos ? "[" + h + "]" : h) + ":" +
         std::to_string(impl_->port) + "/";
}

}  // namespace azimuth::live
