# analysis: metrics over episodes and runs.
add_library(analysis success_rate.cc run_results.cc progress_bar.cc)
target_include_directories(analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(analysis PUBLIC nlohmann_json::nlohmann_json)

# Analysis of run folders from their logs (ems analyze, ems replay): metrics recomputed
# from log.lcm, the report (d3 from Debian's libjs-d3 inlined; CSV through libcsv).
find_package(yaml-cpp REQUIRED)
find_path(CSV_INCLUDE_DIR csv.h REQUIRED)
find_library(CSV_LIBRARY csv REQUIRED)
find_file(EMS_D3_JS d3.min.js PATHS /usr/share/javascript/d3 NO_DEFAULT_PATH REQUIRED)
add_library(analysis_log run_log.cc log_metrics.cc run_analysis.cc report.cc counterfactual.cc failure_class.cc
            frontier.cc)
target_include_directories(analysis_log PRIVATE ${CSV_INCLUDE_DIR})
target_compile_definitions(analysis_log PRIVATE EMS_D3_JS="${EMS_D3_JS}")
target_link_libraries(analysis_log PUBLIC analysis logger learning sim
                      PRIVATE lcmtypes_convert yaml-cpp ${CSV_LIBRARY} opencv::imgcodecs opencv::imgproc opencv::core)

# Episode videos (OpenCV VideoWriter): its own target, so only ems_video links videoio.
add_library(analysis_video episode_video.cc)
target_link_libraries(analysis_video PUBLIC analysis logger PRIVATE opencv::videoio opencv::imgcodecs opencv::imgproc opencv::core)

# Views rendered again from logged SIM_STATE (logs recorded without CAMERAS).
add_library(analysis_rerender rerender.cc)
target_link_libraries(analysis_rerender PUBLIC logger sim_render)
