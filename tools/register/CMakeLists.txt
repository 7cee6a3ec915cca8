# muitare-register: ICP of two PLY/PCD files, one JSON object on stdout.
add_executable(muitare-register main.cpp)
target_link_libraries(muitare-register PRIVATE muitare_registration muitare_cloud_file)
