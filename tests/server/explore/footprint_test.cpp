// Robot footprint (robot_radius_m): a wall with a door across a floor, scanned from both sides. A door wide
// enough for the robot's diameter plus the grid's slack is passable and the path keeps the radius from the
// jambs; a gap narrower than the robot is not. The door is placed at several offsets to the 0.5 m grid.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "server/explore/graph/nav_graph.hpp"
#include "synthetic_world.hpp"

namespace muitare::explore {
namespace {

struct DoorResult {
  bool passable = false;
  double min_clearance = 1e9;  // of the path's nodes to the wall
};

DoorResult cross_door(double door_y0, double width, double radius) {
  test::SyntheticWorld world;
  test::Box floor;
  floor.center = Eigen::Vector3d(10, 5, -0.15);
  floor.half = Eigen::Vector3d(11, 6, 0.15);
  world.boxes.push_back(floor);
  auto wall = [](double y0, double y1) {
    test::Box b;
    b.center = Eigen::Vector3d(10.1, (y0 + y1) / 2, 1.25);
    b.half = Eigen::Vector3d(0.1, (y1 - y0) / 2, 1.25);
    return b;
  };
  world.boxes.push_back(wall(-1, door_y0));
  world.boxes.push_back(wall(door_y0 + width, 11));
  ExploreConfig cfg;
  cfg.robot_radius_m = radius;
  WorldModel w(cfg);
  test::Lidar lidar;
  lidar.azimuth_step_deg = 0.5;
  for (double x : {5.0, 8.0, 9.0, 11.2, 12.0, 15.0}) {
    for (double y : {2.0, door_y0 + width / 2, 8.0}) {
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = Eigen::Vector3d(x, y, 0.72);
      w.add_scan(T, world.scan(T, lidar, 12, nullptr));
    }
  }
  w.update();
  const NavGraph nav = build_nav_graph(w);
  const int a = nav.find_node({5, door_y0 + width / 2, 0.72}, 1.0, 0.5, 2), b = nav.find_node({15, door_y0 + width / 2, 0.72}, 1.0, 0.5, 2);
  EXPECT_GE(a, 0);
  EXPECT_GE(b, 0);
  DoorResult r;
  if (a < 0 || b < 0) return r;
  const std::vector<int> path = astar(nav.graph, a, b);
  r.passable = !path.empty();
  for (int v : path) {
    const Eigen::Vector3f p = nav.graph.pos[v];
    for (const auto& [y0, y1] : {std::pair{-1.0, door_y0}, std::pair{door_y0 + width, 11.0}}) {
      const double ex = std::max({10.0 - p.x(), 0.0, p.x() - 10.2}), ey = std::max({y0 - p.y(), 0.0, p.y() - y1});
      r.min_clearance = std::min(r.min_clearance, std::hypot(ex, ey));
    }
  }
  return r;
}

TEST(Footprint, DoorWideEnoughIsPassableAndPathsKeepTheRadius) {
  // 0.9 m for a 0.3 m radius: open wherever the 0.5 m grid keeps a column between the jambs' columns
  // (jamb offsets 0.1-0.5 m into a column; closer to a column edge the grid itself closes it).
  for (double offset : {0.15, 0.3, 0.45}) {
    const DoorResult r = cross_door(4.0 + offset, 0.9, 0.3);
    EXPECT_TRUE(r.passable) << "offset " << offset;
    EXPECT_GE(r.min_clearance, 0.3 - 0.02) << "offset " << offset;  // 2 cm: the lidar's range noise
  }
  // 1.2 m: open at every offset.
  for (double offset : {0.0, 0.05, 0.2, 0.35}) EXPECT_TRUE(cross_door(4.0 + offset, 1.2, 0.3).passable) << offset;
}

TEST(Footprint, GapNarrowerThanTheRobotIsNotPassable) {
  for (double offset : {0.0, 0.1, 0.25, 0.4}) EXPECT_FALSE(cross_door(4.0 + offset, 0.5, 0.3).passable) << offset;
  // The radius decides, not the grid: 0.9 m is closed for a 0.5 m radius.
  EXPECT_FALSE(cross_door(4.3, 0.9, 0.5).passable);
}

}  // namespace
}  // namespace muitare::explore
