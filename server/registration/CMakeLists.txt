# server/registration: point-to-plane ICP (Eigen + nanoflann), voxel downsampling; PLY/PCD readers apart.
add_library(muitare_registration STATIC icp.cpp voxel_downsample.cpp)
target_link_libraries(muitare_registration PUBLIC Eigen3::Eigen)
# File readers kept apart from the pure core (I/O lives here, not in ICP).
add_library(muitare_cloud_file STATIC cloud_file.cpp)
target_link_libraries(muitare_cloud_file PUBLIC Eigen3::Eigen)
