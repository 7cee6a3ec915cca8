#include "server/merge/scan_context.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace muitare::server::merge {

ScanContext make_scan_context(const std::vector<Eigen::Vector3f>& points_S, const ScanContextConfig& config) {
  ScanContext sc;
  if (config.rings <= 0 || config.sectors <= 0 || !(config.max_range_m > 0)) return sc;
  sc.rings = config.rings;
  sc.sectors = config.sectors;
  sc.cells.assign(static_cast<size_t>(sc.rings * sc.sectors), 0.0f);
  const double ring_width = config.max_range_m / sc.rings;
  const double sector_width = 2.0 * std::numbers::pi / sc.sectors;
  for (const auto& p : points_S) {
    if (!p.allFinite()) continue;
    const double range = std::hypot(static_cast<double>(p.x()), static_cast<double>(p.y()));
    if (range >= config.max_range_m || range < 1e-3) continue;
    double azimuth = std::atan2(static_cast<double>(p.y()), static_cast<double>(p.x()));
    if (azimuth < 0) azimuth += 2.0 * std::numbers::pi;
    const int r = std::min(sc.rings - 1, static_cast<int>(range / ring_width));
    const int s = std::min(sc.sectors - 1, static_cast<int>(azimuth / sector_width));
    const float h = std::max(0.0f, p.z() + static_cast<float>(config.height_offset_m));
    float& cell = sc.cells[static_cast<size_t>(r * sc.sectors + s)];
    cell = std::max(cell, h);
  }
  sc.ring_key.assign(static_cast<size_t>(sc.rings), 0.0f);
  for (int r = 0; r < sc.rings; ++r) {
    double sum = 0;
    for (int s = 0; s < sc.sectors; ++s) sum += sc.cells[static_cast<size_t>(r * sc.sectors + s)];
    sc.ring_key[static_cast<size_t>(r)] = static_cast<float>(sum / sc.sectors);
  }
  return sc;
}

ScanContextMatch compare(const ScanContext& query, const ScanContext& candidate, int prior_shift, int search_window) {
  ScanContextMatch best;
  if (query.empty() || candidate.empty() || query.rings != candidate.rings || query.sectors != candidate.sectors) {
    return best;
  }
  const int R = query.rings, S = query.sectors;
  // Column norms once, then one dot product per (column, shift).
  std::vector<double> qn(static_cast<size_t>(S), 0.0), cn(static_cast<size_t>(S), 0.0);
  for (int s = 0; s < S; ++s) {
    for (int r = 0; r < R; ++r) {
      const double a = query.cells[static_cast<size_t>(r * S + s)];
      const double b = candidate.cells[static_cast<size_t>(r * S + s)];
      qn[static_cast<size_t>(s)] += a * a;
      cn[static_cast<size_t>(s)] += b * b;
    }
  }
  for (auto& v : qn) v = std::sqrt(v);
  for (auto& v : cn) v = std::sqrt(v);
  const bool full = search_window < 0 || 2 * search_window + 1 >= S;
  const int first = full ? 0 : prior_shift - search_window;
  const int last = full ? S - 1 : prior_shift + search_window;
  best.distance = 2.0;
  for (int k = first; k <= last; ++k) {
    const int shift = ((k % S) + S) % S;
    double sim = 0;
    int used = 0;
    for (int s = 0; s < S; ++s) {
      const int c = (s + shift) % S;
      const double na = qn[static_cast<size_t>(s)], nb = cn[static_cast<size_t>(c)];
      if (na <= 0 || nb <= 0) continue;
      double dot = 0;
      for (int r = 0; r < R; ++r) {
        dot += static_cast<double>(query.cells[static_cast<size_t>(r * S + s)]) *
               candidate.cells[static_cast<size_t>(r * S + c)];
      }
      sim += dot / (na * nb);
      ++used;
    }
    const double d = used > 0 ? 1.0 - sim / used : 1.0;
    if (d < best.distance) {
      best.distance = d;
      best.shift = shift;
    }
  }
  best.distance = std::clamp(best.distance, 0.0, 1.0);
  double yaw = best.shift * 2.0 * std::numbers::pi / S;
  if (yaw > std::numbers::pi) yaw -= 2.0 * std::numbers::pi;
  best.yaw_rad = yaw;
  return best;
}

}  // namespace muitare::server::merge
