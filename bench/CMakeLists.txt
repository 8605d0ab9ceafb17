# Benchmarks: targets that print tables (`./ems bench NAME`), never timed tests.
add_executable(bench_render bench_render.cc)
target_link_libraries(bench_render PRIVATE sim_render procs_flags)

add_executable(bench_rig bench_rig.cc)
target_link_libraries(bench_rig PRIVATE sim_render policy_registry logger lcmtypes procs_flags launcher)
add_dependencies(bench_rig ems_launch ems_sim ems_renderer ems_state_estimator ems_fuser ems_switcher ems_policy
                 ems_arm_driver ems_runner)

add_executable(bench_policies bench_policies.cc)
target_link_libraries(bench_policies PRIVATE policy_registry procs_flags launcher)
add_dependencies(bench_policies ems_serve)  # --remote

add_executable(bench_switcher bench_switcher.cc)
target_link_libraries(bench_switcher PRIVATE learning learning_rl procs_flags)

add_executable(bench_fuzz bench_fuzz.cc)
target_link_libraries(bench_fuzz PRIVATE lcmtypes procs_flags launcher nlohmann_json::nlohmann_json)
add_dependencies(bench_fuzz ems_launch ems_sim ems_renderer ems_state_estimator ems_fuser ems_switcher ems_policy
                 ems_arm_driver ems_runner)
