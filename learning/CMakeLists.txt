# learning: the policy contract, models, trainers and the switcher's RL (later issues
# add the LibTorch parts behind a few files).
add_library(learning action_chunk.cc)
target_include_directories(learning PUBLIC ${PROJECT_SOURCE_DIR})
