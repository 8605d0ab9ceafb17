# sim: the MuJoCo world, tasks, the expert, off-screen rendering.
add_library(sim
  mujoco_util.cc
  random.cc
  scene_object.cc
  task_registry.cc
  world.cc
  expert.cc
  rollout.cc)
target_include_directories(sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(sim PUBLIC robot mujoco::mujoco Eigen3::Eigen)

# Rendering lives in its own target so only the renderer's users link OSMesa.
add_library(sim_render renderer.cc)
target_link_libraries(sim_render PUBLIC sim osmesa::osmesa Threads::Threads PRIVATE opencv::imgcodecs opencv::imgproc opencv::core)
