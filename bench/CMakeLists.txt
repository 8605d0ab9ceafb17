# Benchmarks: targets that print tables (`./ems bench NAME`), never timed tests.
add_executable(bench_render bench_render.cc)
target_link_libraries(bench_render PRIVATE sim_render procs_flags)
