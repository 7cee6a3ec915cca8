// A sparse, unbounded 2-D grid of T: square tiles of 16 x 16 cells allocated on first use, found through a
// FlatKeyMap of tile keys. Neighbouring cells share a tile (one probe, then an array index), no node is
// allocated per cell, and memory follows the observed area, not its bounding box (a keyframe placed far
// off by a wrong merge costs a few tiles, not a grid up to it). Cells exist once get() touched them.
// Element addresses are stable (tiles never move). Iteration: tiles in creation order, cells row by row;
// deterministic for a given sequence of get() calls.
#pragma once

#include <array>
#include <bitset>
#include <memory>
#include <vector>

#include "server/explore/world/flat_key_map.hpp"
#include "server/explore/world/voxel_key.hpp"

namespace muitare::explore {

template <class T>
class TiledGrid {
 public:
  static constexpr int kTileBits = 4;
  static constexpr int kTileSize = 1 << kTileBits;
  static constexpr int kTileCells = kTileSize * kTileSize;

  // The cell, or nullptr when it was never touched. Indices must be within the key range (voxel_key.hpp).
  const T* find(int ix, int iy) const {
    const uint32_t* t = tile_index_.find(tile_key(ix, iy));
    if (t == nullptr) return nullptr;
    const Tile& tile = *tiles_[*t];
    const int i = local(ix, iy);
    return tile.present[i] ? &tile.cells[i] : nullptr;
  }
  T* find(int ix, int iy) { return const_cast<T*>(static_cast<const TiledGrid&>(*this).find(ix, iy)); }

  // The cell, created (value-initialized) if it was never touched.
  T& get(int ix, int iy) {
    auto [t, inserted] = tile_index_.try_emplace(tile_key(ix, iy), static_cast<uint32_t>(tiles_.size()));
    if (inserted) {
      tiles_.push_back(std::make_unique<Tile>());
      tiles_.back()->x0 = (ix >> kTileBits) * kTileSize;
      tiles_.back()->y0 = (iy >> kTileBits) * kTileSize;
    }
    Tile& tile = *tiles_[*t];
    const int i = local(ix, iy);
    if (!tile.present[i]) {
      tile.present[i] = true;
      ++size_;
    }
    return tile.cells[i];
  }

  size_t size() const { return size_; }  // touched cells

  // f(ix, iy, cell) for every touched cell.
  template <class F>
  void for_each(F&& f) const {
    for (const auto& tile : tiles_) {
      for (int i = 0; i < kTileCells; ++i) {
        if (tile->present[i]) f(tile->x0 + (i & (kTileSize - 1)), tile->y0 + (i >> kTileBits), tile->cells[i]);
      }
    }
  }
  template <class F>
  void for_each(F&& f) {
    for (auto& tile : tiles_) {
      for (int i = 0; i < kTileCells; ++i) {
        if (tile->present[i]) f(tile->x0 + (i & (kTileSize - 1)), tile->y0 + (i >> kTileBits), tile->cells[i]);
      }
    }
  }

 private:
  struct Tile {
    std::array<T, kTileCells> cells{};
    std::bitset<kTileCells> present;
    int x0 = 0, y0 = 0;
  };
  static uint64_t tile_key(int ix, int iy) { return pack_key({ix >> kTileBits, iy >> kTileBits, 0}); }
  static int local(int ix, int iy) { return (ix & (kTileSize - 1)) | ((iy & (kTileSize - 1)) << kTileBits); }

  FlatKeyMap tile_index_;
  std::vector<std::unique_ptr<Tile>> tiles_;
  size_t size_ = 0;
};

}  // namespace muitare::explore
