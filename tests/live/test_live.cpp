// The live path as a user drives it: a pseudo-terminal pair (socat, started and stopped here) fed
// by `azimuth replay` at real-time speed with a BROAD recording, read by `azimuth stream`; the
// device unplugged and plugged back; the page in headless Chromium; malformed lines; a headerless
// device; the raw record; `calibrate mag --live`.
#include <fcntl.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "cli/cli_support.hpp"
#include "live/live_support.hpp"

namespace {
using namespace clitest;
using namespace livetest;

const char* kCli = AZIMUTH_CLI;

/// The first `seconds` of BROAD trial 02 (286 Hz), as plain text; empty when BROAD is absent.
fs::path broadPiece(double seconds) {
  const fs::path gz = fs::path(AZIMUTH_BROAD_DIR) / "02_undisturbed_slow_rotation_B.csv.gz";
  if (!fs::exists(gz)) return {};
  const fs::path out = tmp("broad_" + std::to_string(static_cast<int>(seconds)) + "s.csv");
  const std::string cmd = std::string(kCli) + " replay " + gz.string() +
                          " --to - --speed 0 --seconds " + std::to_string(seconds) + " > " +
                          out.string() + " 2>/dev/null";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return out;
}

/// "stream: 2556 lines" -> 2556: the number before `word` on the line starting with `prefix`.
long numberBefore(const std::string& text, const std::string& prefix, const std::string& word) {
  for (const auto& l : lines(text)) {
    if (l.rfind(prefix, 0) != 0) continue;
    const auto at = l.find(" " + word);
    if (at == std::string::npos) continue;
    std::size_t b = l.rfind(' ', at - 1);
    b = b == std::string::npos ? 0 : b + 1;
    return std::stol(l.substr(b, at - b));
  }
  return -1;
}

#define REQUIRE_SOCAT()                                   \
  if (findTool({"/usr/bin/socat", "/bin/socat"}).empty()) \
  GTEST_SKIP() << "socat not found (Debian's socat makes the pseudo-terminal pair): skipped"
#define REQUIRE_TOOLS()                 \
  REQUIRE_SOCAT();                      \
  const fs::path piece = broadPiece(8); \
  if (piece.empty()) GTEST_SKIP() << "BROAD trial 02 not found in " AZIMUTH_BROAD_DIR ": skipped"

TEST(Live, StreamFollowsAReplayedRecordingAsItArrivesAndEqualsFuse) {
  REQUIRE_TOOLS();
  PtyPair pty(tmp("pty").parent_path());
  ASSERT_TRUE(pty.start()) << readText(pty.log);
  const fs::path out = tmp("stream.csv"), err = tmp("stream.err");
  // stream's rows on a pipe, each line stamped with the time it reached this test.
  const std::string stamp =
      "bash -c 'while IFS= read -r l; do echo \"${EPOCHREALTIME/./}000 $l\"; "
      "done' > " +
      tmp("stamped.txt").string();
  Proc stream(std::string(kCli) + " stream " + pty.device.string() + " --reconnect-timeout 2 2>" +
                  err.string() + " | " + stamp,
              tmp("stream.log"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto t_replay = std::chrono::duration_cast<std::chrono::nanoseconds>(
                            std::chrono::system_clock::now().time_since_epoch())
                            .count();
  Proc replay(std::string(kCli) + " replay " + piece.string() + " --to " + pty.feed.string(),
              tmp("replay.log"));
  ASSERT_EQ(replay.wait(30), 0) << readText(tmp("replay.log"));
  const auto t_end = std::chrono::duration_cast<std::chrono::nanoseconds>(
                         std::chrono::system_clock::now().time_since_epoch())
                         .count();
  pty.stop();  // the device goes away; stream gives up after 2 s
  ASSERT_EQ(stream.wait(10), 0) << readText(err);
  const auto stamped = lines(readText(tmp("stamped.txt")));
  ASSERT_GT(stamped.size(), 2u) << readText(err);
  // Rows came out long before the input ended (the first within 100 ms of its line: the next
  // test, which writes the lines itself; here replay's own start-up is included).
  const long long first_row = std::stoll(stamped[1].substr(0, stamped[1].find(' ')));
  const double first_ms = static_cast<double>(first_row - t_replay) / 1e6;
  RecordProperty("first_row_ms", std::to_string(first_ms));
  std::printf("first fused row %.1f ms after replay started; input ended %.1f s later\n", first_ms,
              static_cast<double>(t_end - first_row) / 1e9);
  EXPECT_LT(first_row, t_end - 5'000'000'000LL) << "rows came out while the input was still coming";
  // The rows equal fuse's on the same recording.
  std::string rows;
  for (const auto& l : stamped) rows += l.substr(l.find(' ') + 1) + "\n";
  const Result fused = runCli("fuse " + piece.string() + " -o " + out.string());
  ASSERT_EQ(fused.code, 0) << fused.out;
  EXPECT_TRUE(sameText(rows, readText(out)));
  const std::string e = readText(err);
  EXPECT_NE(e.find("latency"), std::string::npos) << e;
  EXPECT_NE(e.find(" 0 malformed"), std::string::npos) << e;
}

TEST(Live, TheFirstRowComesWithin100msOfTheFirstLine) {
  REQUIRE_TOOLS();
  PtyPair pty(tmp("pty").parent_path());
  ASSERT_TRUE(pty.start());
  const fs::path stamped = tmp("stamped.txt");
  const std::string stamp =
      "bash -c 'while IFS= read -r l; do echo \"${EPOCHREALTIME/./}000 $l\"; "
      "done' > " +
      stamped.string();
  Proc stream(
      std::string(kCli) + " stream " + pty.device.string() + " --reconnect-timeout 1 | " + stamp,
      tmp("stream.log"));
  // This test is the device: the header, then one BROAD line at a time, at 286 Hz.
  const auto rec = lines(readText(piece));
  const int fd = ::open(pty.feed.c_str(), O_WRONLY | O_NOCTTY);
  ASSERT_GE(fd, 0);
  const auto put = [fd](const std::string& l) {
    const std::string t = l + "\n";
    return ::write(fd, t.data(), t.size()) == static_cast<ssize_t>(t.size());
  };
  const auto nowNs = [] {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::system_clock::now().time_since_epoch())
        .count();
  };
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_TRUE(put(rec[0]));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const long long t_first = nowNs();
  ASSERT_TRUE(put(rec[1]));
  long long t_row = 0;
  for (int i = 0; i < 200 && t_row == 0; ++i) {  // up to 2 s
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const auto got = lines(readText(stamped));
    if (got.size() >= 2) t_row = std::stoll(got[1].substr(0, got[1].find(' ')));
  }
  for (std::size_t i = 2; i < 300 && i < rec.size(); ++i) {
    ASSERT_TRUE(put(rec[i]));
    std::this_thread::sleep_for(std::chrono::microseconds(3500));
  }
  ::close(fd);
  pty.stop();
  stream.wait(10);
  ASSERT_GT(t_row, 0) << "no row within 2 s: " << readText(tmp("stream.log"));
  const double ms = static_cast<double>(t_row - t_first) / 1e6;
  RecordProperty("first_row_ms", std::to_string(ms));
  std::printf("first fused row %.2f ms after its line was written\n", ms);
  EXPECT_LT(ms, 100.0);
  EXPECT_EQ(lines(readText(stamped)).size(), 300u) << "every line written gave its row";
}

TEST(Live, AnUnpluggedDeviceLosesOnlyTheLinesSentWhileItWasGone) {
  REQUIRE_TOOLS();
  PtyPair pty(tmp("pty").parent_path());
  ASSERT_TRUE(pty.start());
  const fs::path out = tmp("stream.csv"), err = tmp("stream.err"), rlog = tmp("replay.log");
  Proc stream(std::string(kCli) + " stream " + pty.device.string() + " --reconnect-timeout 2 -o " +
                  out.string(),
              err);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  Proc replay(std::string(kCli) + " replay " + piece.string() + " --to " + pty.feed.string(), rlog);
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  pty.stop();  // unplugged
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  ASSERT_TRUE(pty.start());  // plugged back
  ASSERT_EQ(replay.wait(30), 0) << readText(rlog);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  pty.stop();
  ASSERT_EQ(stream.wait(10), 0) << readText(err);
  const std::string e = readText(err), r = readText(rlog);
  const long lines_sent = numberBefore(r, "replay: ", "lines,");
  const long dropped = numberBefore(r, "replay: ", "dropped");
  const long rows = numberBefore(e, "stream: ", "rows");
  const long lost = numberBefore(e, "stream: ", "lines lost");
  ASSERT_GT(lines_sent, 2000) << r;
  EXPECT_GT(dropped, 100) << "a second of lines is dropped while unplugged: " << r;
  EXPECT_NE(e.find("1 reconnections"), std::string::npos) << e;
  // Every line is either fused or counted as lost; the lost ones are those replay could not
  // send, plus at most the few that were in the pseudo-terminal's buffers when it vanished.
  EXPECT_EQ(rows + lost, lines_sent) << e << r;
  EXPECT_GE(lost, dropped) << e << r;
  EXPECT_LE(lost, dropped + 10) << e << r;
  EXPECT_EQ(static_cast<long>(lines(readText(out)).size()) - 1, rows);
}

TEST(Live, ThePageShowsTheOrientationChangingAndTheStreamsNumbers) {
  REQUIRE_TOOLS();
  const std::string browser =
      findTool({"/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"});
  if (browser.empty()) GTEST_SKIP() << "no chromium found (install Debian's chromium): skipped";
  PtyPair pty(tmp("pty").parent_path());
  ASSERT_TRUE(pty.start());
  const int port = 18000 + static_cast<int>(::getpid() % 1000);
  const fs::path out = tmp("stream.csv"), err = tmp("stream.err");
  Proc stream(std::string(kCli) + " stream " + pty.device.string() + " --serve " +
                  std::to_string(port) + " --reconnect-timeout 2 --outputs all -o " + out.string(),
              err);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  Proc replay(std::string(kCli) + " replay " + piece.string() + " --to " + pty.feed.string(),
              tmp("replay.log"));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const std::string url = "http://127.0.0.1:" + std::to_string(port) + "/";
  const std::string flags =
      " --headless=new --no-sandbox --disable-gpu --hide-scrollbars "
      "--window-size=1000,720 --timeout=1500 ";
  const fs::path a = tmp("page1.png"), b = tmp("page2.png"), dom = tmp("page.html");
  ASSERT_EQ(
      std::system((browser + flags + "--screenshot=" + a.string() + " " + url + " >/dev/null 2>&1")
                      .c_str()),
      0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  ASSERT_EQ(
      std::system((browser + flags + "--screenshot=" + b.string() + " " + url + " >/dev/null 2>&1")
                      .c_str()),
      0);
  ASSERT_EQ(
      std::system(
          (browser + flags + "--dump-dom " + url + " > " + dom.string() + " 2>/dev/null").c_str()),
      0);
  ASSERT_EQ(replay.wait(30), 0);
  pty.stop();
  ASSERT_EQ(stream.wait(10), 0) << readText(err);
  ASSERT_GT(fs::file_size(a), 20000u) << "a blank page is a few kB";
  EXPECT_NE(readText(a), readText(b)) << "the page changed over a second";
  // The numbers on the page are the stream's: find its row with the page's t.
  const std::string html = readText(dom);
  const auto value = [&](const std::string& id) {
    const auto at = html.find("id=\"" + id + "\">");
    EXPECT_NE(at, std::string::npos) << id;
    if (at == std::string::npos) return std::nan("");
    const std::string text = html.substr(at + id.size() + 6, 20);
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    return end == text.c_str() ? std::nan("") : v;  // "-": no data shown
  };
  const double t = value("t"), heading = value("heading"), pitch = value("pitch"),
               roll = value("roll"), tilt_sigma = value("tiltSigma");
  EXPECT_NE(html.find("id=\"magDisturbed\">clean<"), std::string::npos);
  ASSERT_TRUE(std::isfinite(t)) << html.substr(0, 2000);
  EXPECT_GT(t, 1.0) << "data had arrived";
  bool found = false;
  for (const auto& l : lines(readText(out))) {
    std::vector<double> f;
    std::stringstream ss(l);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(std::atof(x.c_str()));
    if (f.size() < 9 || std::fabs(f[0] - t) > 0.0005) continue;
    found = true;
    EXPECT_NEAR(heading, f[8], 0.051);
    EXPECT_NEAR(pitch, f[6], 0.051);
    EXPECT_NEAR(roll, f[7], 0.051);
    // --outputs all: tilt_sigma_deg is column 22 (docs/recordings.md), shown to 2 decimals.
    ASSERT_GT(f.size(), 22u);
    EXPECT_NEAR(tilt_sigma, f[22], 0.0051);
  }
  EXPECT_TRUE(found) << "no row of the stream at t = " << t;
  // Loopback only unless another address is asked for: nothing listens on the other addresses.
  EXPECT_NE(readText(err).find("http://127.0.0.1:" + std::to_string(port)), std::string::npos);
}

TEST(Live, OverTcpReplayListensAndStreamConnects) {
  const fs::path piece = broadPiece(8);
  if (piece.empty()) GTEST_SKIP() << "BROAD trial 02 not found in " AZIMUTH_BROAD_DIR ": skipped";
  const int port = 19000 + static_cast<int>(::getpid() % 1000);
  const std::string target = "tcp://127.0.0.1:" + std::to_string(port);
  const fs::path out = tmp("tcp.csv"), err = tmp("stream.err");
  // stream first: it waits for the port to listen, as for a device that is not plugged in yet.
  Proc stream(std::string(kCli) + " stream " + target + " --reconnect-timeout 1 -o " + out.string(),
              err);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  Proc replay(std::string(kCli) + " replay " + piece.string() + " --speed 4 --to " + target,
              tmp("replay.log"));
  ASSERT_EQ(replay.wait(30), 0) << readText(tmp("replay.log"));
  ASSERT_EQ(stream.wait(10), 0) << readText(err);
  const Result fused = runCli("fuse " + piece.string() + " -o " + tmp("fuse.csv").string());
  ASSERT_EQ(fused.code, 0);
  EXPECT_TRUE(sameText(readText(out), readText(tmp("fuse.csv")))) << readText(err);
}

TEST(Live, MalformedLinesAreCountedAndShownButNotFatal) {
  const fs::path in = tmp("in.csv");
  std::string text = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
  for (int i = 0; i < 100; ++i) {
    text += std::to_string(0.01 * i) + ",0,0,0,0,0,9.81\n";
    if (i == 30) text += "garbage\n";
    if (i == 60) text += std::to_string(0.01 * i + 0.005) + ",0,0,x,0,0,9.81\n";
  }
  std::ofstream(in) << text;
  const Result r = runCli("stream - -o " + tmp("out.csv").string() + " --record " +
                          tmp("raw.csv").string() + " < " + in.string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("2 malformed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("expected 7 fields"), std::string::npos) << "the first shown: " << r.out;
  EXPECT_NE(r.out.find("not a number: 'x'"), std::string::npos) << r.out;
  EXPECT_EQ(lines(readText(tmp("out.csv"))).size(), 101u);
  EXPECT_EQ(readText(tmp("raw.csv")), text) << "--record keeps every line as it came";
}

// One NUL byte (serial noise, a wrong baud rate) or an over-long line is one malformed line: the
// stream goes on from the next line, from a pipe and from a file (before, it read the same line
// for ever at full CPU, deaf to Ctrl-C and SIGTERM, and wrote nothing but the header).
TEST(Live, ANulByteOrAnOverlongLineIsOneMalformedLine) {
  std::string head = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n", a, b;
  for (int i = 0; i < 100; ++i) (i < 50 ? a : b) += std::to_string(0.01 * i) + ",0,0,0,0,0,9.81\n";
  const std::string nul = std::string("0.4") + '\0' + "95,0,0,0,0,0,9.81\n";
  const std::string text = head + a + nul + std::string(2u << 20, '7') + "\n" + b;
  const fs::path in = tmp("in.csv");
  std::ofstream(in, std::ios::binary) << text;
  const std::string args =
      " stream - -o " + tmp("out.csv").string() + " --record " + tmp("raw.csv").string();
  const std::string cli = std::string("timeout -s KILL 60 ") + kCli;  // a hang fails, not blocks
  for (const std::string& cmd : {"cat " + in.string() + " | " + cli + args,  // a pipe
                                 cli + args + " < " + in.string()}) {        // a file
    const Result r = runShell(cmd);
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("2 malformed"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(":52: NUL byte"), std::string::npos) << r.out;
    EXPECT_EQ(lines(readText(tmp("out.csv"))).size(), 101u) << "every good row fused";
    EXPECT_NE(readText(tmp("raw.csv")).find(nul), std::string::npos) << "recorded as it came";
  }
}

/// Waits (up to 20 s) until `log` holds `text`.
static void waitForText(const fs::path& log, const std::string& text) {
  for (int i = 0; i < 1000 && readText(log).find(text) == std::string::npos; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

// A device that never sends its header, and a replay waiting out a long gap in its time stamps,
// stop on Ctrl-C and SIGTERM at once (before, both ignored them: the header read retried on
// every interrupted read, the replay slept through the gap, 900 s here, without a word).
TEST(Live, ASilentDeviceAndAReplayGapStopOnASignal) {
  REQUIRE_SOCAT();
  const fs::path dir = tmp("silent");
  fs::create_directories(dir);
  PtyPair pty(dir);
  ASSERT_TRUE(pty.start());
  for (int sig : {SIGINT, SIGTERM}) {
    const fs::path log = dir / ("stream" + std::to_string(sig) + ".log");
    Proc s(std::string(kCli) + " stream " + pty.device.string() + " -o " + (dir / "o.csv").string(),
           log);
    waitForText(log, "(Ctrl-C stops)");  // its stop handlers are installed
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    s.signal(sig);
    EXPECT_NE(s.wait(3), -1) << "signal " << sig << " ignored: " << readText(log);
    // The shell of the group dies at once; stream writes its message on its way out.
    waitForText(log, "stopped while waiting for the header line");
    EXPECT_NE(readText(log).find("stopped while waiting for the header line"), std::string::npos)
        << readText(log);
  }
  pty.stop();
  std::ofstream(dir / "gap.csv") << "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n0,0,0,0,0,0,9.81\n"
                                    "900,0,0,0,0,0,9.81\n";
  const fs::path log = dir / "replay.log";
  Proc r(std::string(kCli) + " replay " + (dir / "gap.csv").string() + " --to - >/dev/null", log);
  waitForText(log, "the next line is 900.0 s later");
  r.signal(SIGTERM);
  EXPECT_NE(r.wait(3), -1) << "replay slept through SIGTERM: " << readText(log);
  EXPECT_NE(readText(log).find("the next line is 900.0 s later"), std::string::npos)
      << readText(log);
}

// One corrupt stamp that jumps ahead (3.5 -> 900.5) is one dropped line; the stream goes on from
// the stamp before it (before, every later line was "time goes backwards": 5000 of 5000 dropped,
// and 256 287 phantom lost lines). A real jump, after which the stamps go on, is a gap: kept.
TEST(Live, OneCorruptStampIsDroppedAndARealJumpIsAGap) {
  std::string corrupt = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n", gap = corrupt;
  for (int i = 0; i < 5000; ++i) {
    const double t = 0.01 * i;
    corrupt += std::to_string(i == 350 ? 900.5 : t) + ",0,0,0,0,0,9.81\n";
    gap += std::to_string(i >= 350 ? t + 100 : t) + ",0,0,0,0,0,9.81\n";
  }
  std::ofstream(tmp("corrupt.csv")) << corrupt;
  std::ofstream(tmp("gap.csv")) << gap;
  const std::string cli = std::string("timeout -s KILL 60 ") + kCli + " stream - -o ";
  const Result a =
      runShell("cat " + tmp("corrupt.csv").string() + " | " + cli + tmp("a.csv").string());
  EXPECT_EQ(a.code, 0) << a.out;
  EXPECT_NE(a.out.find("5000 lines, 4999 rows fused"), std::string::npos) << a.out;
  EXPECT_NE(a.out.find("1 malformed"), std::string::npos) << a.out;
  EXPECT_NE(a.out.find(":352: time stamp 900.500000 s jumps ahead"), std::string::npos) << a.out;
  EXPECT_NE(a.out.find("0 lines lost"), std::string::npos) << a.out;
  const Result b = runShell("cat " + tmp("gap.csv").string() + " | " + cli + tmp("b.csv").string());
  EXPECT_EQ(b.code, 0) << b.out;
  EXPECT_NE(b.out.find("5000 lines, 5000 rows fused"), std::string::npos) << b.out;
  // The 100 s jump is 10 000 lines lost (before, a gap longer than a filter's longest dt was
  // counted as a gap of 0 lines).
  EXPECT_NE(b.out.find("10000 lines lost (by the time stamps, in 1 gaps)"), std::string::npos)
      << b.out;
}

// A regular file as SOURCE is read once, to its end (before, each end of file was "the device
// went away": 6000 rows became 3.8 M in 5 s); an output or a recording that is the source is
// refused with the source untouched (before, `-o IN`, `--record IN` and `- --record IN < IN`
// destroyed it).
TEST(Live, AFileSourceEndsAndAnOutputThatIsTheSourceIsRefused) {
  std::string text = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
  for (int i = 0; i < 6000; ++i) text += std::to_string(0.01 * i) + ",0,0,0,0,0,9.81\n";
  const fs::path in = tmp("in.csv");
  std::ofstream(in) << text;
  const std::string cli = std::string("timeout -s KILL 60 ") + kCli + " stream ";
  const Result r = runShell(cli + in.string() + " -o " + tmp("out.csv").string());
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("6000 lines, 6000 rows fused"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0 reconnections"), std::string::npos) << r.out;
  EXPECT_EQ(lines(readText(tmp("out.csv"))).size(), 6001u);
  for (const std::string& args :
       {in.string() + " -o " + in.string(),
        in.string() + " --record " + in.string() + " -o " + tmp("o2.csv").string(),
        "- --record " + in.string() + " -o " + tmp("o3.csv").string() + " < " + in.string()}) {
    const Result bad = runShell(cli + args);
    EXPECT_EQ(bad.code, 1) << args << ": " << bad.out;
    EXPECT_NE(bad.out.find("is the input"), std::string::npos) << args << ": " << bad.out;
    EXPECT_EQ(readText(in), text) << args << ": the source was changed";
  }
}

// `stream -o FILE` writes the named file itself, each row flushed as computed: a reader sees the
// rows while the stream runs, and a killed stream keeps them (before, a hidden temporary file
// was renamed at a clean exit only: `tail -f` saw nothing and SIGKILL lost every row).
TEST(Live, AStreamOutputFileHasItsRowsWhileItRunsAndAfterAKill) {
  const fs::path dir = tmp("direct");
  fs::create_directories(dir);
  std::string first = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
  for (int i = 0; i < 100; ++i) first += std::to_string(0.01 * i) + ",0,0,0,0,0,9.81\n";
  std::ofstream(dir / "first.csv") << first;
  const fs::path out = dir / "out.csv";
  Proc p("{ cat " + (dir / "first.csv").string() + "; sleep 30; } | " + kCli + " stream - -o " +
             out.string(),
         dir / "log");
  std::size_t seen = 0;
  for (int i = 0; i < 100 && seen < 101; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    seen = fs::exists(out) ? lines(readText(out)).size() : 0;
  }
  EXPECT_EQ(seen, 101u) << "the header and 100 rows, while the stream runs";
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  p.signal(SIGKILL);
  p.wait(5);
  EXPECT_EQ(lines(readText(out)).size(), 101u) << "kept after SIGKILL";
}

/// "stream: peak memory 9.3 MB" -> 9.3; -1 when absent.
static double peakMb(const std::string& out) {
  const auto at = out.find("stream: peak memory ");
  return at == std::string::npos ? -1.0 : std::stod(out.substr(at + 20));
}

// A long session runs in constant memory: 2 million rows peak within 3 MB of 200 000, with time
// stamps that advance and with stamps that never do (before: 18 MB at 2 M rows, growing with
// every row's latency kept; 280 MB with constant stamps, the unit check's window never closing).
TEST(Live, AStreamOfMillionsOfRowsRunsInConstantMemory) {
  auto run = [](long n, const char* stamp) {
    const std::string gen =
        "awk 'BEGIN { print \"t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\"; for (i = "
        "0; i < " +
        std::to_string(n) + "; i++) printf \"%.4f,0,0,0,0,0,9.81\\n\", " + stamp + " }'";
    // Stamps that do not advance fail the unit check (issue 26.9); the memory is what is tested.
    const std::string check = std::string(stamp) == "1" ? " --no-unit-check" : "";
    const Result r =
        runShell(gen + " | timeout -s KILL 120 " + kCli + " stream - -o /dev/null" + check);
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find(std::to_string(n) + " lines, " + std::to_string(n) + " rows fused"),
              std::string::npos)
        << r.out;
    return peakMb(r.out);
  };
  for (const char* stamp : {"i * 0.01", "1"}) {
    const double small = run(200000, stamp), large = run(2000000, stamp);
    std::printf("stamps %s: peak memory %.1f MB at 200 000 rows, %.1f MB at 2 000 000\n", stamp,
                small, large);
    ASSERT_GT(small, 0);
    EXPECT_LT(large - small, 3.0) << stamp;
  }
}

// Issue 27.1: a device that sends one sensor per line (gyro 200 Hz, accelerometer 100 Hz,
// magnetometer 50 Hz), read through a pseudo-terminal as it arrives, gives the rows fuse gives
// for the same lines as a file.
TEST(Live, AMixedTypeDeviceThroughAPseudoTerminalEqualsFuse) {
  REQUIRE_SOCAT();
  const fs::path truth = tmp("mixed_truth.csv"), mixed = tmp("mixed_dev.csv");
  ASSERT_EQ(runCli("simulate random-motion --duration 10 --seed 4 --rate 200 -o " +
                   tmp("mixed_raw.csv").string() + " --truth " + truth.string())
                .code,
            0);
  const auto rec = lines(readText(truth));
  const auto h = csvFields(rec[0]);
  const auto at = [&](const char* n) {
    return static_cast<std::size_t>(std::find(h.begin(), h.end(), n) - h.begin());
  };
  std::ofstream mx(mixed);
  mx << "t_s,sensor,x,y,z\n";
  for (std::size_t k = 1; k < rec.size(); ++k) {
    const auto f = csvFields(rec[k]);
    const std::string t = f[at("t_s")];
    const auto line = [&](const char* name, const std::string& p) {
      mx << t << "," << name << "," << f[at((p + "_x").c_str())] << "," << f[at((p + "_y").c_str())]
         << "," << f[at((p + "_z").c_str())] << "\n";
    };
    line("gyroscope", "gyr");
    if (k % 2 == 0) line("accelerometer", "acc");
    if (k % 4 == 0) line("magnetic_field", "mag");
  }
  mx.close();
  const fs::path fused = tmp("mixed_fused.csv"), streamed = tmp("mixed_streamed.csv");
  const Result f = runCli("fuse " + mixed.string() + " -o " + fused.string());
  ASSERT_EQ(f.code, 0) << f.out;
  PtyPair pty(tmp("pty").parent_path());
  ASSERT_TRUE(pty.start()) << readText(pty.log);
  const fs::path err = tmp("mixed_stream.err");
  Proc stream(std::string(kCli) + " stream " + pty.device.string() + " --reconnect-timeout 1 -o " +
                  streamed.string(),
              err);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  Proc replay(
      std::string(kCli) + " replay " + mixed.string() + " --speed 4 --to " + pty.feed.string(),
      tmp("mixed_replay.log"));
  ASSERT_EQ(replay.wait(30), 0) << readText(tmp("mixed_replay.log"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  pty.stop();
  ASSERT_EQ(stream.wait(10), 0) << readText(err);
  EXPECT_NE(readText(err).find(" 0 malformed"), std::string::npos) << readText(err);
  EXPECT_EQ(lines(readText(streamed)).size(), rec.size()) << "one row per gyro line";
  EXPECT_TRUE(sameText(readText(streamed), readText(fused)));
}

TEST(Live, AHeaderlessDeviceWithColumnsInOrderAndHostTime) {
  std::string text;
  for (int i = 0; i < 60; ++i) text += std::to_string(i) + ",0,0,0,0,0,1\n";  // ms, rad/s, g
  std::ofstream(tmp("in.csv")) << text;
  const Result r = runCli(
      "stream - --columns t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z --time-unit ms "
      "--acc-unit g -o " +
      tmp("out.csv").string() + " < " + tmp("in.csv").string());
  ASSERT_EQ(r.code, 0) << r.out;
  const auto out = lines(readText(tmp("out.csv")));
  ASSERT_EQ(out.size(), 61u) << r.out;
  EXPECT_EQ(out[2].substr(0, 6), "0.001,") << "the device's ms as s";
  // --host-time: a device without a time column; the time stamps are this computer's, from 0 at
  // the first line.
  std::string no_t;
  for (int i = 0; i < 60; ++i) no_t += "0,0,0,0,0,9.81\n";
  std::ofstream(tmp("in6.csv")) << no_t;
  const Result h = runCli("stream - --host-time --columns gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z -o " +
                          tmp("host.csv").string() + " < " + tmp("in6.csv").string());
  ASSERT_EQ(h.code, 0) << h.out;
  const auto hl = lines(readText(tmp("host.csv")));
  ASSERT_EQ(hl.size(), 61u);
  EXPECT_EQ(hl[1].substr(0, 2), "0,");
  EXPECT_LT(std::stod(hl.back().substr(0, hl.back().find(','))), 1.0);
}

TEST(Live, CalibrateMagLiveWritesTheEllipsoidFitWhenCoverageIsReached) {
  const fs::path raw = tmp("free.csv"), cal = tmp("cal.json");
  ASSERT_EQ(runCli("simulate mag-free-rotation -o " + raw.string()).code, 0);
  const Result r = runCli("calibrate mag --live - --field-uT 50 --min-coverage 0.8 -o " +
                          cal.string() + " < " + raw.string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("coverage"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("reached their thresholds"), std::string::npos) << r.out;
  const std::string j = readText(cal);
  EXPECT_NE(j.find("\"method\": \"ellipsoid\""), std::string::npos) << j;
  EXPECT_NE(j.find("\"unit\": \"uT\""), std::string::npos);
  // The unit must be stated here as for a session file.
  const Result none =
      runCli("calibrate mag --live - -o " + tmp("x.json").string() + " < " + raw.string());
  EXPECT_NE(none.code, 0);
  EXPECT_NE(none.out.find("--field-uT"), std::string::npos) << none.out;
}

/// Runs `azimuth ARGS` with its standard output (and error) on a pseudo-terminal, as in a user's
/// terminal; what the terminal showed. Standard input is /dev/null.
std::string onATerminal(const std::string& args) {
  int master = -1;
  const pid_t pid = ::forkpty(&master, nullptr, nullptr, nullptr);
  if (pid == 0) {
    const int null = ::open("/dev/null", O_RDONLY);
    ::dup2(null, STDIN_FILENO);
    const std::string cmd = std::string(kCli) + " " + args;
    ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  std::string seen;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(master, buf, sizeof buf);
    if (n <= 0) break;  // EIO once the child has closed the terminal
    seen.append(buf, static_cast<std::size_t>(n));
  }
  ::close(master);
  ::waitpid(pid, nullptr, 0);
  return seen;
}

// 29.6: stream on a terminal without -o does not flood it with 100-286 rows a second: it says
// where the rows go and shows progress; -o - prints them there when asked.
TEST(Live, StreamOnATerminalSaysWhereTheRowsGoInsteadOfFloodingIt) {
  const fs::path in = tmp("terminal.csv");
  ASSERT_EQ(runShell("gzip -dc " + std::string(AZIMUTH_SOURCE_DIR) +
                     "/examples/synthetic_rotation.csv.gz > " + in.string())
                .code,
            0);
  const std::string shown = onATerminal("stream " + in.string());
  EXPECT_NE(shown.find("standard output is a terminal: the rows are not printed there (-o FILE "
                       "writes them, -o - prints them here)"),
            std::string::npos)
      << shown;
  EXPECT_EQ(shown.find("t_s,qw"), std::string::npos) << "no rows on the terminal";
  EXPECT_NE(shown.find("2000 rows fused"), std::string::npos) << shown;
  const std::string asked = onATerminal("stream " + in.string() + " -o -");
  EXPECT_NE(asked.find("t_s,qw"), std::string::npos) << "-o - prints the rows";
  EXPECT_EQ(asked.find("standard output is a terminal"), std::string::npos);
  // Not a terminal (a pipe): the rows, as before.
  const Result piped = runShell(std::string(kCli) + " stream " + in.string() + " | head -c 300");
  EXPECT_NE(piped.out.find("t_s,qw"), std::string::npos) << piped.out;
}

// 29.6: replay into a pseudo-terminal that nobody reads fills it and blocks; Ctrl-C still stops
// it (before: blocked in write(), it ignored the signal). And --start skips a recording's rest.
TEST(Live, ReplayIntoATerminalNobodyReadsStopsOnCtrlC) {
  REQUIRE_SOCAT();
  const fs::path dir = tmp("unread");
  fs::create_directories(dir);
  PtyPair pty(dir);
  ASSERT_TRUE(pty.start());
  std::string text = "t_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
  for (int i = 0; i < 200000; ++i) text += std::to_string(0.01 * i) + ",0,0,0,0,0,9.81\n";
  std::ofstream(dir / "long.csv") << text;
  const fs::path log = dir / "replay.log";
  Proc r(std::string(kCli) + " replay " + (dir / "long.csv").string() + " --speed 0 --to " +
             pty.feed.string(),
         log);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // the buffers fill up
  ASSERT_EQ(r.wait(0.1), -1) << "replay ended: nobody reads, it must be waiting: " << readText(log);
  r.signal(SIGINT);
  EXPECT_NE(r.wait(3), -1) << "replay ignored Ctrl-C while the terminal was full";
  pty.stop();
  const Result skipped = runShell(std::string(kCli) + " replay " + (dir / "long.csv").string() +
                                  " --speed 0 --start 1999.5 --to - | head -n 3");
  EXPECT_NE(skipped.out.find("t_s,gyr_x"), std::string::npos) << skipped.out;
  EXPECT_NE(skipped.out.find("\n1999.500000,"), std::string::npos) << skipped.out;
}

// 29.7: the calibration page's bar counts what arrives (before: "rate 0.0 Hz ... rows 0" while
// 962 samples were shown) and its coverage bar marks the coverage the fit waits for.
TEST(Live, TheCalibrationPageCountsTheRowsAndMarksTheCoverageNeeded) {
  const std::string browser =
      findTool({"/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome"});
  if (browser.empty()) GTEST_SKIP() << "no chromium found (install Debian's chromium): skipped";
  const fs::path raw = tmp("free.csv"), cal = tmp("cal.json"), log = tmp("cal.log");
  ASSERT_EQ(runCli("simulate mag-free-rotation -o " + raw.string()).code, 0);
  const int port = 19000 + static_cast<int>(::getpid() % 1000);
  Proc c(std::string(kCli) + " replay " + raw.string() + " --to - 2>/dev/null | " + kCli +
             " calibrate mag --live - --field-uT 50 --min-coverage 0.95 --serve " +
             std::to_string(port) + " -o " + cal.string(),
         log);
  waitForText(log, "live page at");
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  const fs::path dom = tmp("cal.html");
  const std::string url = "http://127.0.0.1:" + std::to_string(port) + "/";
  ASSERT_EQ(std::system((browser +
                         " --headless=new --no-sandbox --disable-gpu --window-size=1000,720 "
                         "--timeout=1500 --dump-dom " +
                         url + " > " + dom.string() + " 2>/dev/null")
                            .c_str()),
            0);
  c.signal(SIGINT);
  c.wait(10);
  const std::string html = readText(dom);
  const auto text = [&](const std::string& id) {
    const auto at = html.find("id=\"" + id + "\">");
    if (at == std::string::npos) return std::string("(no #" + id + ")");
    const auto b = at + id.size() + 6;
    return html.substr(b, html.find('<', b) - b);
  };
  const double rate = std::atof(text("rate").c_str());
  const long rows = std::atol(text("rows").c_str()), samples = std::atol(text("samples").c_str());
  EXPECT_GT(samples, 100) << html.substr(0, 3000);
  EXPECT_EQ(rows, samples) << "the bar counts the samples the fit has";
  EXPECT_GT(rate, 50.0) << "replayed at 100 Hz: " << text("rate");
  EXPECT_LT(rate, 150.0) << text("rate");
  EXPECT_EQ(text("coverageNeedText"), "0.95");
  EXPECT_NE(html.find("id=\"coverageNeed\" title=\"the coverage the fit waits for\" "
                      "style=\"left: 95%;\""),
            std::string::npos)
      << html.substr(html.find("coverageNeed"), 200);
}

// 26.6 (in part): the page's server answers 100 event readers at once and still serves /state,
// refuses a page reached under another name (DNS rebinding), sends its security headers, takes
// an IPv6 address, and says when it is reachable from other machines.
TEST(Live, ThePageServesAHundredReadersAndRefusesForeignHosts) {
  if (findTool({"/usr/bin/curl"}).empty()) GTEST_SKIP() << "curl not found: skipped";
  const std::string ex = std::string(AZIMUTH_SOURCE_DIR) + "/examples/synthetic_rotation.csv.gz";
  const int port = 20000 + static_cast<int>(::getpid() % 1000);
  const std::string base = "http://127.0.0.1:" + std::to_string(port);
  const fs::path log = tmp("serve.log");
  Proc s(std::string(kCli) + " replay " + ex + " --to - 2>/dev/null | " + kCli +
             " stream - --serve " + std::to_string(port) + " -o /dev/null",
         log);
  waitForText(log, "live page at");
  const fs::path readers = tmp("readers.log");
  Proc many("for i in $(seq 1 100); do curl -s -N --max-time 4 " + base +
                "/events > /dev/null & done; wait",
            readers);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const Result state =
      runShell("curl -s -o /dev/null -w '%{http_code}' --max-time 3 " + base + "/state");
  EXPECT_EQ(state.out, "200") << "/state with 100 readers on /events: " << state.out;
  const Result foreign = runShell(
      "curl -s -o /dev/null -w '%{http_code}' --max-time 3 -H "
      "'Host: rebound.example:" +
      std::to_string(port) + "' " + base + "/state");
  EXPECT_EQ(foreign.out, "421") << "a page reached under another name";
  const Result named =
      runShell("curl -s -o /dev/null -w '%{http_code}' --max-time 3 http://localhost:" +
               std::to_string(port) + "/state");
  EXPECT_EQ(named.out, "200") << "localhost names the loopback server";
  const Result headers = runShell("curl -s -D - -o /dev/null --max-time 3 " + base + "/");
  for (const char* h : {"Content-Security-Policy: default-src 'none'",
                        "X-Content-Type-Options: nosniff", "X-Frame-Options: DENY"})
    EXPECT_NE(headers.out.find(h), std::string::npos) << h << "\n" << headers.out;
  many.wait(10);
  s.signal(SIGINT);
  s.wait(10);
  // IPv6 loopback, in brackets; a wildcard address is warned about.
  const fs::path log6 = tmp("serve6.log");
  Proc s6(std::string(kCli) + " replay " + ex + " --to - --seconds 3 2>/dev/null | " + kCli +
              " stream - --serve [::1]:" + std::to_string(port + 1) + " -o /dev/null",
          log6);
  waitForText(log6, "live page at");
  if (readText(log6).find("cannot listen") == std::string::npos) {
    const Result v6 =
        runShell("curl -s -o /dev/null -w '%{http_code}' --max-time 3 'http://[::1]:" +
                 std::to_string(port + 1) + "/state'");
    EXPECT_EQ(v6.out, "200") << readText(log6);
    EXPECT_NE(readText(log6).find("http://[::1]:"), std::string::npos) << readText(log6);
  }
  s6.wait(10);
  const Result wild =
      runShell(std::string(kCli) + " replay " + ex + " --to - --seconds 1 2>/dev/null | " + kCli +
               " stream - --serve 0.0.0.0:" + std::to_string(port + 2) + " -o /dev/null");
  EXPECT_NE(wild.out.find("the page is reachable from other machines (every network interface)"),
            std::string::npos)
      << wild.out;
  const Result bare =
      runShell("timeout 10 " + std::string(kCli) + " stream - --serve ::1:8080 < /dev/null");
  EXPECT_NE(bare.out.find("an IPv6 address goes in brackets, [::1]:PORT"), std::string::npos)
      << bare.out;
}

}  // namespace
