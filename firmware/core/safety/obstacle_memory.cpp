#include "firmware/core/safety/obstacle_memory.hpp"

#include "firmware/core/fw_math.hpp"

namespace muitare::firmware {
namespace {

// Row-major rotation matrix of a unit quaternion.
void rotation_of(const Quatf& q, float* R) {
  const float xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
  const float xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z, wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
  R[0] = 1.0f - 2.0f * (yy + zz); R[1] = 2.0f * (xy - wz);        R[2] = 2.0f * (xz + wy);
  R[3] = 2.0f * (xy + wz);        R[4] = 1.0f - 2.0f * (xx + zz); R[5] = 2.0f * (yz - wx);
  R[6] = 2.0f * (xz - wy);        R[7] = 2.0f * (yz + wx);        R[8] = 1.0f - 2.0f * (xx + yy);
}

}  // namespace

void ObstacleMemory::configure(const SafetyConfig& cfg, const Pose3f& T_B_S) {
  cfg_ = cfg;
  rotation_of(T_B_S.q, R_B_S_);
  t_B_S_ = T_B_S.t;
  // A voxel in the window is within window_m horizontally and max_height_m + base_height_m vertically of
  // the base, so within this range of the sensor (triangle inequality on the mount offset).
  const float off = fmath::sqrt(t_B_S_.x * t_B_S_.x + t_B_S_.y * t_B_S_.y + t_B_S_.z * t_B_S_.z);
  const float h = cfg.max_height_m + cfg.base_height_m;
  const float r = fmath::sqrt(cfg.window_m * cfg.window_m + h * h) + off;
  prefilter_r2_ = r * r;
  n_ = 0;
}

bool ObstacleMemory::claim_cell(float dx, float dy) {
  const float half = 0.5f * static_cast<float>(kCells) * kCellM;
  if (!(dx > -half && dx < half && dy > -half && dy < half)) return true;  // outside the grid: not deduplicated
  const int ix = static_cast<int>((dx + half) * (1.0f / kCellM)), iy = static_cast<int>((dy + half) * (1.0f / kCellM));
  if (ix < 0 || ix >= kCells || iy < 0 || iy >= kCells) return true;
  const uint32_t bit = static_cast<uint32_t>(iy * kCells + ix);
  uint32_t& w = cells_[bit >> 5];
  const uint32_t m = 1u << (bit & 31u);
  if ((w & m) != 0) return false;
  w |= m;
  return true;
}

void ObstacleMemory::add_scan(const VoxelDownsampler& scan, const Pose3f& T_A_B, TimeUs stamp, SafetyCounters& c) {
  ++c.scans;
  const uint32_t now_ms = static_cast<uint32_t>(stamp / 1000u);
  const float bx = T_A_B.t.x, by = T_A_B.t.y;
  // 1. Keep the remembered points the robot's own body hides from this scan.
  const float blind2 = cfg_.blind_radius_m * cfg_.blind_radius_m;
  const uint32_t hold_ms = static_cast<uint32_t>(cfg_.hold_us / 1000u);
  for (uint32_t& w : cells_) w = 0;
  size_t keep = 0;
  for (size_t i = 0; i < n_; ++i) {
    const float dx = pts_[i].x - bx, dy = pts_[i].y - by;
    if (dx * dx + dy * dy <= blind2 && now_ms - pts_[i].stamp_ms <= hold_ms && claim_cell(dx, dy)) pts_[keep++] = pts_[i];
  }
  n_ = keep;

  // 2. This scan's voxels in the window and the height band. A voxel is an obstacle when it stands
  // high enough for the distance (the slope rule) or when a recent voxel of this scan stands on the same
  // spot at a clearly different height (a vertical face: a teammate's chassis, a box; a ramp or a bump
  // rises only a few centimetres within a voxel's footprint). Voxels come in first-seen order, which
  // follows the scan's columns, so a face's voxels are near each other in the sequence.
  float R_A_B[9];
  rotation_of(T_A_B.q, R_A_B);
  const float win2 = cfg_.window_m * cfg_.window_m;
  const float* R = R_B_S_;
  const size_t nv = scan.voxel_count();
  Candidate recent[kRecent];
  size_t n_recent = 0, next_recent = 0;
  for (size_t i = 0; i < nv; ++i) {
    // Range test on the voxel's sums (no division): |sum| <= r * n.
    const Vec3f s = scan.voxel_sum(i);
    const float n = static_cast<float>(scan.voxel_points(i));
    if (s.x * s.x + s.y * s.y + s.z * s.z > prefilter_r2_ * n * n) continue;
    const float inv = 1.0f / n;
    const float px = s.x * inv, py = s.y * inv, pz = s.z * inv;
    const float xb = R[0] * px + R[1] * py + R[2] * pz + t_B_S_.x;
    const float yb = R[3] * px + R[4] * py + R[5] * pz + t_B_S_.y;
    const float d2 = xb * xb + yb * yb;
    if (d2 > win2) continue;
    const float zb = R[6] * px + R[7] * py + R[8] * pz + t_B_S_.z;
    const float height = zb + cfg_.base_height_m;
    if (height > cfg_.max_height_m || height < cfg_.min_height_m) continue;
    const float d = fmath::sqrt(d2);
    const float floor_h = cfg_.min_height_m + cfg_.ground_slope * fmath::max(0.0f, d - cfg_.front_m);
    Candidate cand{xb, yb, height, height >= floor_h};
    for (size_t k = 0; k < n_recent; ++k) {
      Candidate& o = recent[k];
      if (fmath::abs(o.xb - xb) < kFaceXyM && fmath::abs(o.yb - yb) < kFaceXyM && fmath::abs(o.h - height) >= kFaceDzM) {
        if (!o.taken) {
          o.taken = true;
          insert(o, T_A_B, R_A_B, now_ms, c);
        }
        cand.taken = true;
      }
    }
    if (cand.taken) insert(cand, T_A_B, R_A_B, now_ms, c);
    recent[next_recent] = cand;
    next_recent = (next_recent + 1) % kRecent;
    if (n_recent < kRecent) ++n_recent;
  }
}

void ObstacleMemory::insert(const Candidate& p, const Pose3f& T_A_B, const float* R_A_B, uint32_t now_ms, SafetyCounters& c) {
  // Into A (T_A_B applied to the point in B; only x and y are kept).
  const float zb = p.h - cfg_.base_height_m;
  const float xa = R_A_B[0] * p.xb + R_A_B[1] * p.yb + R_A_B[2] * zb + T_A_B.t.x;
  const float ya = R_A_B[3] * p.xb + R_A_B[4] * p.yb + R_A_B[5] * zb + T_A_B.t.y;
  // One point per 10 cm cell: stacked voxels of a face, and what the blind zone kept, count once.
  if (!claim_cell(xa - T_A_B.t.x, ya - T_A_B.t.y)) return;
  if (n_ == kMaxObstaclePoints) {
    ++c.points_dropped_full;
    return;
  }
  pts_[n_++] = ObstaclePoint{xa, ya, now_ms};
  ++c.obstacle_points;
}

}  // namespace muitare::firmware
