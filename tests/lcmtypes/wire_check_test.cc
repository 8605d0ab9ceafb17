#include "lcmtypes/wire_check.h"
#include "lcmtypes/finite.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "ems/action_chunk_t.hpp"
#include "ems/arm_command_t.hpp"
#include "ems/arm_joints_t.hpp"
#include "ems/boundary_t.hpp"
#include "ems/camera_frame_t.hpp"
#include "ems/driver_status_t.hpp"
#include "ems/episode_control_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/joint_command_t.hpp"
#include "ems/process_status_t.hpp"
#include "ems/robot_state_t.hpp"
#include "ems/sim_state_t.hpp"
#include "ems/switch_decision_t.hpp"
#include "ems/task_t.hpp"
#include "tests/lcmtypes/sample_messages.h"

namespace ems::lcmtypes {
namespace {

template <typename Message>
std::vector<uint8_t> Encode(const Message& message) {
  std::vector<uint8_t> buffer(message.getEncodedSize());
  message.encode(buffer.data(), 0, static_cast<int>(buffer.size()));
  return buffer;
}

void PutInt32(std::vector<uint8_t>& buffer, size_t offset, uint32_t value) {
  for (int k = 0; k < 4; ++k) buffer[offset + k] = static_cast<uint8_t>(value >> (24 - 8 * k));
}

joint_command_t JointCommand() {
  joint_command_t m{};
  m.episode_id = 2;
  m.tick = 7;
  m.num_joints = 7;
  m.joint_target_rad.assign(7, 0.1);
  m.num_fingers = 1;
  m.finger_target_m = {0.04};
  return m;
}

camera_frame_t CameraFrame() {
  camera_frame_t frame{};
  frame.num_views = 2;
  frame.view_names = {"agentview", "eye_in_hand"};
  for (int v = 0; v < 2; ++v) {
    image_t image{};
    image.width = image.height = 2;
    image.row_stride = 6;
    image.size = 12;
    image.data.assign(12, 9);
    frame.images.push_back(image);
  }
  return frame;
}

TEST(WireLengthsFit, EveryWellFormedMessageFits) {
  std::string problem;
  std::vector<uint8_t> b = Encode(JointCommand());
  EXPECT_TRUE(WireLengthsFit("joint_command_t", b.data(), b.size(), &problem)) << problem;
  b = Encode(CameraFrame());
  EXPECT_TRUE(WireLengthsFit("camera_frame_t", b.data(), b.size(), &problem)) << problem;
  task_t task{};
  task.suite = "spatial";
  task.task_name = "red_cube_on_plate";
  task.instruction = "put the red cube on the plate";
  b = Encode(task);
  EXPECT_TRUE(WireLengthsFit("task_t", b.data(), b.size(), &problem)) << problem;
  b = Encode(testing::SampleRobotState({0, 0, 0}, 0.0));
  EXPECT_TRUE(WireLengthsFit("robot_state_t", b.data(), b.size(), &problem)) << problem;
  // Every type of the package, default-constructed (empty arrays), fits.
  EXPECT_TRUE(WireLengthsFit("action_chunk_t", Encode(action_chunk_t{}).data(), Encode(action_chunk_t{}).size()));
  EXPECT_TRUE(WireLengthsFit("arm_command_t", Encode(arm_command_t{}).data(), Encode(arm_command_t{}).size()));
  EXPECT_TRUE(WireLengthsFit("arm_joints_t", Encode(arm_joints_t{}).data(), Encode(arm_joints_t{}).size()));
  EXPECT_TRUE(WireLengthsFit("boundary_t", Encode(boundary_t{}).data(), Encode(boundary_t{}).size()));
  EXPECT_TRUE(WireLengthsFit("driver_status_t", Encode(driver_status_t{}).data(), Encode(driver_status_t{}).size()));
  EXPECT_TRUE(
      WireLengthsFit("episode_control_t", Encode(episode_control_t{}).data(), Encode(episode_control_t{}).size()));
  EXPECT_TRUE(WireLengthsFit("episode_t", Encode(episode_t{}).data(), Encode(episode_t{}).size()));
  EXPECT_TRUE(WireLengthsFit("process_status_t", Encode(process_status_t{}).data(), Encode(process_status_t{}).size()));
  EXPECT_TRUE(WireLengthsFit("sim_state_t", Encode(sim_state_t{}).data(), Encode(sim_state_t{}).size()));
  EXPECT_TRUE(
      WireLengthsFit("switch_decision_t", Encode(switch_decision_t{}).data(), Encode(switch_decision_t{}).size()));
}

// The datagram of issue 17: a 48-byte JOINT_COMMAND whose num_joints is 2^28.
TEST(WireLengthsFit, RefusesTheForgedLengthThatCrashedTheSim) {
  joint_command_t m{};
  m.num_joints = 0;
  m.num_fingers = 0;
  std::vector<uint8_t> b = Encode(m);
  b.resize(48, 0);
  PutInt32(b, 8 + 8 + 8 + 4, 1u << 28);  // after the fingerprint, utime, episode_id, tick
  std::string problem;
  EXPECT_FALSE(WireLengthsFit("joint_command_t", b.data(), b.size(), &problem));
  EXPECT_NE(problem.find("joint_command_t.joint_target_rad"), std::string::npos) << problem;
  PutInt32(b, 28, 0xffffffffu);  // -1
  EXPECT_FALSE(WireLengthsFit("joint_command_t", b.data(), b.size(), &problem));
  EXPECT_NE(problem.find("negative"), std::string::npos) << problem;
  // A string longer than the datagram, an image whose size overruns, a truncated buffer.
  std::vector<uint8_t> frame = Encode(CameraFrame());
  EXPECT_FALSE(WireLengthsFit("camera_frame_t", frame.data(), frame.size() - 1));
  for (size_t cut = 0; cut < frame.size(); cut += 7) {
    EXPECT_FALSE(WireLengthsFit("camera_frame_t", frame.data(), cut)) << "cut at " << cut;
  }
  EXPECT_FALSE(WireLengthsFit("no_such_t", frame.data(), frame.size(), &problem));
  EXPECT_EQ(problem, "unknown type no_such_t");
}

// Random bytes after a valid fingerprint and random single-byte corruptions of valid
// messages: whatever the checker admits must decode without crashing.
TEST(WireLengthsFit, FuzzedDatagramsNeverReachADecoderThatCannotTakeThem) {
  std::mt19937 random(11);
  const std::vector<uint8_t> valid = Encode(CameraFrame());
  int admitted = 0, refused = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    std::vector<uint8_t> b = valid;
    if (trial % 2 == 0) {
      b.resize(8 + random() % 200);
      for (size_t k = 8; k < b.size(); ++k) b[k] = static_cast<uint8_t>(random());
    } else {
      for (int flips = 0; flips < 3; ++flips) b[8 + random() % (b.size() - 8)] = static_cast<uint8_t>(random());
    }
    if (!WireLengthsFit("camera_frame_t", b.data(), b.size())) {
      ++refused;
      continue;
    }
    ++admitted;
    camera_frame_t decoded;
    decoded.decode(b.data(), 0, static_cast<int>(b.size()));  // must not crash
  }
  EXPECT_GT(refused, 1000);
  EXPECT_GT(admitted, 100);
}

}  // namespace
// A NaN or an infinity anywhere in a state or an action makes the message refused;
// the same message with finite numbers passes, and types without numbers always do.
TEST(MessageFinite, ANonFiniteStateOrActionIsRefused) {
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  robot_state_t state{};
  state.num_arms = 1;
  state.ee_position_m = {{0.1, 0.2, 0.3}};
  state.gripper_fingers_m = {{0.04, 0.04}};
  state.joint_position_rad = {0.0, 1.0};
  EXPECT_TRUE(lcmtypes::MessageFinite(state));
  state.joint_position_rad[1] = nan;
  EXPECT_FALSE(lcmtypes::MessageFinite(state));
  state.joint_position_rad[1] = 1.0;
  state.ee_position_m[0][2] = inf;
  EXPECT_FALSE(lcmtypes::MessageFinite(state));
  sim_state_t sim{};
  sim.qpos = {0.0, 0.5};
  sim.qvel = {0.0};
  EXPECT_TRUE(lcmtypes::MessageFinite(sim));
  sim.qvel[0] = nan;
  EXPECT_FALSE(lcmtypes::MessageFinite(sim));
  action_chunk_t chunk{};
  chunk.actions = {{0.1f, 0.2f}, {0.3f, 0.4f}};
  EXPECT_TRUE(lcmtypes::MessageFinite(chunk));
  chunk.actions[1][0] = std::nanf("");
  EXPECT_FALSE(lcmtypes::MessageFinite(chunk));
  arm_command_t command{};
  command.action = {0.0f, -std::numeric_limits<float>::infinity()};
  EXPECT_FALSE(lcmtypes::MessageFinite(command));
  joint_command_t joints{};
  joints.joint_target_rad = {0.0};
  joints.finger_target_m = {nan};
  EXPECT_FALSE(lcmtypes::MessageFinite(joints));
  arm_joints_t measured{};
  measured.position_rad = {0.0};
  measured.velocity_rad_s = {nan};
  EXPECT_FALSE(lcmtypes::MessageFinite(measured));
  EXPECT_TRUE(lcmtypes::MessageFinite(task_t{}));
  EXPECT_TRUE(lcmtypes::kCarriesActions<action_chunk_t>);
  EXPECT_FALSE(lcmtypes::kCarriesActions<robot_state_t>);
}

}  // namespace ems::lcmtypes
