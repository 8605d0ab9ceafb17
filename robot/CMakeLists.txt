# robot: Panda kinematics, the OSC_POSE action interface and IK, the arm's MJCF.
add_library(robot
  panda_kinematics.cc
  panda_mjcf.cc
  osc_pose.cc)
target_include_directories(robot PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(robot PUBLIC Eigen3::Eigen)
