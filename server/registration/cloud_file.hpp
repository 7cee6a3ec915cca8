// Point cloud files for the registration tool and tests: PLY (ascii, binary little / big endian) and PCD
// (ascii, binary; not binary_compressed). Only x, y, z are read, any scalar type. Parsing works on bytes
// (testable without files); every malformed or truncated input gives an error string, never a crash.
#pragma once

#include <Eigen/Core>
#include <string>
#include <string_view>
#include <vector>

namespace muitare::server::registration {

struct CloudParse {
  std::vector<Eigen::Vector3f> points;
  std::string error;  // empty on success
  bool ok() const { return error.empty(); }
};

CloudParse parse_ply(std::string_view bytes);
CloudParse parse_pcd(std::string_view bytes);
// By content: "ply" magic or a PCD header; anything else is an error.
CloudParse parse_cloud(std::string_view bytes);
CloudParse read_cloud_file(const std::string& path);

// Binary little-endian PLY with float x y z. Returns an empty string on success, else the reason.
std::string write_ply_xyz(const std::string& path, const std::vector<Eigen::Vector3f>& points);

}  // namespace muitare::server::registration
