#include "server/report/cloud_io.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

namespace muitare::server {
namespace {

std::string open_error(const std::string& path) {
  return "cannot write " + path + ": " + std::strerror(errno);
}

}  // namespace

void palette_colour(size_t index, uint8_t& r, uint8_t& g, uint8_t& b) {
  static constexpr uint8_t kColours[][3] = {{228, 26, 28},  {55, 126, 184}, {77, 175, 74},  {152, 78, 163},
                                            {255, 127, 0},  {166, 86, 40},  {247, 129, 191}, {153, 153, 153}};
  const auto& c = kColours[index % (sizeof(kColours) / sizeof(kColours[0]))];
  r = c[0];
  g = c[1];
  b = c[2];
}

std::string write_ply(const std::string& path, const std::vector<ColouredPoint>& points) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return open_error(path);
  out << "ply\nformat binary_little_endian 1.0\ncomment muitare merged map\n"
      << "element vertex " << points.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n";
  for (const auto& q : points) {
    out.write(reinterpret_cast<const char*>(q.p.data()), 3 * sizeof(float));
    const uint8_t rgb[3] = {q.r, q.g, q.b};
    out.write(reinterpret_cast<const char*>(rgb), 3);
  }
  out.flush();
  return out ? std::string() : open_error(path);
}

std::string write_pcd(const std::string& path, const std::vector<ColouredPoint>& points) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return open_error(path);
  // PCD packs RGB into one float-typed field, as PCL's PointXYZRGB does.
  out << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\n"
      << "SIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\n"
      << "WIDTH " << points.size() << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n"
      << "POINTS " << points.size() << "\nDATA binary\n";
  for (const auto& q : points) {
    out.write(reinterpret_cast<const char*>(q.p.data()), 3 * sizeof(float));
    const uint32_t rgb = (uint32_t{q.r} << 16) | (uint32_t{q.g} << 8) | uint32_t{q.b};
    out.write(reinterpret_cast<const char*>(&rgb), sizeof(rgb));
  }
  out.flush();
  return out ? std::string() : open_error(path);
}

}  // namespace muitare::server
