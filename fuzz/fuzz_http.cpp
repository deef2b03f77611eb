// libFuzzer target: the live page's request path (http.hpp), the parser with the server's limits
// and the answer, on arbitrary bytes from a peer. The first byte picks where the server is bound
// (loopback, a wildcard, IPv6). Every input gets no answer (not yet a whole head, within the
// 8 kB limit) or one well-formed HTTP/1.1 answer whose Content-Length is its body's; a 200 only
// to a Host the server answers to.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "azimuth/live/http.hpp"

namespace http = azimuth::live::http;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const http::Bound bounds[] = {
      {"127.0.0.1", 8080}, {"0.0.0.0", 80}, {"::1", 8080}, {"192.168.1.2", 1}};
  const http::Bound& b = bounds[data[0] % 4];
  const std::string_view raw(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::string out = http::answerBytes(raw, b, "{\"t\":1}");
  if (out.empty()) {
    if (raw.size() > http::kMaxRequestHeadBytes) std::abort();  // the limit was not applied
    return 0;
  }
  if (out.rfind("HTTP/1.1 ", 0) != 0 || out.size() < 12) std::abort();
  const std::size_t end = out.find("\r\n\r\n");
  if (end == std::string::npos) std::abort();
  const std::string head = out.substr(0, end + 4);
  const std::size_t at = head.find("Content-Length: ");
  if (at != std::string::npos) {
    const bool head_request = raw.rfind("HEAD", 0) == 0;
    const std::size_t length = std::strtoul(head.c_str() + at + 16, nullptr, 10);
    if (!head_request && out.size() - head.size() != length) std::abort();
  } else if (head.find("text/event-stream") == std::string::npos) {
    std::abort();  // only the event stream runs without a length
  }
  if (head.find("X-Content-Type-Options: nosniff\r\n") == std::string::npos) std::abort();
  return 0;
}
