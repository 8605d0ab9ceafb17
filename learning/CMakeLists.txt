# learning: the policy contract and its kinds, switchers, the action fuser. Later
# issues add the LibTorch models, trainers and RL here, behind a few files.
add_library(learning
  action_chunk.cc
  action_fuser.cc
  expert_policy.cc
  policy_registry.cc
  switcher.cc)
target_include_directories(learning PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(learning PUBLIC robot sim)
