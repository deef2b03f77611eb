#include "azimuth/live/server.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/write.hpp>
#include <boost/beast/core/flat_buffer.hpp>
#include <boost/beast/core/tcp_stream.hpp>
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/error.hpp>
#include <boost/beast/http/parser.hpp>
#include <boost/beast/http/read.hpp>

#include "azimuth/core/status.hpp"
#include "azimuth/live/http.hpp"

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

namespace {
namespace asio = boost::asio;
namespace beast = boost::beast;
using tcp = asio::ip::tcp;
using std::chrono::steady_clock;

// The server's limits. Memory per connection is bounded by its request buffer (8 kB, the head
// limit) and, for an event reader, one shared message; the connection cap keeps the whole under
// about 10 MB and within the default 1024 file descriptors.
constexpr int kMaxConnections = 512;
/// A peer that sends no whole request head within this is dropped (a slowloris holds nothing
/// for longer; no other connection waits for it).
constexpr auto kReadTimeout = std::chrono::seconds(5);
/// A reader that takes nothing for this long is dropped.
constexpr auto kWriteTimeout = std::chrono::seconds(10);
/// The kernel's send buffer of an event reader [bytes] (Linux doubles it): a dozen states.
constexpr int kEventSendBuffer = 16 * 1024;
/// Event readers are offered the latest state this often (at most ~30 updates a second)...
constexpr auto kTick = std::chrono::milliseconds(33);
/// ...and a comment line when nothing changed for this long (proxies and browsers keep it open).
constexpr auto kKeepAlive = std::chrono::seconds(1);

std::string_view view(beast::string_view s) {
  return {s.data(), s.size()};
}

/// One /events reader. It is never queued for: a reader whose last message is still being
/// written skips the states published meanwhile and is offered the latest one next.
class EventReader : public std::enable_shared_from_this<EventReader> {
 public:
  EventReader(beast::tcp_stream stream, int& connections)
      : stream_(std::move(stream)), connections_(connections) {
    ++connections_;
    // A small send buffer: what a slow reader cannot take stays here as one message (skipped
    // for the next), not as hundreds of stale ones in the kernel.
    beast::error_code ignored;
    stream_.socket().set_option(asio::socket_base::send_buffer_size(kEventSendBuffer), ignored);
  }
  ~EventReader() { --connections_; }
  EventReader(const EventReader&) = delete;
  EventReader& operator=(const EventReader&) = delete;
  bool closed() const { return closed_; }
  /// The response's head, at once.
  void start(std::string head) { send(std::make_shared<const std::string>(std::move(head))); }
  /// The latest state (`msg`, as an event, numbered `version`), if this reader can take it now.
  void offer(const std::shared_ptr<const std::string>& msg, std::uint64_t version,
             steady_clock::time_point now) {
    if (writing_ || closed_) return;
    if (version != seen_) {
      seen_ = version;
      send(msg);
    } else if (now - last_ >= kKeepAlive) {
      static const auto keep = std::make_shared<const std::string>(": keep-alive\n\n");
      send(keep);
    }
  }

 private:
  void send(std::shared_ptr<const std::string> msg) {
    writing_ = true;
    last_ = steady_clock::now();
    out_ = std::move(msg);
    stream_.expires_after(kWriteTimeout);
    asio::async_write(stream_, asio::buffer(*out_),
                      [self = shared_from_this()](beast::error_code ec, std::size_t) {
                        self->writing_ = false;
                        self->out_.reset();
                        if (ec) {
                          self->closed_ = true;
                          self->stream_.close();
                        }
                      });
  }
  beast::tcp_stream stream_;
  int& connections_;
  std::shared_ptr<const std::string> out_;
  std::uint64_t seen_ = 0;
  steady_clock::time_point last_{};
  bool writing_ = false, closed_ = false;
};
}  // namespace

struct LiveServer::Impl {
  http::Bound bound;
  std::mutex m;  // guards json and version (publish() is called from the caller's thread)
  std::string json = "{}";
  std::uint64_t version = 0;
  // The rest belongs to the server's thread.
  int connections = 0;
  asio::io_context ioc{1};
  tcp::acceptor acceptor{ioc};
  asio::steady_timer tick{ioc}, retry{ioc};
  std::vector<std::shared_ptr<EventReader>> readers;
  std::thread thread;

  std::string snapshot() {
    std::lock_guard<std::mutex> lock(m);
    return json;
  }
};

namespace {
/// One connection until its first /events request (then an EventReader takes the socket) or
/// its end: each request head read within kReadTimeout and kMaxRequestHeadBytes, answered, and
/// the next one read while the peer keeps the connection alive.
class Connection : public std::enable_shared_from_this<Connection> {
 public:
  Connection(tcp::socket s, LiveServer::Impl& im) : stream_(std::move(s)), im_(im) {
    ++im_.connections;
  }
  ~Connection() { --im_.connections; }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;
  void read() {
    parser_.emplace();
    parser_->header_limit(static_cast<std::uint32_t>(http::kMaxRequestHeadBytes));
    stream_.expires_after(kReadTimeout);
    beast::http::async_read_header(
        stream_, buffer_, *parser_,
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->onHead(ec); });
  }

