// Top-view pictures: geometry to pixels, free-space tint, paths, markers, a readable PNG file.
#include "sim/picture/top_view.hpp"
#include "sim/world/world_factory.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace muitare::sim {
namespace {

TEST(TopView, DrawsPathsMarkersAndWritesPng) {
  const World w = make_world("rooms", 1, 1.0);
  const RayCaster rc(w.mesh);
  const FreeSpaceGraph fs(w, rc);
  TopViewImage img(w, rc, 0.1);
  EXPECT_EQ(img.width(), 300);
  EXPECT_EQ(img.height(), 200);
  const Eigen::Vector2d px = img.to_pixel({5, 5});
  EXPECT_NEAR(px.x(), 50, 1e-9);
  EXPECT_NEAR(px.y(), 150, 1e-9);  // row 0 is north
  const Rgb before = img.pixel(50, 150);
  img.draw_free_space(fs);
  const Rgb tinted = img.pixel(50, 150);
  EXPECT_GT(tinted.g, tinted.r);  // free ground is tinted green
  EXPECT_FALSE(before.r == tinted.r && before.g == tinted.g && before.b == tinted.b);
  img.draw_path({{2, 2}, {8, 2}}, robot_colour(0), 3);
  const Rgb on = img.pixel(static_cast<int>(img.to_pixel({5, 2}).x()), static_cast<int>(img.to_pixel({5, 2}).y()));
  EXPECT_EQ(on.r, robot_colour(0).r);
  EXPECT_EQ(on.g, robot_colour(0).g);
  img.draw_marker({-100, -100}, robot_colour(1), MarkerShape::kCross, 6);  // off the picture: ignored
  img.draw_marker({20, 15}, robot_colour(1), MarkerShape::kSquare, 6);
  const auto path = (std::filesystem::temp_directory_path() / "muitare_sim_top_view.png").string();
  img.write_png(path);
  std::ifstream f(path, std::ios::binary);
  char sig[8] = {};
  f.read(sig, 8);
  EXPECT_EQ(std::string(sig + 1, 3), "PNG");
  EXPECT_GT(std::filesystem::file_size(path), 1000u);
  EXPECT_THROW(img.write_png("/nonexistent-dir/x.png"), std::runtime_error);
}

}  // namespace
}  // namespace muitare::sim
