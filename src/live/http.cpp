#include "azimuth/live/http.hpp"

#include <boost/beast/core/error.hpp>
#include <boost/beast/http/empty_body.hpp>
#include <boost/beast/http/error.hpp>
#include <boost/beast/http/parser.hpp>
#include <stdexcept>

#include "azimuth/live/server.hpp"

namespace azimuth::live::http {

namespace beast = boost::beast;

namespace {
std::string_view view(beast::string_view s) {
  return {s.data(), s.size()};
}
}  // namespace

Bound parseAddress(const std::string& address) {
  Bound b;
  const std::size_t colon = address.rfind(':');
  b.host = colon == std::string::npos ? "127.0.0.1" : address.substr(0, colon);
  if (b.host.size() >= 2 && b.host.front() == '[' && b.host.back() == ']')
    b.host = b.host.substr(1, b.host.size() - 2);
  else if (b.host.find(':') != std::string::npos)
    throw std::invalid_argument("--serve '" + address +
                                "': an IPv6 address goes in brackets, [::1]:PORT");
  const std::string port = colon == std::string::npos ? address : address.substr(colon + 1);
  std::size_t used = 0;
  try {
    b.port = std::stoi(port, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != port.size() || b.port < 1 || b.port > 65535 || b.host.empty())
    throw std::invalid_argument("--serve '" + address + "': expected [HOST:]PORT (PORT 1-65535)");
  return b;
}

bool isLoopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

bool isWildcard(const std::string& host) {
  return host == "0.0.0.0" || host == "::";
}

bool hostAllowed(std::string_view header, const Bound& b) {
  if (isWildcard(b.host)) return true;
  const std::string p = ":" + std::to_string(b.port);
  const std::string self = b.host.find(':') != std::string::npos ? "[" + b.host + "]" : b.host;
  if (header == self + p || header == self) return true;
  return isLoopback(b.host) &&
         (header == "localhost" + p || header == "127.0.0.1" + p || header == "[::1]" + p);
}

namespace {
Reply plain(int status, std::string text, bool close = false) {
  Reply r;
  r.status = status;
  r.body = std::move(text);
  r.close = close;
  return r;
}

const char* reason(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 400:
      return "Bad Request";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 413:
      return "Payload Too Large";
    case 421:
      return "Misdirected Request";
    case 431:
      return "Request Header Fields Too Large";
    case 503:
      return "Service Unavailable";
    default:
      return "Error";
  }
}
}  // namespace

Reply answer(std::string_view method, std::string_view target, std::string_view host_header,
             bool has_body, const Bound& bound, const std::string& state_json) {
  if (!hostAllowed(host_header, bound))
    return plain(421,
                 "this server answers to " + bound.host + ":" + std::to_string(bound.port) + "\n");
  if (method != "GET" && method != "HEAD") {
    Reply r = plain(405, "the live page takes GET and HEAD only\n");
    return r;
  }
  if (has_body) return plain(413, "a request to the live page has no body\n", true);
  const std::string_view path = target.substr(0, target.find('?'));
  Reply r;
  r.head_only = method == "HEAD";
  if (path == "/") {
    r.body = livePage();
    const std::string mark = "/*INITIAL_STATE*/null";
    const std::size_t at = r.body.find(mark);
    if (at != std::string::npos) r.body.replace(at, mark.size(), state_json);
    r.content_type = "text/html; charset=utf-8";
  } else if (path == "/state") {
    r.body = state_json;
    r.content_type = "application/json";
  } else if (path == "/events") {
    r.events = !r.head_only;
    r.content_type = "text/event-stream";
  } else {
    return plain(404, "the live page serves /, /state and /events\n");
  }
  return r;
}

std::string head(const Reply& r, bool keep_alive) {
  std::string h = "HTTP/1.1 " + std::to_string(r.status) + " " + reason(r.status) + "\r\n";
  h += "Content-Type: " + r.content_type + "\r\n";
  // Nothing but the page itself: no framing, no scripts or styles from elsewhere, no sniffing.
  h += "Content-Security-Policy: default-src 'none'; script-src 'unsafe-inline'; style-src "
       "'unsafe-inline'; connect-src 'self'; img-src 'self' data:; frame-ancestors 'none'; "
       "base-uri 'none'; form-action 'none'\r\n"
       "X-Content-Type-Options: nosniff\r\n"
       "X-Frame-Options: DENY\r\n"
       "Referrer-Policy: no-referrer\r\n";
  if (r.events) {
    // The events run until either side closes: no length, no chunks.
    h += "Cache-Control: no-cache\r\nConnection: close\r\n\r\n";
    return h;
  }
  if (r.status == 200) h += "Cache-Control: no-store\r\n";
  if (r.status == 405) h += "Allow: GET, HEAD\r\n";
  h += "Content-Length: " + std::to_string(r.body.size()) + "\r\n";
  h += keep_alive && !r.close ? "Connection: keep-alive\r\n\r\n" : "Connection: close\r\n\r\n";
  return h;
}

std::string answerBytes(std::string_view raw, const Bound& bound, const std::string& state_json) {
  beast::http::request_parser<beast::http::empty_body> p;
  p.header_limit(static_cast<std::uint32_t>(kMaxRequestHeadBytes));
  beast::error_code ec;
  std::size_t at = 0;
  while (!p.is_header_done()) {
    at += p.put(boost::asio::buffer(raw.data() + at, raw.size() - at), ec);
    if (ec == beast::http::error::need_more) return "";
    if (ec == beast::http::error::header_limit) {
      const Reply r = plain(431, "the request's head is over 8 kB\n", true);
      return head(r, false) + r.body;
    }
    if (ec) {
      const Reply r = plain(400, "not an HTTP/1.x request\n", true);
      return head(r, false) + r.body;
    }
  }
  const auto& req = p.get();
  const auto host = req.find(beast::http::field::host);
  const bool has_body = p.chunked() || (p.content_length() && *p.content_length() > 0);
  const Reply r = answer(view(req.method_string()), view(req.target()),
                         host == req.end() ? std::string_view() : view(host->value()), has_body,
                         bound, state_json);
  return head(r, p.keep_alive()) + (r.head_only || r.events ? "" : r.body);
}

}  // namespace azimuth::live::http
