// bench-vlp16: host figures of the VLP-16 path the agent runs per packet (decode, and decode + points
// + scan assembly) and the simulator's encoder. Lines "BENCH vlp16.<name> <value> <unit>";
// MUITARE_BENCH_ONLY (a name prefix) skips what is not asked for.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "shared/sensor/vlp16.hpp"
#include "shared/sensor/vlp16_scan_assembler.hpp"

using namespace muitare;
using namespace muitare::sensor;

namespace {

std::string g_only;
bool wanted(const char* name) {
  const std::string full = std::string("vlp16.") + name;
  return g_only.empty() || full.rfind(g_only, 0) == 0 || g_only.rfind(full, 0) == 0;
}

// A stream of packets of a real VLP-16 at 10 Hz (0.2 deg a firing), every channel returning.
std::vector<std::vector<uint8_t>> make_stream(size_t n) {
  std::vector<std::vector<uint8_t>> out;
  for (size_t i = 0; i < n; ++i) {
    vlp16::Packet p;
    p.timestamp_us = static_cast<uint32_t>(1000 + i * 1327);
    for (size_t k = 0; k < vlp16::kBlocks; ++k) {
      p.blocks[k].azimuth_cdeg = static_cast<uint16_t>((i * 12 + k) * 40 % 36000);
      for (size_t f = 0; f < 2; ++f)
        for (size_t l = 0; l < vlp16::kLasers; ++l) p.blocks[k].distance[f][l] = static_cast<uint16_t>(2000 + (k * 37 + l * 101) % 20000);
    }
    std::vector<uint8_t> b(vlp16::kPacketBytes);
    vlp16::encode(p, b.data(), b.size());
    out.push_back(b);
  }
  return out;
}

using Clock = std::chrono::steady_clock;
double ns_since(Clock::time_point t0) { return std::chrono::duration<double, std::nano>(Clock::now() - t0).count(); }

// Median over `reps` repetitions of the per-packet time of `body` run over the whole stream.
template <typename F>
double median_ns_per_packet(size_t packets, int reps, F body) {
  std::vector<double> v;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = Clock::now();
    body();
    v.push_back(ns_since(t0) / static_cast<double>(packets));
  }
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main() {
  const char* only = std::getenv("MUITARE_BENCH_ONLY");
  g_only = only != nullptr ? only : "";
  const size_t n = 7540;  // 10 s of a VLP-16 (754 packets/s)
  const auto stream = make_stream(n);
  volatile size_t sink = 0;

  if (wanted("decode_per_packet")) {
    static vlp16::Packet p;
    const double ns = median_ns_per_packet(n, 7, [&] {
      for (const auto& b : stream) sink = sink + (vlp16::decode(b.data(), b.size(), p) == Status::kOk);
    });
    std::printf("BENCH vlp16.decode_per_packet %.0f ns\n", ns);
  }
  if (wanted("assemble_per_packet") || wanted("points_per_s")) {
    size_t points = 0;
    const double ns = median_ns_per_packet(n, 7, [&] {
      auto a = std::make_unique<Vlp16ScanAssembler>();  // fresh: the stream's timestamps start again
      points = 0;
      for (size_t i = 0; i < n; ++i) {
        a->add(stream[i].data(), stream[i].size(), i);
        PointChunk c;
        while (a->take(c, false)) points += c.count;
      }
    });
    if (points < n * 380) std::fprintf(stderr, "bench-vlp16: only %zu points assembled\n", points);
    sink = sink + points;
    if (wanted("assemble_per_packet")) std::printf("BENCH vlp16.assemble_per_packet %.0f ns\n", ns);
    // Decoded points a core can take per second (a VLP-16 makes about 290 000 in single return mode).
    if (wanted("points_per_s")) std::printf("BENCH vlp16.points_per_s %.3g points/s\n", 384.0 / ns * 1e9);
  }
  if (wanted("encode_per_packet")) {
    static vlp16::Packet p;
    vlp16::decode(stream[0].data(), stream[0].size(), p);
    static uint8_t out[vlp16::kPacketBytes];
    const double ns = median_ns_per_packet(n, 7, [&] {
      for (size_t i = 0; i < n; ++i) {
        p.timestamp_us = static_cast<uint32_t>(i);
        sink = sink + (vlp16::encode(p, out, sizeof out) == Status::kOk);
      }
    });
    std::printf("BENCH vlp16.encode_per_packet %.0f ns\n", ns);
  }
  return sink == 0 ? 1 : 0;
}
