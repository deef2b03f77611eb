// The live page's server against peers as a network delivers them (issue 26.6): headers without
// end, connections that send nothing or read nothing, a hundred readers at once, requests that
// are not the page's; each case a raw socket here, the server in this process (its memory read
// from /proc/self/status). The request path apart from the sockets (http.hpp) is checked first,
// byte for byte.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "azimuth/live/http.hpp"
#include "azimuth/live/server.hpp"
#include "live/live_support.hpp"

namespace {
using namespace azimuth::live;
using livetest::dial;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

const http::Bound kBound{"127.0.0.1", 8080};

TEST(PageHttp, TheRequestPathAnswersThePagesThreeAddressesAndRefusesTheRest) {
  const std::string json = "{\"t\":1}";
  const auto ask = [&](const std::string& raw) { return http::answerBytes(raw, kBound, json); };
  const std::string state = ask("GET /state HTTP/1.1\r\nHost: 127.0.0.1:8080\r\n\r\n");
  EXPECT_EQ(state.rfind("HTTP/1.1 200 OK\r\n", 0), 0u) << state;
  EXPECT_NE(state.find("Content-Length: 7\r\n"), std::string::npos) << state;
  EXPECT_EQ(state.substr(state.size() - 7), json);
  for (const char* h : {"Content-Security-Policy: default-src 'none'",
                        "X-Content-Type-Options: nosniff", "X-Frame-Options: DENY"})
    EXPECT_NE(state.find(h), std::string::npos) << h;
  const std::string page = ask("GET /?x=1 HTTP/1.1\r\nHost: localhost:8080\r\n\r\n");
  EXPECT_NE(page.find("text/html"), std::string::npos);
  EXPECT_NE(page.find(json), std::string::npos) << "the page carries the first state";
  const std::string events = ask("GET /events HTTP/1.1\r\nHost: [::1]:8080\r\n\r\n");
  EXPECT_NE(events.find("Content-Type: text/event-stream"), std::string::npos) << events;
  EXPECT_EQ(events.find("Content-Length"), std::string::npos) << "events run until closed";
  const std::string head = ask("HEAD /state HTTP/1.1\r\nHost: 127.0.0.1:8080\r\n\r\n");
  EXPECT_EQ(head.substr(head.size() - 4), "\r\n\r\n") << "a HEAD answer has no body";
  const auto status = [&](const std::string& raw) { return ask(raw).substr(0, 12); };
  EXPECT_EQ(status("GET /state HTTP/1.1\r\nHost: rebound.example:8080\r\n\r\n"), "HTTP/1.1 421");
  EXPECT_EQ(status("GET /state HTTP/1.1\r\n\r\n"), "HTTP/1.1 421") << "no Host header";
  EXPECT_EQ(status("POST /state HTTP/1.1\r\nHost: 127.0.0.1:8080\r\n\r\n"), "HTTP/1.1 405");
  EXPECT_EQ(status("GET /state HTTP/1.1\r\nHost: 127.0.0.1:8080\r\nContent-Length: 5\r\n\r\n"),
            "HTTP/1.1 413");
  EXPECT_EQ(status("GET /etc/passwd HTTP/1.1\r\nHost: 127.0.0.1:8080\r\n\r\n"), "HTTP/1.1 404");
  EXPECT_EQ(status("\x16\x03\x01 a TLS hello\r\n\r\n"), "HTTP/1.1 400");
  EXPECT_EQ(ask("GET /state HTTP/1.1\r\nHost: 127.0.0.1:8080\r\n"), "") << "not yet a whole head";
  std::string big = "GET / HTTP/1.1\r\nHost: 127.0.0.1:8080\r\n";
  while (big.size() <= http::kMaxRequestHeadBytes) big += "X-Filler: 0123456789abcdef\r\n";
  EXPECT_EQ(status(big + "\r\n"), "HTTP/1.1 431");
  EXPECT_EQ(status(big), "HTTP/1.1 431") << "refused before the head ends";
}

TEST(PageHttp, AddressesAreParsedAsTheOptionSaysAndBadOnesNamed) {
  EXPECT_EQ(http::parseAddress("8080").host, "127.0.0.1");
  EXPECT_EQ(http::parseAddress("[::1]:9000").host, "::1");
  EXPECT_EQ(http::parseAddress("[::1]:9000").port, 9000);
  EXPECT_EQ(http::parseAddress("0.0.0.0:1").host, "0.0.0.0");
  for (const char* bad : {"::1:8080", "80x", "0", "65536", ":8080", "host:"}) {
    try {
      http::parseAddress(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("--serve"), std::string::npos) << e.what();
    }
  }
}

// --- the server on a socket -------------------------------------------------------------------

int freePort() {
  static std::atomic<int> next{30000 + static_cast<int>(::getpid() % 2000) * 10};
  return next++;
}

bool sendAll(int fd, const std::string& s) {
  std::size_t done = 0;
  while (done < s.size()) {
    const ssize_t n = ::send(fd, s.data() + done, s.size() - done, MSG_NOSIGNAL);
    if (n <= 0) return false;
    done += static_cast<std::size_t>(n);
  }
  return true;
}

/// What arrives on `fd` within `ms` (less if the peer closes; 0: what is there now); `closed`
/// says whether the peer closed. With `first`, it returns as soon as anything came.
std::string receive(int fd, int ms, bool* closed = nullptr, bool first = false) {
  std::string got;
  const auto end = Clock::now() + milliseconds(ms);
  if (closed) *closed = false;
  char buf[65536];
  for (;;) {
    pollfd p{fd, POLLIN, 0};
    const auto left = std::chrono::duration_cast<milliseconds>(end - Clock::now()).count();
    if (::poll(&p, 1, static_cast<int>(std::max<long>(left, 0))) <= 0) break;
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) {
      if (closed) *closed = true;
      break;
    }
    got.append(buf, static_cast<std::size_t>(n));
    if (first) break;
  }
  return got;
}

