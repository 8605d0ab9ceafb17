# learning: the policy contract and its kinds, switchers, the action fuser; the
# LibTorch models, trainers and torch policies live in learning/torch (the only files
# that include torch).
add_library(learning
  action_chunk.cc
  action_fuser.cc
  expert_policy.cc
  latency_model.cc
  learned_switcher.cc
  model_manifest.cc
  observation_features.cc
  provenance.cc
  switcher.cc
  temporal_ensemble.cc)
target_include_directories(learning PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(learning PUBLIC robot sim nlohmann_json::nlohmann_json PRIVATE learning_rl)
add_subdirectory(rl)


add_library(learning_torch torch/models.cc torch/trainer.cc torch/torch_policy.cc)
target_link_libraries(learning_torch PUBLIC learning ${TORCH_LIBRARIES} PRIVATE logger_hdf5 opencv::imgproc opencv::core)

# Remote policies over openpi's websocket protocol: the client kind and the server of
# `ems serve` (Boost.Beast, msgpack-cxx; no torch).
find_package(Boost 1.74 REQUIRED)
find_package(msgpack REQUIRED)
add_library(learning_remote remote/openpi_protocol.cc remote/policy_server.cc remote/websocket_config.cc
            remote/websocket_connection.cc remote/websocket_policy.cc)
target_link_libraries(learning_remote PUBLIC learning PRIVATE msgpackc-cxx Boost::boost Threads::Threads
                      opencv::imgproc opencv::core)

# The registry of policy kinds (expert, ems-model, torchscript, websocket): links torch.
add_library(policy_registry policy_registry.cc)
target_link_libraries(policy_registry PUBLIC learning_torch learning_remote)

# DAgger relabelling of logged episodes by a teacher policy (ems dataset relabel).
add_library(learning_relabel relabel.cc)
target_link_libraries(learning_relabel PUBLIC policy_registry logger)
