# analysis: metrics over episodes and runs.
add_library(analysis success_rate.cc)
target_include_directories(analysis PUBLIC ${PROJECT_SOURCE_DIR})
