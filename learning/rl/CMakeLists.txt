# learning_rl: the switcher's reinforcement learning in Eigen (no LibTorch): state
# features, networks with hand-written backprop, prioritized replay, enhanced DQN, IQL,
# reward spreading, model folders, online training.
add_library(learning_rl
  nn.cc
  replay.cc
  switcher_state.cc
  reward.cc
  dqn.cc
  iql.cc
  switcher_model.cc
  online_dqn.cc)
target_include_directories(learning_rl PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(learning_rl PUBLIC robot Eigen3::Eigen nlohmann_json::nlohmann_json)

# Transitions from run logs and the D4RL-style HDF5 file (links LCM and HDF5).
add_library(learning_rl_log transition_log.cc)
target_link_libraries(learning_rl_log PUBLIC learning_rl logger_hdf5 lcmtypes lcmtypes_convert)

# Offline IQL training from a transitions file (`ems train switcher --algo iql`).
add_library(learning_rl_train iql_training.cc)
target_link_libraries(learning_rl_train PUBLIC learning_rl_log learning)
