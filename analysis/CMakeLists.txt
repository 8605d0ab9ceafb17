# analysis: metrics over episodes and runs.
add_library(analysis success_rate.cc run_results.cc)
target_include_directories(analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(analysis PUBLIC nlohmann_json::nlohmann_json)
