// The z layers of the subspace cells, aligned to the floors of a multi-level world.
// A fixed 5 m grid of layers cuts through a garage with 3.2 m storeys at random: one layer then holds the
// ground of two floors, and a local planner standing on one of them judges (and exhausts) the other, which
// its lidar cannot see through the slab. Here every floor starts a layer `below_floor_m` under its ground
// (the slab and whatever stands on the floor belong to it); a storey taller than layer_height_m is split
// into equal sublayers no taller than that, and below the lowest / above the highest floor the layers are
// layer_height_m tall. With no floor known the layers are the plain grid floor(z / layer_height_m).
// Floors only get added (WorldModel decides which ground heights are floors); layer numbers above a new
// floor shift, so the cells' keys must be rebuilt when add_floor() returns true.
#pragma once

#include <cstddef>
#include <vector>

namespace muitare::explore {

class FloorLayers {
 public:
  FloorLayers(double layer_height_m, double below_floor_m, double min_separation_m)
      : layer_height_m_(layer_height_m), below_floor_m_(below_floor_m), min_separation_m_(min_separation_m) {}

  // Adds a floor at ground height z unless one is within min_separation_m; true when the layers changed.
  bool add_floor(double z);
  // Whether a floor within min_separation_m of z is known.
  bool has_floor_near(double z) const;
  const std::vector<double>& floors() const { return floors_; }

  // The layer holding height z, and a layer's extent [min, max).
  int layer(double z) const;
  double layer_min(int layer) const;
  double layer_max(int layer) const { return layer_min(layer + 1); }

 private:
  // Sublayers of storey i (between the bases of floors i and i + 1).
  int sublayers(std::size_t i) const;
  double base(std::size_t i) const { return floors_[i] - below_floor_m_; }

  double layer_height_m_;
  double below_floor_m_;
  double min_separation_m_;
  std::vector<double> floors_;       // sorted
  std::vector<int> first_layer_;     // layer number of each floor's base (first_layer_[0] == 0)
};

}  // namespace muitare::explore
