// A tiny world for the safety layer's closed-loop tests: axis-aligned boxes on flat ground (z = 0 is the
// floor), robots as unicycles with the simulator's 0.9 x 0.6 x 0.35 m chassis (base origin 0.27 m above
// the floor, lidar 0.45 m above the base), and a 16-ring lidar (-15..+15 degrees, 360 columns) ray-cast
// against the boxes, the other robots' chassis and the floor, so it has the real sensor's blind zone
// (a teammate closer than about 1 m is under the lowest beam). Contacts: a robot's move that would make
// two chassis overlap is not made (it stalls, as ODE's contact would hold it), and counted.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "shared/core/geometry.hpp"

namespace muitare::firmware::testing {

struct Box {
  float x0, y0, z0, x1, y1, z1;  // world frame, metres
};

struct WorldRobot {
  float x = 0, y = 0, yaw = 0;  // world frame
  float v = 0, w = 0;           // last command
  // Chassis as seen by others' lidars: 0.9 x 0.6, from 0.095 m to 0.445 m above the floor.
  static constexpr float kHalfLength = 0.45f, kHalfWidth = 0.30f, kBottom = 0.095f, kTop = 0.445f;
  static constexpr float kBaseHeight = 0.27f, kSensorAboveBase = 0.45f;
};

class BoxWorld {
 public:
  std::vector<Box> boxes;
  std::vector<WorldRobot> robots;
  int contacts = 0;          // onsets of chassis overlap refused
  int contact_steps = 0;     // steps any robot was held by another
  std::vector<bool> touching;

  // Ray-box (slab) intersection of the ray o + t d, t in (tmin, tmax]; the nearest t or -1.
  static float hit_box(const float o[3], const float d[3], const Box& b, float tmax) {
    float t0 = 0.0f, t1 = tmax;
    const float lo[3] = {b.x0, b.y0, b.z0}, hi[3] = {b.x1, b.y1, b.z1};
    for (int k = 0; k < 3; ++k) {
      if (std::fabs(d[k]) < 1e-9f) {
        if (o[k] < lo[k] || o[k] > hi[k]) return -1.0f;
        continue;
      }
      float a = (lo[k] - o[k]) / d[k], c = (hi[k] - o[k]) / d[k];
      if (a > c) std::swap(a, c);
      t0 = std::max(t0, a);
      t1 = std::min(t1, c);
      if (t0 > t1) return -1.0f;
    }
    return t0 > 1e-4f ? t0 : -1.0f;
  }

  // A robot's chassis as an oriented box, tested in its own frame (rays transformed into it).
  static float hit_robot(const float o[3], const float d[3], const WorldRobot& r, float tmax) {
    const float c = std::cos(r.yaw), s = std::sin(r.yaw);
    const float ox = o[0] - r.x, oy = o[1] - r.y;
    const float lo[3] = {c * ox + s * oy, -s * ox + c * oy, o[2]};
    const float ld[3] = {c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]};
    const Box b{-WorldRobot::kHalfLength, -WorldRobot::kHalfWidth, WorldRobot::kBottom, WorldRobot::kHalfLength,
                WorldRobot::kHalfWidth, WorldRobot::kTop};
    return hit_box(lo, ld, b, tmax);
  }

  // One revolution of robot i's lidar, points in its sensor frame S (= base frame raised 0.45 m).
  std::vector<LidarPoint> scan(size_t i, float max_range = 30.0f) const {
    std::vector<LidarPoint> out;
    const WorldRobot& r = robots[i];
    const float o[3] = {r.x, r.y, WorldRobot::kBaseHeight + WorldRobot::kSensorAboveBase};
    for (int col = 0; col < 360; ++col) {
      const float az = r.yaw + static_cast<float>(col) * static_cast<float>(M_PI) / 180.0f;
      for (int ring = 0; ring < 16; ++ring) {
        const float el = (-15.0f + 2.0f * static_cast<float>(ring)) * static_cast<float>(M_PI) / 180.0f;
        const float d[3] = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
        float best = max_range;
        bool any = false;
        if (d[2] < 0.0f) {  // the floor
          const float t = -o[2] / d[2];
          if (t < best) best = t, any = true;
        }
        for (const Box& b : boxes) {
          const float t = hit_box(o, d, b, best);
          if (t > 0.0f && t < best) best = t, any = true;
        }
        for (size_t j = 0; j < robots.size(); ++j) {
          if (j == i) continue;
          const float t = hit_robot(o, d, robots[j], best);
          if (t > 0.0f && t < best) best = t, any = true;
        }
        if (!any) continue;
        // Into the sensor frame: rotate the world direction by -yaw.
        const float wx = best * d[0], wy = best * d[1], wz = best * d[2];
        const float c = std::cos(r.yaw), s = std::sin(r.yaw);
        LidarPoint p;
        p.x = c * wx + s * wy;
        p.y = -s * wx + c * wy;
        p.z = wz;
        p.ring = static_cast<uint8_t>(ring);
        p.azimuth_cdeg = static_cast<uint16_t>(col * 100);
        out.push_back(p);
      }
    }
    return out;
  }

