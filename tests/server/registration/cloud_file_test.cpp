#include "server/registration/cloud_file.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

namespace muitare::server::registration {
namespace {

std::string binary_ply(const std::vector<Eigen::Vector3f>& pts) {
  std::string s = "ply\nformat binary_little_endian 1.0\ncomment x\nelement vertex " + std::to_string(pts.size()) +
                  "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar intensity\nend_header\n";
  for (const auto& p : pts) {
    s.append(reinterpret_cast<const char*>(p.data()), 12);
    s.push_back('\x07');
  }
  return s;
}

TEST(CloudFile, ReadsPlyAsciiAndBinary) {
  const auto b = parse_cloud(binary_ply({{1, 2, 3}, {4, 5, 6}}));
  ASSERT_TRUE(b.ok()) << b.error;
  ASSERT_EQ(b.points.size(), 2u);
  EXPECT_EQ(b.points[1], Eigen::Vector3f(4, 5, 6));
  const auto a = parse_cloud(
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty double z\nproperty double y\nproperty double x\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n1 2 3\n4 5 6\n3 0 1 2\n");
  ASSERT_TRUE(a.ok()) << a.error;
  EXPECT_EQ(a.points[0], Eigen::Vector3f(3, 2, 1));
}

TEST(CloudFile, ReadsPcdAsciiAndBinary) {
  const auto a = parse_cloud(
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 3 0\nnan nan nan 0\n");
  ASSERT_TRUE(a.ok()) << a.error;
  ASSERT_EQ(a.points.size(), 2u);
  EXPECT_TRUE(std::isnan(a.points[1].x()));
  std::string b = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n";
  const float v[3] = {7, 8, 9};
  b.append(reinterpret_cast<const char*>(v), 12);
  const auto rb = parse_cloud(b);
  ASSERT_TRUE(rb.ok()) << rb.error;
  EXPECT_EQ(rb.points[0], Eigen::Vector3f(7, 8, 9));
}

TEST(CloudFile, MalformedAndTruncatedInputGiveErrors) {
  EXPECT_FALSE(parse_cloud("").ok());
  EXPECT_FALSE(parse_cloud("hello world\n").ok());
  EXPECT_FALSE(parse_cloud("ply\nformat ascii 1.0\nelement vertex 3\n").ok());  // no end_header
  EXPECT_FALSE(parse_cloud("ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1\n2\n").ok());
  EXPECT_FALSE(parse_cloud("ply\nformat weird 1.0\nelement vertex 1\nend_header\n").ok());
  EXPECT_FALSE(parse_cloud("ply\nformat ascii 1.0\nelement vertex 99999999999999\nend_header\n").ok());
  EXPECT_FALSE(parse_cloud("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA binary_compressed\n").ok());
  EXPECT_FALSE(parse_cloud("VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nPOINTS 1\nDATA ascii\n1 2\n").ok());
  // Every truncation of a valid binary PLY fails cleanly (or parses when nothing was cut).
  const std::string good = binary_ply({{1, 2, 3}, {4, 5, 6}, {7, 8, 9}});
  for (size_t n = 0; n < good.size(); ++n) EXPECT_FALSE(parse_cloud(good.substr(0, n)).ok()) << n;
  EXPECT_TRUE(parse_cloud(good).ok());
  EXPECT_FALSE(read_cloud_file("/nonexistent/dir/x.ply").ok());
}

TEST(CloudFile, WriteThenRead) {
  const auto path = (std::filesystem::temp_directory_path() / "muitare_cloud_file_test.ply").string();
  ASSERT_EQ(write_ply_xyz(path, {{1, 2, 3}, {-1, 0.5f, 2}}), "");
  const auto r = read_cloud_file(path);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_EQ(r.points[1], Eigen::Vector3f(-1, 0.5f, 2));
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace muitare::server::registration
