# logger: reading lcm-logger files (datasets and exports build on it).
add_library(logger lcm_log_reader.cc)
target_include_directories(logger PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(logger PUBLIC lcm::lcm)
