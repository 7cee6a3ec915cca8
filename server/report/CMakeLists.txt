# server/report: run reports (summary.json, timeline.csv, PNG plots, PLY/PCD maps).
find_package(nlohmann_json 3 REQUIRED)
add_library(muitare_report STATIC stats.cpp cloud_io.cpp gnuplot.cpp run_report.cpp merge_error.cpp map_files.cpp merge_candidates.cpp)
target_link_libraries(muitare_report PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)