  static bool overlap(const WorldRobot& a, const WorldRobot& b) {
    // Separating axis test of two rectangles.
    const WorldRobot* r[2] = {&a, &b};
    for (int k = 0; k < 2; ++k) {
      const float c = std::cos(r[k]->yaw), s = std::sin(r[k]->yaw);
      const float axes[2][2] = {{c, s}, {-s, c}};
      for (const auto& ax : axes) {
        float lo[2], hi[2];
        for (int m = 0; m < 2; ++m) {
          const float cm = std::cos(r[m]->yaw), sm = std::sin(r[m]->yaw);
          const float centre = r[m]->x * ax[0] + r[m]->y * ax[1];
          const float ext = WorldRobot::kHalfLength * std::fabs(cm * ax[0] + sm * ax[1]) +
                            WorldRobot::kHalfWidth * std::fabs(-sm * ax[0] + cm * ax[1]);
          lo[m] = centre - ext;
          hi[m] = centre + ext;
        }
        if (hi[0] < lo[1] || hi[1] < lo[0]) return false;
      }
    }
    return true;
  }

  static bool overlaps_box(const WorldRobot& a, const Box& b) {
    if (b.z1 < WorldRobot::kBottom || b.z0 > WorldRobot::kTop) return false;
    WorldRobot box;
    box.x = 0.5f * (b.x0 + b.x1);
    box.y = 0.5f * (b.y0 + b.y1);
    box.yaw = 0;
    // Compare as rectangles with the box's own extents.
    const float c = std::cos(a.yaw), s = std::sin(a.yaw);
    const float hx = 0.5f * (b.x1 - b.x0), hy = 0.5f * (b.y1 - b.y0);
    const float ax_list[4][2] = {{1, 0}, {0, 1}, {c, s}, {-s, c}};
    for (const auto& ax : ax_list) {
      const float ca = a.x * ax[0] + a.y * ax[1];
      const float ea = WorldRobot::kHalfLength * std::fabs(c * ax[0] + s * ax[1]) + WorldRobot::kHalfWidth * std::fabs(-s * ax[0] + c * ax[1]);
      const float cb = box.x * ax[0] + box.y * ax[1];
      const float eb = hx * std::fabs(ax[0]) + hy * std::fabs(ax[1]);
      if (ca + ea < cb - eb || cb + eb < ca - ea) return false;
    }
    return true;
  }

  // Moves every robot by its command for dt; a move into another chassis or a box is refused.
  void step(float dt) {
    if (touching.size() != robots.size()) touching.assign(robots.size(), false);
    for (size_t i = 0; i < robots.size(); ++i) {
      WorldRobot next = robots[i];
      next.x += next.v * dt * std::cos(next.yaw);
      next.y += next.v * dt * std::sin(next.yaw);
      next.yaw += next.w * dt;
      bool blocked = false;
      for (size_t j = 0; j < robots.size() && !blocked; ++j)
        if (j != i && overlap(next, robots[j])) blocked = true;
      for (const Box& b : boxes)
        if (!blocked && overlaps_box(next, b)) blocked = true;
      if (blocked && !touching[i]) ++contacts;
      if (blocked) ++contact_steps;
      touching[i] = blocked;
      if (!blocked) robots[i] = next;
    }
  }
};

}  // namespace muitare::firmware::testing
