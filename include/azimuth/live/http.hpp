// The live page's HTTP layer (host side), apart from its sockets: where it listens, which
// requests it answers and with what. The server (server.cpp, Boost.Beast on Asio) parses each
// request with `parseRequest`'s parser and answers with `answer`; the fuzz target drives the same
// two with raw bytes (`answerBytes`), so what a hostile peer can reach is what is fuzzed.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace azimuth::live::http {

/// A request's line and headers together may take this many bytes; a longer head is answered
/// 431 and the connection closed. (nginx's default for one header line is 8 kB; the page's own
/// requests need about 600 bytes.)
inline constexpr std::size_t kMaxRequestHeadBytes = 8 * 1024;

/// Where the server listens.
struct Bound {
  std::string host = "127.0.0.1";  ///< an address or a name; an IPv6 one without brackets
  int port = 0;
};

/// "PORT" (loopback), "HOST:PORT" or "[IPv6]:PORT". Throws std::invalid_argument, naming the
/// option (--serve) and the form expected.
Bound parseAddress(const std::string& address);
bool isLoopback(const std::string& host);
/// 0.0.0.0 or ::: every interface.
bool isWildcard(const std::string& host);
/// Whether a request's Host header names this server. A page reached under another name is a
/// DNS rebinding (a web page's script talking to the user's loopback) and is refused; a wildcard
/// bind answers to any name (it is warned about when it is made).
bool hostAllowed(std::string_view host_header, const Bound& bound);

/// What the server sends back to one request.
struct Reply {
  int status = 200;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
  bool events = false;     ///< /events: the head only; the server then streams the states
  bool head_only = false;  ///< a HEAD request: the head, no body
  bool close = false;      ///< close the connection after this reply
};

/// The answer to one request: "/" (the page, `state_json` as its first state), "/state" (the
/// JSON), "/events" (server-sent events); GET and HEAD only (405), a foreign Host 421, a body
/// 413, anything else 404.
Reply answer(std::string_view method, std::string_view target, std::string_view host_header,
             bool has_body, const Bound& bound, const std::string& state_json);
/// The status line and the headers of `r` (security headers included), ending in the blank line.
std::string head(const Reply& r, bool keep_alive);

/// The response's bytes to `raw` taken as one request, read by the server's parser with its
/// limits: "" while `raw` is not yet a whole request head; 431 for a head over
/// kMaxRequestHeadBytes; 400 for one that is not HTTP/1.x. The fuzz target's entry.
std::string answerBytes(std::string_view raw, const Bound& bound, const std::string& state_json);

}  // namespace azimuth::live::http