 private:
  void onHead(beast::error_code ec) {
    if (ec == beast::http::error::header_limit || ec == beast::http::error::buffer_overflow)
      return write(http::Reply{431, "text/plain; charset=utf-8",
                               "the request's head is over 8 kB\n", false, false, true},
                   false);
    if (ec == beast::http::error::end_of_stream || ec == beast::error::timeout ||
        ec == asio::error::operation_aborted || ec == asio::error::connection_reset ||
        ec == asio::error::eof)
      return;
    if (ec)
      return write(http::Reply{400, "text/plain; charset=utf-8", "not an HTTP/1.x request\n", false,
                               false, true},
                   false);
    const auto& req = parser_->get();
    const auto host = req.find(beast::http::field::host);
    const bool has_body =
        parser_->chunked() || (parser_->content_length() && *parser_->content_length() > 0);
    http::Reply r = http::answer(view(req.method_string()), view(req.target()),
                                 host == req.end() ? std::string_view() : view(host->value()),
                                 has_body, im_.bound, im_.snapshot());
    if (r.events) {
      auto reader = std::make_shared<EventReader>(std::move(stream_), im_.connections);
      im_.readers.push_back(reader);
      reader->start(http::head(r, false));
      return;
    }
    write(std::move(r), parser_->keep_alive());
  }
  void write(http::Reply r, bool keep_alive) {
    keep_ = keep_alive && !r.close;
    out_ = http::head(r, keep_);
    if (!r.head_only) out_ += r.body;
    stream_.expires_after(kWriteTimeout);
    asio::async_write(stream_, asio::buffer(out_),
                      [self = shared_from_this()](beast::error_code ec, std::size_t) {
                        self->out_.clear();
                        if (ec) return;
                        if (self->keep_) return self->read();
                        beast::error_code ignored;
                        self->stream_.socket().shutdown(tcp::socket::shutdown_send, ignored);
                      });
  }
  beast::tcp_stream stream_;
  LiveServer::Impl& im_;
  beast::flat_buffer buffer_{http::kMaxRequestHeadBytes};
  std::optional<beast::http::request_parser<beast::http::empty_body>> parser_;
  std::string out_;
  bool keep_ = false;
};

void accept(LiveServer::Impl& im) {
  im.acceptor.async_accept([&im](beast::error_code ec, tcp::socket s) {
    if (ec == asio::error::operation_aborted) return;
    if (ec) {  // out of descriptors or memory: try again in a while, not in a busy loop
      im.retry.expires_after(std::chrono::milliseconds(100));
      im.retry.async_wait([&im](beast::error_code e) {
        if (!e) accept(im);
      });
      return;
    }
    if (im.connections >= kMaxConnections)
      s.close();  // at the cap: closed at once rather than queued
    else
      std::make_shared<Connection>(std::move(s), im)->read();
    accept(im);
  });
}

/// Every kTick: the latest state offered to each event reader; readers that went away dropped.
void tick(LiveServer::Impl& im) {
  im.tick.expires_after(kTick);
  im.tick.async_wait([&im](beast::error_code ec) {
    if (ec) return;
    std::shared_ptr<const std::string> msg;
    std::uint64_t version = 0;
    {
      std::lock_guard<std::mutex> lock(im.m);
      version = im.version;
      msg = std::make_shared<const std::string>("data: " + im.json + "\n\n");
    }
    const auto now = steady_clock::now();
    for (auto& r : im.readers) r->offer(msg, version, now);
    im.readers.erase(std::remove_if(im.readers.begin(), im.readers.end(),
                                    [](const auto& r) { return r->closed(); }),
                     im.readers.end());
    tick(im);
  });
}

void listen(LiveServer::Impl& im) {
  beast::error_code ec;
  tcp::resolver resolver(im.ioc);
  const auto found = resolver.resolve(im.bound.host, std::to_string(im.bound.port), ec);
  if (!ec && !found.empty()) {
    const tcp::endpoint at = found.begin()->endpoint();
    im.acceptor.open(at.protocol(), ec);
    if (!ec) im.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
    if (!ec) im.acceptor.bind(at, ec);
    if (!ec) im.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  }
  if (ec || found.empty())
    throw std::runtime_error("--serve: cannot listen on " + im.bound.host + ":" +
                             std::to_string(im.bound.port) +
                             " (in use, or not an address of this machine?)");
}
}  // namespace

LiveServer::LiveServer(const std::string& address) : impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.bound = http::parseAddress(address);
  listen(im);
  accept(im);
  tick(im);
  im.thread = std::thread([&im] {
    for (;;) {
      try {
        im.ioc.run();
        return;
      } catch (const std::exception& e) {  // one connection's failure (memory) ends only it
        std::fprintf(stderr, "azimuth: live page: %s\n", e.what());
      }
    }
  });
  if (!http::isLoopback(im.bound.host))
    std::fprintf(
        stderr,
        "azimuth: warning: --serve %s: the page is reachable from other machines%s; anyone "
        "who reaches port %d can read the orientation stream\n",
        address.c_str(), http::isWildcard(im.bound.host) ? " (every network interface)" : "",
        im.bound.port);
}

LiveServer::~LiveServer() {
  impl_->ioc.stop();  // at once: no connection, slow or not, delays the exit
  if (impl_->thread.joinable()) impl_->thread.join();
  impl_->readers.clear();
}

void LiveServer::publish(const LiveState& s) {
  std::string j = toJson(s);
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->json = std::move(j);
  ++impl_->version;
}

std::string LiveServer::url() const {
  const std::string& h = impl_->bound.host;
  return "http://" + (h.find(':') != std::string::npos ? "[" + h + "]" : h) + ":" +
         std::to_string(impl_->bound.port) + "/";
}

}  // namespace azimuth::live
