// bench-fw: host figures of the firmware core, then the Cortex-M4 figures from firmware/mcu/run
// (sizes and instruction counts under QEMU). Prints "BENCH fw.<name> <value> <unit>"; the env var
// MUITARE_BENCH_ONLY (a name prefix) skips what is not asked for.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

#include "firmware/core/follow/path_follower.hpp"
#include "firmware/core/keyframe/keyframe_record.hpp"
#include "firmware/core/scan/voxel_downsampler.hpp"
#include "shared/protocol/keyframe_codec.hpp"

namespace {

using namespace muitare;
using namespace muitare::firmware;
using Clock = std::chrono::steady_clock;

std::string g_only;
bool wanted(const std::string& name) {
  return name.rfind(g_only, 0) == 0 || g_only.rfind(name, 0) == 0;
}

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// A VLP-16-like scan of a 40 x 30 m hall with pillars: 16 rings x 1800 azimuths = 28,800 points.
std::vector<LidarPoint> hall_scan(uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  std::vector<LidarPoint> pts;
  for (int ring = 0; ring < 16; ++ring) {
    const float elev = (-15.0f + 2.0f * static_cast<float>(ring)) * static_cast<float>(M_PI) / 180.0f;
    for (int a = 0; a < 1800; ++a) {
      const float az = static_cast<float>(a) * 0.2f * static_cast<float>(M_PI) / 180.0f;
      const float c = std::cos(az), s = std::sin(az);
      float d = std::fmin(c > 0 ? 25.0f / c : (c < 0 ? -15.0f / c : 1e9f), s > 0 ? 14.0f / s : (s < 0 ? -16.0f / s : 1e9f));
      if (a % 90 < 4) d = std::fmin(d, 6.0f + static_cast<float>(a % 7));  // pillars
      float z = d * std::tan(elev);
      if (z < -0.8f) {
        d = -0.8f / std::tan(elev);
        z = -0.8f;
      }
      if (z > 6.0f) {
        d = 6.0f / std::tan(elev);
        z = 6.0f;
      }
      LidarPoint p;
      p.x = d * std::cos(elev) * c + noise(rng);
      p.y = d * std::cos(elev) * s + noise(rng);
      p.z = z + noise(rng);
      p.ring = static_cast<uint8_t>(ring);
      pts.push_back(p);
    }
  }
  return pts;
}

void bench_downsample() {
  if (!wanted("fw.downsample")) return;
  static VoxelDownsampler ds;
  ScanFilterConfig cfg;
  cfg.max_range_m = 60.0f;
  if (ds.configure(cfg) != Status::kOk) return;
  const auto scan = hall_scan(1);
  ScanCounters c;
  const int reps = 60;
  size_t voxels = 0;
  const auto t0 = Clock::now();
  for (int r = 0; r < reps; ++r) {
    ds.begin_scan();
    for (size_t i = 0; i < scan.size(); i += config::kMaxChunkPoints)
      ds.add(scan.data() + i, std::min(config::kMaxChunkPoints, scan.size() - i), c);
    voxels += ds.voxel_count();
  }
  const double s = seconds_since(t0);
  std::printf("BENCH fw.downsample %.2f ns/point\n", s * 1e9 / (static_cast<double>(reps) * static_cast<double>(scan.size())));
  std::printf("BENCH fw.downsample_scan %.1f us\n", s * 1e6 / reps);
  std::printf("BENCH fw.downsample_voxels %zu points\n", voxels / reps);
  std::printf("BENCH fw.downsample_coarsenings %.1f per_scan\n", static_cast<double>(c.coarsenings) / reps);
}

void bench_keyframe_encode() {
  if (!wanted("fw.keyframe_encode")) return;
  // A full keyframe: 1024 quantized points in 7 chunks of 160, as the link sends them.
  static KeyframeRecord kf;
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-30.0f, 30.0f);
  std::vector<Vec3f> pts(config::kMaxKeyframePoints);
  for (auto& p : pts) p = Vec3f{u(rng), u(rng), u(rng) * 0.1f};
  std::vector<uint8_t> out(protocol::keyframe_chunk_bytes(config::kPointsPerChunk));
  std::vector<Vec3f> chunk(config::kPointsPerChunk);
  const int reps = 2000;
  size_t bytes = 0;
  const auto t0 = Clock::now();
  for (int r = 0; r < reps; ++r) {
    quantize(pts.data(), pts.size(), kf.points);
    kf.count = static_cast<uint16_t>(pts.size());
    for (uint16_t ci = 0; ci < kf.chunk_count(); ++ci) {
      const size_t first = ci * config::kPointsPerChunk;
      const size_t n = std::min(config::kPointsPerChunk, kf.count - first);
      for (size_t i = 0; i < n; ++i) {
        const QuantizedPoint& q = kf.points[first + i];
        chunk[i] = Vec3f{dequantize_axis(q.x), dequantize_axis(q.y), dequantize_axis(q.z)};
      }
      protocol::KeyframeChunkHeader h;
      h.agent = 1;
      h.session = 1;
      h.chunk_index = ci;
      h.chunk_count = kf.chunk_count();
      const auto res = protocol::encode_keyframe_chunk(h, chunk.data(), n, out.data(), out.size());
      if (res.ok()) bytes += *res;
    }
  }
  const double s = seconds_since(t0);
  std::printf("BENCH fw.keyframe_encode %.1f us/keyframe\n", s * 1e6 / reps);
  std::printf("BENCH fw.keyframe_encode_point %.2f ns/point\n", s * 1e9 / (reps * static_cast<double>(pts.size())));
  std::printf("BENCH fw.keyframe_bytes %zu B\n", bytes / reps);
}

