// bench-proto: cost and bus use of the protocol. Prints "BENCH proto.<name> <value> <unit>" lines;
// MUITARE_BENCH_ONLY (a name prefix) selects. Deterministic inputs (fixed seed); timings are the median
// of repeated runs on this machine.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "fake_port.hpp"
#include "shared/protocol/isotp.hpp"
#include "shared/protocol/keyframe_codec.hpp"
#include "shared/protocol/messages.hpp"
#include "shared/protocol/path_codec.hpp"
#ifdef MUITARE_HAVE_FRAME_TIMING
#include "shared/bus/mem/frame_timing.hpp"
#endif

using namespace muitare;
using namespace muitare::protocol;

namespace {

std::string g_only;
bool want(const char* name) {
  const std::string full = std::string("proto.") + name;
  return full.compare(0, g_only.size(), g_only) == 0 || g_only.compare(0, full.size(), full) == 0;
}
void report(const char* name, double value, const char* unit) {
  if (want(name)) std::printf("BENCH proto.%s %.6g %s\n", name, value, unit);
}

template <typename F>
double median_us(int reps, F&& f) {
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const auto a = std::chrono::steady_clock::now();
    f();
    const auto b = std::chrono::steady_clock::now();
    t.push_back(std::chrono::duration<double, std::micro>(b - a).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

constexpr size_t kKeyframePoints = 2000;

std::vector<Vec3f> lidar_like_points(size_t n) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> az(0, 6.2831853f), el(-0.26f, 0.26f), r(0.5f, 60.0f);
  std::vector<Vec3f> p(n);
  for (auto& v : p) {
    const float a = az(rng), e = el(rng), d = r(rng);
    v = {d * std::cos(e) * std::cos(a), d * std::cos(e) * std::sin(a), d * std::sin(e)};
  }
  return p;
}

KeyframeChunkHeader header(uint16_t index, uint16_t count) {
  KeyframeChunkHeader h;
  h.agent = 1;
  h.session = 1;
  h.keyframe_id = 7;
  h.chunk_index = index;
  h.chunk_count = count;
  h.T_A_S.t = {1, 2, 0.3f};
  return h;
}

// Encodes a keyframe as its chunks, one buffer each.
std::vector<std::vector<uint8_t>> encode_keyframe(const std::vector<Vec3f>& pts) {
  const uint16_t count = keyframe_chunks_for(pts.size());
  std::vector<std::vector<uint8_t>> chunks(count, std::vector<uint8_t>(kMaxKeyframeChunkBytes));
  for (uint16_t c = 0; c < count; ++c) {
    const size_t first = c * kMaxPointsPerChunk;
    const size_t n = std::min(kMaxPointsPerChunk, pts.size() - first);
    auto r = encode_keyframe_chunk(header(c, count), pts.data() + first, n, chunks[c].data(), chunks[c].size());
    if (!r.ok()) std::abort();
    chunks[c].resize(*r);
  }
  return chunks;
}

// Moves every chunk from an agent endpoint to a server endpoint over a lossless fake bus and returns
// all frames that crossed it (data and flow control).
std::vector<can::Frame> transfer(const std::vector<std::vector<uint8_t>>& chunks, uint8_t tx_dl) {
  isotp::Config c;
  c.tx_dl = tx_dl;
  isotp::Endpoint<1, 4096> agent(1, c);
  isotp::Endpoint<1, 4096> server(kServerNode, c);
  test::FakePort port;
  std::vector<can::Frame> all;
  TimeUs now = 0;
  for (const auto& chunk : chunks) {
    if (agent.send(kServerNode, chunk.data(), chunk.size(), now) != Status::kOk) std::abort();
    for (int guard = 0; guard < 100000; ++guard) {
      agent.step(now, port);
      server.step(now, port);
      for (const can::Frame& f : port.take()) {
        all.push_back(f);
        agent.on_frame(f, now);
        server.on_frame(f, now);
      }
      isotp::RxMessage m;
      if (server.next_message(m)) {
        server.release(m.peer);
        break;
      }
      now += 10;
    }
  }
  return all;
}

}  // namespace

int main() {
  if (const char* only = std::getenv("MUITARE_BENCH_ONLY")) g_only = only;
  const auto pts = lidar_like_points(kKeyframePoints);

  if (want("keyframe.encode_us")) {
    const double us = median_us(101, [&] { auto c = encode_keyframe(pts); asm volatile("" ::"r"(c.data())); });
    report("keyframe.encode_us", us, "us");
  }
  if (want("keyframe.decode_us")) {
    const auto chunks = encode_keyframe(pts);
    std::vector<Vec3f> out(kKeyframePoints);
    const double us = median_us(101, [&] {
      size_t at = 0;
      for (const auto& ch : chunks) {
        KeyframeChunkView v;
        if (decode_keyframe_chunk(ch.data(), ch.size(), v) != Status::kOk) std::abort();
        at += v.copy_points(out.data() + at, out.size() - at);
      }
      asm volatile("" ::"r"(out.data()));
    });
    report("keyframe.decode_us", us, "us");
  }
  if (want("keyframe.")) {
    const auto chunks = encode_keyframe(pts);
    size_t bytes = 0;
    for (const auto& c : chunks) bytes += c.size();
    report("keyframe.points", kKeyframePoints, "points");
    report("keyframe.chunks", static_cast<double>(chunks.size()), "chunks");
    report("keyframe.bytes", static_cast<double>(bytes), "B");
    report("keyframe.bytes_per_point", static_cast<double>(bytes) / kKeyframePoints, "B");
    for (uint8_t dl : {uint8_t{64}, uint8_t{8}}) {
      const auto frames = transfer(chunks, dl);
      const char* kind = dl == 64 ? "fd" : "classic";
      report((std::string("keyframe.frames_") + kind).c_str(), static_cast<double>(frames.size()), "frames");
#ifdef MUITARE_HAVE_FRAME_TIMING
      bus::BitRates rates;  // 1 Mbit/s nominal, 5 Mbit/s data
      uint64_t ns = 0;
      for (const auto& f : frames) ns += bus::frame_duration_ns(f, rates, bus::StuffingModel::kExact);
      const double ms = static_cast<double>(ns) / 1e6;
      report((std::string("keyframe.bus_ms_") + kind).c_str(), ms, "ms");
      report((std::string("keyframe.max_per_s_") + kind).c_str(), 1000.0 / ms, "keyframes/s");
      report((std::string("keyframe.goodput_kBps_") + kind).c_str(), static_cast<double>(bytes) / ms, "kB/s");
#endif
    }
  }
  if (want("isotp.cpu_MBps")) {
    // Endpoint CPU cost alone: 3 KB messages through two endpoints, no bus time.
    const auto chunks = encode_keyframe(lidar_like_points(kMaxPointsPerChunk));
    std::vector<std::vector<uint8_t>> many(50, chunks[0]);
    const double us = median_us(11, [&] { auto f = transfer(many, 64); asm volatile("" ::"r"(f.data())); });
    report("isotp.cpu_MBps", 50.0 * static_cast<double>(chunks[0].size()) / us, "MB/s");
  }
  if (want("path.")) {
    static Path p;
    p.agent = 1;
    p.session = 1;
    p.waypoint_count = kMaxWaypoints;
    for (size_t i = 0; i < kMaxWaypoints; ++i) p.waypoints[i] = {float(i), float(i) / 2, 0, 500};
    std::vector<uint8_t> buf(kMaxPathBytes);
    const double enc = median_us(1001, [&] { if (!encode_path(p, buf.data(), buf.size()).ok()) std::abort(); });
    static Path d;
    const double dec = median_us(1001, [&] { if (decode_path(buf.data(), buf.size(), d) != Status::kOk) std::abort(); });
    report("path.bytes", static_cast<double>(kMaxPathBytes), "B");
    report("path.encode_us", enc, "us");
    report("path.decode_us", dec, "us");
    report("path.frames_fd", static_cast<double>(isotp::frames_for(kMaxPathBytes, 64)), "frames");
  }
  if (want("messages.encode_decode_ns")) {
    const int n = 100000;
    const double us = median_us(11, [&] {
      for (int i = 0; i < n; ++i) {
        OdometryPose o{float(i) * 1e-3f, 2, 0, 1, static_cast<uint32_t>(i)};
        OdometryPose d;
        if (decode(encode(o, 1, 0), d) != Status::kOk) std::abort();
        asm volatile("" ::"r"(&d));
      }
    });
    report("messages.encode_decode_ns", us * 1000.0 / n, "ns");
  }
  return 0;
}
