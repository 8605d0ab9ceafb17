# One small main per process or command-line tool, over the libraries.
add_library(procs_flags STATIC flags.cc)
target_include_directories(procs_flags PUBLIC ${PROJECT_SOURCE_DIR})

add_executable(ems_expert ems_expert.cc)
target_link_libraries(ems_expert PRIVATE sim analysis procs_flags nlohmann_json::nlohmann_json)

add_executable(ems_render ems_render.cc)
target_link_libraries(ems_render PRIVATE sim_render procs_flags)

add_executable(ems_tasks ems_tasks.cc)
target_link_libraries(ems_tasks PRIVATE sim procs_flags)
