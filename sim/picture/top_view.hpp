// Top-view pictures (PNG) of a world: shaded height of the top surface, optionally the drivable free
// space, robot paths and event markers. The run report reuses it for trajectories.png.
#pragma once

#include "sim/lidar/ray_caster.hpp"
#include "sim/world/free_space.hpp"
#include "sim/world/world.hpp"

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace muitare::sim {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

enum class MarkerShape : uint8_t { kCircle, kCross, kSquare };

// A distinct colour per robot index (cycles after 8).
Rgb robot_colour(int robot);

class TopViewImage {
 public:
  // metres_per_pixel <= 0 picks a scale giving about 1000 pixels on the longer side.
  TopViewImage(const World& world, const RayCaster& caster, double metres_per_pixel = 0);

  int width() const { return width_; }
  int height() const { return height_; }
  double metres_per_pixel() const { return mpp_; }
  // Tints the drivable cells of the largest component (the robots' free space): ground floor green,
  // upper floors in blue-green shades.
  void draw_free_space(const FreeSpaceGraph& free_space);
  void draw_path(const std::vector<Eigen::Vector2d>& xy_W, Rgb colour, int thickness_px = 2);
  void draw_marker(const Eigen::Vector2d& xy_W, Rgb colour, MarkerShape shape, int size_px = 6);
  // Throws std::runtime_error when the file cannot be written.
  void write_png(const std::string& path) const;

  Rgb pixel(int px, int py) const { return pixels_[static_cast<size_t>(py) * width_ + px]; }
  // World xy to pixel (column, row); row 0 is the top (north, max y).
  Eigen::Vector2d to_pixel(const Eigen::Vector2d& xy_W) const;

 private:
  void put(int px, int py, Rgb c);
  double x0_, y1_, mpp_;
  int width_, height_;
  std::vector<Rgb> pixels_;
};

}  // namespace muitare::sim