void bench_control() {
  if (!wanted("fw.control_step")) return;
  PathFollower f;
  FollowerConfig c;
  c.max_speed_mps = 3.0f;
  if (f.configure(c) != Status::kOk) return;
  PathCommand p;
  p.seq = 1;
  p.count = config::kMaxPathWaypoints;
  for (uint16_t i = 0; i < p.count; ++i)
    p.waypoints[i] = Waypoint{static_cast<float>(i), 3.0f * std::sin(0.3f * static_cast<float>(i)), 0};
  if (f.offer(p) != Status::kOk) return;
  Pose2f pose{0, 0, 0};
  const int steps = 200000;
  float sink = 0;
  const auto t0 = Clock::now();
  for (int i = 0; i < steps; ++i) {
    const VelocityCommand v = f.step(pose, 0.02f);
    sink += v.forward_mps;
    pose.x = 0.0005f * static_cast<float>(i % 100000);  // stays on the path, no completion
  }
  const double s = seconds_since(t0);
  std::printf("BENCH fw.control_step %.1f ns\n", s * 1e9 / steps + (sink < -1 ? 1 : 0));
}

void bench_mcu(const char* argv0) {
  if (!wanted("fw.mcu")) return;
  char exe[4096];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  std::string build = n > 0 ? std::string(exe, static_cast<size_t>(n)) : std::string(argv0);
  build = build.substr(0, build.rfind('/'));  // .../bin
  build = build.substr(0, build.rfind('/'));  // the build dir
  const std::string cmd = std::string(MUITARE_SOURCE_DIR) + "/firmware/mcu/run " + build + "/firmware-mcu";
  const int rc = std::system(cmd.c_str());  // prints its BENCH lines itself
  if (rc != 0) std::fprintf(stderr, "bench-fw: firmware/mcu/run failed (status %d): no MCU figures\n", rc);
}

}  // namespace

int main(int, char** argv) {
  const char* only = std::getenv("MUITARE_BENCH_ONLY");
  g_only = only != nullptr ? only : "";
  bench_downsample();
  bench_keyframe_encode();
  bench_control();
  std::fflush(stdout);
  bench_mcu(argv[0]);
  return 0;
}
