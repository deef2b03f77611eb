// Uses the installed host library azimuth::live (and through it run, io, calib and core): a
// source is parsed as the command line parses `azimuth stream SOURCE`.
#include <azimuth/live/source.hpp>
#include <azimuth/live/stream.hpp>
#include <cstdio>

int main() {
  const auto s = azimuth::live::Source::parse("tcp://127.0.0.1:9000");
  std::printf("%s\n", s.describe().c_str());
  azimuth::live::StreamOptions o;
  o.source = s;
  return s.kind == azimuth::live::Source::Kind::kTcp && s.port == 9000 ? 0 : 1;
}
