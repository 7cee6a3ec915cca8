#include "server/explore/world/floor_layers.hpp"

#include <algorithm>
#include <cmath>

namespace muitare::explore {

bool FloorLayers::has_floor_near(double z) const {
  for (double f : floors_)
    if (std::abs(f - z) < min_separation_m_) return true;
  return false;
}

bool FloorLayers::add_floor(double z) {
  if (!std::isfinite(z) || has_floor_near(z)) return false;
  floors_.insert(std::lower_bound(floors_.begin(), floors_.end(), z), z);
  first_layer_.assign(floors_.size(), 0);
  for (size_t i = 1; i < floors_.size(); ++i) first_layer_[i] = first_layer_[i - 1] + sublayers(i - 1);
  return true;
}

int FloorLayers::sublayers(size_t i) const {
  const double span = base(i + 1) - base(i);
  return std::max(1, static_cast<int>(std::ceil(span / layer_height_m_ - 1e-6)));
}

int FloorLayers::layer(double z) const {
  if (floors_.empty()) return static_cast<int>(std::floor(z / layer_height_m_));
  if (z < base(0)) return static_cast<int>(std::floor((z - base(0)) / layer_height_m_));
  size_t i = 0;
  while (i + 1 < floors_.size() && base(i + 1) <= z) ++i;
  if (i + 1 == floors_.size()) return first_layer_[i] + static_cast<int>(std::floor((z - base(i)) / layer_height_m_));
  const int n = sublayers(i);
  const double h = (base(i + 1) - base(i)) / n;
  return first_layer_[i] + std::min(n - 1, static_cast<int>(std::floor((z - base(i)) / h)));
}

double FloorLayers::layer_min(int layer) const {
  if (floors_.empty()) return layer * layer_height_m_;
  if (layer < 0) return base(0) + layer * layer_height_m_;
  size_t i = 0;
  while (i + 1 < floors_.size() && first_layer_[i + 1] <= layer) ++i;
  if (i + 1 == floors_.size()) return base(i) + (layer - first_layer_[i]) * layer_height_m_;
  const double h = (base(i + 1) - base(i)) / sublayers(i);
  return base(i) + (layer - first_layer_[i]) * h;
}

}  // namespace muitare::explore
