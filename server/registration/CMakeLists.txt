# server/registration: point-to-plane ICP (Eigen + nanoflann), voxel downsampling; PLY/PCD readers apart.
add_library(muitare_registration STATIC icp.cpp voxel_downsample.cpp)
target_link_libraries(muitare_registration PUBLIC Eigen3::Eigen)
