// azimuth stream and azimuth replay: the live path (docs/live.md).
#include <unistd.h>

#include <cstdio>
#include <memory>

#include "azimuth/io/output.hpp"
#include "azimuth/live/replay.hpp"
#include "azimuth/live/source.hpp"
#include "azimuth/live/stream.hpp"
#include "cli_common.hpp"
#include "fuse_args.hpp"

namespace azimuth_cli {

namespace {
struct StreamArgs {
  FuseArgs fuse;
  std::string source, record, serve;
  int baud = 115200;
  bool host_time = false;
  double reconnect_timeout = 0;
};

void printLatency(const char* what, const azimuth::live::LatencyStats& l) {
  std::fprintf(stderr,
               "%s: latency from a line's arrival to its row written, over %ld rows: p50 %.3f ms, "
               "p90 %.3f ms, p99 %.3f ms, max %.3f ms\n",
               what, l.count, l.p50_ms, l.p90_ms, l.p99_ms, l.max_ms);
}

int runStream(const StreamArgs& a, bool output_given) {
  namespace lv = azimuth::live;
  lv::StreamOptions o;
  PreparedFuse pf = prepareFuse(a.fuse, &o.header);
  if (pf.filter->offline())
    throw std::invalid_argument("stream: " + pf.name +
                                " smooths a whole recording, and a live source has no end: "
                                "stream --record FILE, then azimuth fuse --offline FILE");
  o.source = lv::Source::parse(a.source, a.baud);
  o.fuse = pf.opt;
  o.host_time = a.host_time;
  // With host time a device needs no time column (the reader treats a stated rate that way).
  if (a.host_time && !(o.fuse.input.rate_hz > 0)) o.fuse.input.rate_hz = 1.0;
  o.output = a.fuse.output;
  // 286 rows a second flood a terminal: there, without -o, the rows are not printed; a progress
  // line every 2 s and the summary say what happens (-o - prints them anyway).
  if (!output_given && o.output == "-" && ::isatty(STDOUT_FILENO)) {
    o.output = "/dev/null";
    o.progress_s = 2;
    std::fprintf(stderr,
                 "stream: standard output is a terminal: the rows are not printed there (-o FILE "
                 "writes them, -o - prints them here); progress every 2 s\n");
  }
  o.record = a.record;
  o.serve = a.serve;
  o.reconnect_timeout_s = a.reconnect_timeout;
  if (!o.record.empty()) azimuth::io::refuseSameFile({o.record}, o.output);
  lv::installStopHandlers();
  std::fprintf(stderr, "stream: reading %s, filter %s%s (Ctrl-C stops)\n",
               o.source.describe().c_str(), pf.name.c_str(), pf.north.c_str());
  const auto sum = lv::runStream(o, *pf.filter, stderr);
  std::fprintf(stderr,
               "stream: %ld lines, %ld rows fused in %.1f s; %ld malformed; %ld reconnections; "
               "%ld lines lost (by the time stamps, in %ld gaps)\n",
               sum.lines, sum.rows, sum.seconds, sum.malformed, sum.reconnects, sum.lost, sum.gaps);
  for (const auto& m : sum.malformed_examples) std::fprintf(stderr, "  malformed: %s\n", m.c_str());
  if (sum.malformed > static_cast<long>(sum.malformed_examples.size()))
    std::fprintf(stderr, "  (and %ld more malformed lines)\n",
                 sum.malformed - static_cast<long>(sum.malformed_examples.size()));
  printLatency("stream", sum.latency);
  std::fprintf(stderr, "stream: peak memory %.1f MB\n",
               static_cast<double>(sum.peak_rss_kb) / 1024);
  if (sum.unit_mismatch) {
    std::fprintf(stderr, "azimuth: error: %s\n", sum.unit_message.c_str());
    return 1;
  }
  return noOrientationError("stream", sum.lines, sum.rows, sum.not_initialised, sum.malformed);
}

struct ReplayArgs {
  std::string recording, to;
  double speed = 1, seconds = 0, start = 0;
  int baud = 115200;
};

int runReplay(const ReplayArgs& a) {
  namespace lv = azimuth::live;
  lv::ReplayOptions o;
  o.recording = a.recording;
  o.to = lv::Source::parse(a.to, a.baud);
  o.speed = a.speed;
  o.seconds = a.seconds;
  o.start = a.start;
  lv::installStopHandlers();
  const auto sum = lv::runReplay(o, stderr);
  std::fprintf(stderr,
               "replay: %ld lines, %ld sent, %ld dropped (target gone), %ld reconnections\n",
               sum.lines, sum.sent, sum.dropped, sum.reconnects);
  return 0;
}
}  // namespace

Command addStream(CLI::App& app) {
  auto args = std::make_shared<StreamArgs>();
  StreamArgs& sa = *args;
  // ---- stream ----
  auto* streamc = app.add_subcommand(
      "stream", "fuse lines from a device, a TCP connection or stdin as they arrive");
  streamc
      ->add_option("SOURCE", sa.source, "/dev/ttyUSB0 (serial, 8N1), tcp://HOST:PORT, or - (stdin)")
      ->required();
  streamc->add_option("-o,--output", sa.fuse.output, "fused rows, fuse's layout ('-' = stdout)")
      ->capture_default_str();
  addFuseOptions(streamc, sa.fuse);
  streamc->add_option("--baud", sa.baud, "serial baud rate")->capture_default_str();
  streamc->add_flag("--host-time", sa.host_time,
                    "time stamps from this computer's clock on arrival");
  streamc->add_option("--record", sa.record, "save every raw line as it came (flushed at once)");
  streamc->add_option("--serve", sa.serve,
                      "live page at [HOST:]PORT (PORT alone: 127.0.0.1, loopback only)");
  streamc
      ->add_option("--reconnect-timeout", sa.reconnect_timeout,
                   "give up when the device stays away this long [s] (0: wait for ever)")
      ->check(finiteIn(0, 1e6));
  streamc->footer(filterNames() +
                  "\n--columns t_ms,ax,ay,... (no '=') names a headerless device's columns in "
                  "order (canonical names, or others mapped by a second --columns "
                  "t_s=t_ms,acc_x=ax,...); any of , ; tab separates");

  return {streamc, [args, streamc] { return runStream(*args, streamc->count("--output") > 0); }};
}

Command addReplay(CLI::App& app) {
  auto args = std::make_shared<ReplayArgs>();
  ReplayArgs& ra = *args;
  // ---- replay ----
  auto* replayc = app.add_subcommand(
      "replay", "play a recording out in real time to a pseudo-terminal, a serial port or TCP");
  replayc->add_option("RECORDING", ra.recording, "CSV with t_s (gzip accepted)")->required();
  replayc->add_option("--to", ra.to, "a device (pty, serial), tcp://HOST:PORT (listens), or -")
      ->required();
  replayc->add_option("--speed", ra.speed, "1 = real time, 2 = twice as fast, 0 = no waiting")
      ->check(finiteIn(0, 1000))
      ->capture_default_str();
  replayc
      ->add_option("--start", ra.start,
                   "skip the recording's first seconds (BROAD trials rest for their first 30-40 s)")
      ->check(finiteIn(0, 1e6))
      ->capture_default_str();
  replayc->add_option("--seconds", ra.seconds, "play only the first seconds (0: all)")
      ->check(finiteIn(0, 1e7));
  replayc->add_option("--baud", ra.baud, "serial baud rate")->capture_default_str();

  return {replayc, [args] { return runReplay(*args); }};
}

}  // namespace azimuth_cli
