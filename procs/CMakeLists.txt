# Every executable of the project, in three rooms:
#   nodes/    the rig's processes (DESIGN.md section 2), one small main each: <name>_node.cc -> ems_<name>
#   tools/    the command-line tools behind ./ems: ems_<tool>.cc -> ems_<tool>
#   runtime/  what the mains share: flags and the main skeleton (flags.h), the LCM node
#             runtime with message conversions (node/), the launcher (launcher/)
add_library(procs_flags STATIC runtime/flags.cc)
target_include_directories(procs_flags PUBLIC ${PROJECT_SOURCE_DIR})

add_library(procs_node STATIC runtime/node/lcm_node.cc runtime/node/impairment.cc)
target_link_libraries(procs_node PUBLIC lcmtypes lcmtypes_convert learning robot procs_flags)

add_executable(ems_expert tools/ems_expert.cc)
target_link_libraries(ems_expert PRIVATE sim sim_render analysis procs_flags nlohmann_json::nlohmann_json)

add_executable(ems_render tools/ems_render.cc)
target_link_libraries(ems_render PRIVATE sim_render procs_flags)

add_executable(ems_tasks tools/ems_tasks.cc)
target_link_libraries(ems_tasks PRIVATE sim procs_flags)

# The rig's processes (DESIGN.md §2).
foreach(process sim renderer state_estimator fuser switcher policy arm_driver runner relay)
  add_executable(ems_${process} nodes/${process}_node.cc)
  target_link_libraries(ems_${process} PRIVATE procs_node)
endforeach()
target_link_libraries(ems_renderer PRIVATE sim_render lcmtypes_image)
target_link_libraries(ems_runner PRIVATE analysis logger)
target_link_libraries(ems_policy PRIVATE policy_registry lcmtypes_image)

# The launcher: experiment files (yaml-cpp), process supervision.
find_package(yaml-cpp REQUIRED)
add_library(launcher STATIC runtime/launcher/experiment.cc runtime/launcher/supervisor.cc
            runtime/launcher/listening_child.cc runtime/launcher/sweep.cc runtime/launcher/shell.cc)
target_include_directories(launcher PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(launcher PUBLIC yaml-cpp policy_registry sim procs_node analysis)

add_executable(ems_launch tools/ems_launch.cc)
target_link_libraries(ems_launch PRIVATE launcher analysis nlohmann_json::nlohmann_json)

add_executable(ems_dataset tools/ems_dataset.cc)
target_link_libraries(ems_dataset PRIVATE logger_hdf5 learning_relabel procs_flags)

add_executable(ems_train tools/ems_train.cc)
target_link_libraries(ems_train PRIVATE learning_torch procs_flags)

add_executable(ems_collect tools/ems_collect.cc)
target_link_libraries(ems_collect PRIVATE launcher procs_flags nlohmann_json::nlohmann_json)

add_executable(ems_sweep tools/ems_sweep.cc)
target_link_libraries(ems_sweep PRIVATE launcher procs_flags nlohmann_json::nlohmann_json)

# Analysis and replay of run folders (issue 6).
add_executable(ems_analyze tools/ems_analyze.cc)
target_link_libraries(ems_analyze PRIVATE analysis_log procs_flags)
add_executable(ems_video tools/ems_video.cc)
target_link_libraries(ems_video PRIVATE analysis_video analysis_rerender procs_flags)
add_executable(ems_replay tools/ems_replay.cc)
target_link_libraries(ems_replay PRIVATE analysis_log procs_node)

# Stage III: switcher transitions from logs, switcher training (learning/rl, Eigen).
add_executable(ems_transitions tools/ems_transitions.cc)
target_link_libraries(ems_transitions PRIVATE learning_rl_log procs_node procs_flags sim)

add_executable(ems_train_switcher tools/ems_train_switcher.cc)
target_link_libraries(ems_train_switcher PRIVATE learning_rl_train learning launcher procs_flags)

# ems serve: any rig policy over openpi's websocket protocol (learning/remote).
add_executable(ems_serve tools/ems_serve.cc)
target_link_libraries(ems_serve PRIVATE policy_registry learning_remote procs_flags launcher)