std::string get(int port, const std::string& path) {
  return "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n\r\n";
}

/// The answer to one GET on a fresh connection, and how long it took [ms].
std::string fetch(int port, const std::string& path, double* ms = nullptr) {
  const auto t0 = Clock::now();
  const int fd = dial(port);
  if (fd < 0) return "";
  sendAll(fd, get(port, path));
  std::string got;
  std::size_t want = std::string::npos;
  while (got.size() < want) {
    const std::string more = receive(fd, 2000, nullptr, true);
    if (more.empty()) break;
    got += more;
    const auto end = got.find("\r\n\r\n"), at = got.find("Content-Length: ");
    if (end != std::string::npos && at != std::string::npos && at < end)
      want = end + 4 + std::stoul(got.substr(at + 16));
  }
  if (ms) *ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  ::close(fd);
  return got;
}

double rssMb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}

LiveState stateAt(double t) {
  LiveState s;
  s.t = t;
  return s;
}

// 200 MB of headers grew the process by 680 MB and kept it (cpp-httplib had no cap). Now the
// head is cut at 8 kB: the peer gets 431 and the connection is closed, the process does not grow.
TEST(PageServer, EndlessHeadersAreRefusedAt8kBInBoundedMemory) {
  const int port = freePort();
  LiveServer server(std::to_string(port));
  const double before = rssMb();
  const int fd = dial(port);
  ASSERT_GE(fd, 0);
  sendAll(fd, "GET / HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) + "\r\n");
  const std::string line = "X-Filler: " + std::string(1000, 'a') + "\r\n";
  std::size_t sent = 0;
  while (sent < 200u * 1024 * 1024 && sendAll(fd, line)) sent += line.size();
  bool closed = false;
  const std::string got = receive(fd, 2000, &closed);
  ::close(fd);
  std::printf("sent %.1f kB of headers before the server closed; RSS %+.1f MB\n",
              static_cast<double>(sent) / 1024.0, rssMb() - before);
  EXPECT_EQ(got.rfind("HTTP/1.1 431", 0), 0u) << got.substr(0, 200);
  EXPECT_LT(sent, 8u * 1024 * 1024) << "the server stops reading and closes well before 200 MB";
  EXPECT_LT(rssMb() - before, 20.0);
  EXPECT_EQ(fetch(port, "/state").substr(0, 12), "HTTP/1.1 200") << "and serves the next peer";
}

// Before: each /events reader held one of a fixed set of worker threads, so a few slowloris
// peers or readers that never read made / and /state time out for everyone, and one slowloris
// delayed the exit by 30 s. Now: 300 slowloris peers, 100 event readers of which 10 never read,
// and /state still answers at once; every reading reader follows the states; the exit is
// immediate.
TEST(PageServer, AHundredReadersAndThreeHundredSlowPeersDoNotStallThePage) {
  const int port = freePort();
  auto server = std::make_unique<LiveServer>(std::to_string(port));
  std::vector<int> slowloris, readers;
  for (int i = 0; i < 300; ++i) {
    const int fd = dial(port);
    ASSERT_GE(fd, 0) << i;
    sendAll(fd, "GET / HTTP/1.1\r\nHost: 127.0.");  // and nothing more
    slowloris.push_back(fd);
  }
  for (int i = 0; i < 100; ++i) {
    const int fd = dial(port);
    ASSERT_GE(fd, 0) << i;
    sendAll(fd, get(port, "/events"));
    readers.push_back(fd);
  }
  // The first 90 read all the time; the last 10 never do.
  std::atomic<bool> done{false};
  std::vector<std::string> last(90);
  std::thread reading([&] {
    std::vector<std::string> got(90);
    while (!done) {
      for (int i = 0; i < 90; ++i) {
        got[i] += receive(readers[i], 0);
        const auto end = got[i].rfind("\n\n");
        const auto start = end == std::string::npos ? end : got[i].rfind("data: ", end);
        if (start != std::string::npos) {
          last[i] = got[i].substr(start, end - start);
          got[i].erase(0, end + 2);
        }
      }
      std::this_thread::sleep_for(milliseconds(5));
    }
  });
  std::vector<double> ms;
  const double before = rssMb();
  for (int k = 1; k <= 200; ++k) {
    server->publish(stateAt(k));
    std::this_thread::sleep_for(milliseconds(10));
    if (k % 4 == 0) {
      double took = 0;
      const std::string r = fetch(port, "/state", &took);
      EXPECT_EQ(r.substr(0, 12), "HTTP/1.1 200") << k;
      ms.push_back(took);
    }
  }
  server->publish(stateAt(1000));
  std::this_thread::sleep_for(milliseconds(300));
  done = true;
  reading.join();
  std::sort(ms.begin(), ms.end());
  const double p99 = ms[ms.size() * 99 / 100];
  std::printf(
      "/state with 300 slowloris and 100 readers (10 never reading): p50 %.2f ms, p99 %.2f "
      "ms; RSS %+.1f MB over 200 states\n",
      ms[ms.size() / 2], p99, rssMb() - before);
  EXPECT_LT(p99, 100.0);
  int current = 0;
  for (const auto& l : last) current += l.find("\"t\":1000,") != std::string::npos;
  EXPECT_EQ(current, 90) << "every reading reader has the last state; one has: " << last[0];
  EXPECT_LT(rssMb() - before, 20.0);
  const auto t0 = Clock::now();
  server.reset();  // Ctrl-C
  const double exit_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  EXPECT_LT(exit_ms, 500.0) << "the server stops at once, slow peers or not";
  for (int fd : slowloris) ::close(fd);
  for (int fd : readers) ::close(fd);
}

// A reader that stops reading is not queued for: when it reads again it is at the latest state
// within a second, whatever was published meanwhile.
TEST(PageServer, ASlowReaderGetsTheLatestStateNotAQueue) {
  const int port = freePort();
  LiveServer server(std::to_string(port));
  const int fd = dial(port);
  ASSERT_GE(fd, 0);
  sendAll(fd, get(port, "/events"));
  LiveState s;
  s.source = std::string(4000, 'x');  // about 5 kB a state: 5000 states are 25 MB unread
  for (int k = 1; k <= 5000; ++k) {
    s.t = k;
    server.publish(s);
    if (k % 50 == 0) std::this_thread::sleep_for(milliseconds(10));
  }
  std::string got;
  const auto t0 = Clock::now();
  while (got.find("\"t\":5000,") == std::string::npos &&
         Clock::now() - t0 < std::chrono::seconds(3))
    got += receive(fd, 50);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  std::size_t events = 0;
  for (std::size_t at = 0; (at = got.find("data: ", at)) != std::string::npos; ++at) ++events;
  std::printf("reader back after 5000 states: latest in %.0f ms, %zu events on the way\n", ms,
              events);
  EXPECT_NE(got.find("\"t\":5000,"), std::string::npos);
  EXPECT_LT(events, 200u) << "the states it could not take were skipped, not queued";
  ::close(fd);
}

// Connections beyond the cap are closed at once, and the page is served again when they go.
TEST(PageServer, ConnectionsBeyondTheCapAreClosedAndThePageComesBack) {
  rlimit files{};
  ::getrlimit(RLIMIT_NOFILE, &files);
  if (files.rlim_max < 1400) GTEST_SKIP() << "fewer than 1400 file descriptors allowed: skipped";
  files.rlim_cur = std::max<rlim_t>(files.rlim_cur, 1400);  // 600 clients + 512 server ends
  ::setrlimit(RLIMIT_NOFILE, &files);
  const int port = freePort();
  LiveServer server(std::to_string(port));
  std::vector<int> held;
  for (int i = 0; i < 600; ++i) {
    const int fd = dial(port);
    if (fd >= 0) held.push_back(fd);
  }
  std::this_thread::sleep_for(milliseconds(200));
  int closed_at_once = 0;
  for (int fd : held) {
    bool closed = false;
    receive(fd, 0, &closed);
    pollfd p{fd, POLLIN, 0};
    closed_at_once += ::poll(&p, 1, 0) > 0 && closed;
  }
  EXPECT_GE(closed_at_once, 80) << "of 600 connections, those over 512 are closed";
  for (int fd : held) ::close(fd);
  std::this_thread::sleep_for(milliseconds(200));
  EXPECT_EQ(fetch(port, "/state").substr(0, 12), "HTTP/1.1 200");
}

// One connection, several requests (a browser's keep-alive); a peer that sends nothing is
// dropped after 5 s.
TEST(PageServer, KeepAliveServesSeveralRequestsAndAnIdlePeerIsDropped) {
  const int port = freePort();
  LiveServer server(std::to_string(port));
  server.publish(stateAt(7));
  const int fd = dial(port);
  ASSERT_GE(fd, 0);
  sendAll(fd, get(port, "/state") + get(port, "/state"));
  std::string got;
  for (int i = 0; i < 20; ++i) got += receive(fd, 20);
  std::size_t answers = 0;
  for (std::size_t at = 0; (at = got.find("HTTP/1.1 200", at)) != std::string::npos; ++at)
    ++answers;
  EXPECT_EQ(answers, 2u) << got;
  bool closed = false;
  const auto t0 = Clock::now();
  receive(fd, 8000, &closed);
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  EXPECT_TRUE(closed);
  EXPECT_GT(s, 4.0);
  EXPECT_LT(s, 6.5);
  ::close(fd);
}

}  // namespace
