#include <H5Cpp.h>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lcmtypes/channels.h"
#include "ems/arm_command_t.hpp"
#include "ems/camera_frame_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/robot_state_t.hpp"
#include "ems/task_t.hpp"
#include "logger/episode_log.h"
#include "logger/hdf5_dataset.h"
#include "tests/logger/test_log_writer.h"
#include "tests/test_temp.h"

namespace ems::logger {
namespace {

std::string Temp(const std::string& name) { return ems::testing::TempPath("dataset_" + name); }

using LogWriter = ems::testing::TestLogWriter;

uint8_t Pixel(int tick, int view, int i) { return static_cast<uint8_t>(tick * 31 + view * 17 + i); }

// Episode 1: 5 executed ticks and an END; episode 2: 3 ticks, no END (the run was cut).
// With two arms the second arm's values are the first's plus 1 (positions, joints) or
// negated (actions), the views are agentview and both wrists, and episode 1's tick
// `one_arm_command_at` (if any) gets a 7-entry command. Without `first_task`, episode 1's
// TASK message is missing (lost on the bus).
void WriteRun(const std::string& path, int arms = 1, int one_arm_command_at = -1, bool first_task = true) {
  LogWriter log(path);
  const std::vector<std::string> views =
      arms == 1 ? std::vector<std::string>{"agentview", "eye_in_hand"}
                : std::vector<std::string>{"agentview", "left_eye_in_hand", "right_eye_in_hand"};
  for (int64_t episode = 1; episode <= 2; ++episode) {
    task_t task{};
    task.episode_id = episode;
    task.suite = "spatial";
    task.task_name = "red_cube_on_plate";
    task.instruction = "put the red cube on the plate";
    task.seed = 40 + episode;
    if (episode != 1 || first_task) log.Write(ems::channels::kTask, task);
    const int ticks = episode == 1 ? 5 : 3;
    for (int t = 0; t <= ticks; ++t) {
      camera_frame_t frame{};
      frame.episode_id = episode;
      frame.tick = t;
      frame.num_views = static_cast<int>(views.size());
      frame.view_names = views;
      for (int v = 0; v < frame.num_views; ++v) {
        image_t image{};
        image.width = 4;
        image.height = 4;
        image.row_stride = 12;
        image.pixelformat = image_t::PIXEL_FORMAT_RGB;
        for (int i = 0; i < 48; ++i) image.data.push_back(Pixel(t, v, i));
        image.size = 48;
        frame.images.push_back(image);
      }
      log.Write(ems::channels::kCameras, frame);
      robot_state_t state{};
      state.episode_id = episode;
      state.tick = t;
      state.num_arms = arms;
      state.num_joints = 7 * arms;
      for (int arm = 0; arm < arms; ++arm) {
        state.ee_position_m.push_back({0.1 * t + arm, 0.2, 0.9});
        state.ee_quaternion_wxyz.push_back({1, 0, 0, 0});
        state.ee_axis_angle_rad.push_back({0.0, 0.0, 0.01 * t + arm});
        state.ee_linear_velocity_m_s.push_back({0, 0, 0});
        state.ee_angular_velocity_rad_s.push_back({0, 0, 0});
        state.gripper_fingers_m.push_back({0.04, 0.039 - 0.01 * arm});
        state.gripper_closed.push_back(false);
        for (int j = 0; j < 7; ++j) state.joint_position_rad.push_back(0.5 + t + arm);
      }
      state.joint_velocity_rad_s = std::vector<double>(7 * arms, 0.0);
      log.Write(ems::channels::kRobotState, state);
      if (t == ticks) break;  // the terminal state gets no command
      arm_command_t command{};
      command.episode_id = episode;
      command.tick = t;
      command.source = arm_command_t::SOURCE_FAST;
      command.action = {0.1f * t, -0.1f, 0, 0, 0, 0, t < 3 ? -1.0f : 1.0f};
      const bool one_arm = episode == 1 && t == one_arm_command_at;
      for (int arm = 1; arm < arms && !one_arm; ++arm) {
        for (int k = 0; k < 7; ++k) command.action.push_back(-command.action[k]);
      }
      command.action_dim = static_cast<int>(command.action.size());
      log.Write(ems::channels::kArmCommand, command);
    }
    if (episode == 1) {
      episode_t end{};
      end.episode_id = 1;
      end.event = episode_t::EVENT_END;
      end.steps = 5;
      end.success = true;
      end.reason = "success";
      log.Write(ems::channels::kEpisode, end);
    }
  }
}

TEST(EpisodeDataset, ALoggedRunConvertsToExactlyTheLoggedTicksAndValues) {
  const std::string log_path = Temp("run.lcm"), h5_path = Temp("run.h5");
  WriteRun(log_path);
  const EpisodeLog log = ReadEpisodes(log_path);
  ASSERT_EQ(log.episodes.size(), 2u);
  const EpisodeRecordLog& first = log.episodes[0];
  EXPECT_TRUE(first.ended && first.success);
  ASSERT_EQ(first.ticks.size(), 5u);
  EXPECT_TRUE(first.incomplete_ticks.empty());
  EXPECT_FALSE(log.episodes[1].ended);
  EXPECT_EQ(first.instruction, "put the red cube on the plate");

  const DatasetStats stats = WriteRobomimicHdf5(h5_path, {&first}, {"run"});
  EXPECT_EQ(stats.demos, 1);
  EXPECT_EQ(stats.samples, 5);
  H5::H5File file(h5_path, H5F_ACC_RDONLY);
  H5::DataSet images = file.openDataSet("data/demo_0/obs/eye_in_hand_rgb");
  hsize_t dims[4];
  images.getSpace().getSimpleExtentDims(dims);
  EXPECT_EQ(dims[0], 5u);
  EXPECT_EQ(dims[1], 4u);
  std::vector<uint8_t> pixels(5 * 48);
  images.read(pixels.data(), H5::PredType::NATIVE_UINT8);
  for (int t = 0; t < 5; ++t) {
    for (int i = 0; i < 48; ++i) ASSERT_EQ(pixels[t * 48 + i], Pixel(t, 1, i)) << "tick " << t;
  }
  std::vector<double> actions(35), rewards(5), dones(5), joints(35);
  file.openDataSet("data/demo_0/actions").read(actions.data(), H5::PredType::NATIVE_DOUBLE);
  file.openDataSet("data/demo_0/rewards").read(rewards.data(), H5::PredType::NATIVE_DOUBLE);
  file.openDataSet("data/demo_0/dones").read(dones.data(), H5::PredType::NATIVE_DOUBLE);
  file.openDataSet("data/demo_0/obs/joint_states").read(joints.data(), H5::PredType::NATIVE_DOUBLE);
  for (int t = 0; t < 5; ++t) {
    EXPECT_FLOAT_EQ(actions[7 * t], 0.1f * t);
    EXPECT_EQ(actions[7 * t + 6], t < 3 ? -1.0 : 1.0);
    EXPECT_EQ(joints[7 * t + 3], 0.5 + t);
    EXPECT_EQ(rewards[t], t == 4 ? 1.0 : 0.0);
    EXPECT_EQ(dones[t], t == 4 ? 1.0 : 0.0);
  }
  const TrainingDemos demos = ReadRobomimicHdf5(h5_path, 4);
  ASSERT_EQ(demos.samples(), 5u);
  EXPECT_EQ(demos.instructions[0], "put the red cube on the plate");
  EXPECT_FLOAT_EQ(demos.proprio[8 * 2 + 0], 0.2f);                // ee_pos x of tick 2
  EXPECT_FLOAT_EQ(demos.proprio[8 * 2 + 5], 0.02f);               // ee_ori z of tick 2
  EXPECT_EQ(demos.images[(2 * 2 + 0) * 48 + 7], Pixel(2, 0, 7));  // 4 px views are not resized
}

// Two arms: the second arm's state is obs/robot1_*, actions are 14 wide (the first
// arm's 7 then the second's), the views are the three cameras, and the training read
// gives 2 x 8 proprio values and 14 action entries per sample, in arm order.
TEST(EpisodeDataset, TwoArmsConvertToTheSecondArmsObsAndFourteenActionEntries) {
  const std::string log_path = Temp("two_arms.lcm"), h5_path = Temp("two_arms.h5");
  WriteRun(log_path, 2);
  const EpisodeLog log = ReadEpisodes(log_path);
  ASSERT_EQ(log.episodes.size(), 2u);
  const EpisodeRecordLog& first = log.episodes[0];
  ASSERT_EQ(first.ticks.size(), 5u);
  EXPECT_TRUE(first.incomplete_ticks.empty());
  ASSERT_EQ(first.ticks[2].num_arms(), 2);
  EXPECT_EQ(first.ticks[2].further_arms[0].ee_position_m[0], 1.2);
  EXPECT_EQ(first.ticks[2].further_arms[0].action[0], -0.2f);

  WriteRobomimicHdf5(h5_path, {&first}, {"run"});
  H5::H5File file(h5_path, H5F_ACC_RDONLY);
  H5::DataSet actions_set = file.openDataSet("data/demo_0/actions");
  hsize_t dims[2];
  actions_set.getSpace().getSimpleExtentDims(dims);
  EXPECT_EQ(dims[0], 5u);
  EXPECT_EQ(dims[1], 14u);
  std::vector<double> actions(70), joints(35), second_joints(35), second_pos(15);
  actions_set.read(actions.data(), H5::PredType::NATIVE_DOUBLE);
  file.openDataSet("data/demo_0/obs/joint_states").read(joints.data(), H5::PredType::NATIVE_DOUBLE);
  file.openDataSet("data/demo_0/obs/robot1_joint_states").read(second_joints.data(), H5::PredType::NATIVE_DOUBLE);
  file.openDataSet("data/demo_0/obs/robot1_ee_pos").read(second_pos.data(), H5::PredType::NATIVE_DOUBLE);
  for (int t = 0; t < 5; ++t) {
    EXPECT_FLOAT_EQ(actions[14 * t], 0.1f * t);
    EXPECT_FLOAT_EQ(actions[14 * t + 7], -0.1f * t);
    EXPECT_EQ(actions[14 * t + 13], t < 3 ? 1.0 : -1.0);
    EXPECT_EQ(joints[7 * t], 0.5 + t);
    EXPECT_EQ(second_joints[7 * t], 1.5 + t);
    EXPECT_DOUBLE_EQ(second_pos[3 * t], 0.1 * t + 1);
  }
  int32_t num_arms = 0;
  file.openGroup("data/demo_0").openAttribute("num_arms").read(H5::PredType::NATIVE_INT32, &num_arms);
  EXPECT_EQ(num_arms, 2);
  EXPECT_TRUE(file.nameExists("data/demo_0/obs/right_eye_in_hand_rgb"));

  const TrainingDemos demos = ReadRobomimicHdf5(h5_path, 4);
  EXPECT_EQ(demos.num_arms, 2);
  ASSERT_EQ(demos.samples(), 5u);
  EXPECT_EQ(demos.view_names,
            (std::vector<std::string>{"agentview_rgb", "left_eye_in_hand_rgb", "right_eye_in_hand_rgb"}));
  EXPECT_FLOAT_EQ(demos.proprio[16 * 2 + 0], 0.2f);        // first arm's ee x, tick 2
  EXPECT_FLOAT_EQ(demos.proprio[16 * 2 + 8 + 0], 1.2f);    // second arm's
  EXPECT_FLOAT_EQ(demos.proprio[16 * 2 + 8 + 7], 0.029f);  // second arm's right finger
  EXPECT_FLOAT_EQ(demos.actions[14 * 2 + 7], -0.2f);
  EXPECT_EQ(demos.images[(2 * 3 + 2) * 48 + 7], Pixel(2, 2, 7));  // tick 2, right wrist view

  // One-arm and two-arm datasets do not read as one.
  const std::string one_arm_log = Temp("one_arm_for_mix.lcm"), one_arm_h5 = Temp("one_arm_for_mix.h5");
  WriteRun(one_arm_log);
  const EpisodeLog one_arm = ReadEpisodes(one_arm_log);
  WriteRobomimicHdf5(one_arm_h5, {&one_arm.episodes[0]}, {"run"});
  EXPECT_THROW(ReadRobomimicHdf5Files({h5_path, one_arm_h5}, 4), std::runtime_error);
}

// A command that does not act for every arm of the state is not the tick's action: the
// tick is listed as incomplete, the others convert.
TEST(EpisodeDataset, ACommandForFewerArmsThanTheStateLeavesItsTickIncomplete) {
  const std::string log_path = Temp("two_arms_short_command.lcm");
  WriteRun(log_path, 2, 3);
  const EpisodeLog log = ReadEpisodes(log_path);
  ASSERT_EQ(log.episodes.size(), 2u);
  EXPECT_EQ(log.episodes[0].ticks.size(), 4u);
  EXPECT_EQ(log.episodes[0].incomplete_ticks, std::vector<int>{3});
}

// Each reason an episode cannot become a demo, as `ems dataset` prints it.
TEST(EpisodeDataset, AnEpisodeThatCannotConvertSaysWhy) {
  const std::string log_path = Temp("why_run.lcm"), short_path = Temp("why_short_command.lcm"),
                    lost_path = Temp("why_lost_task.lcm");
  WriteRun(log_path);
  const EpisodeLog log = ReadEpisodes(log_path);
  ASSERT_EQ(log.episodes.size(), 2u);
  EXPECT_EQ(WhyNotConvertible(log.episodes[0]), "");
  EXPECT_EQ(WhyNotConvertible(log.episodes[1]), "(red_cube_on_plate) has no END: 3 complete ticks not converted");
  EpisodeRecordLog no_ticks = log.episodes[0];
  no_ticks.ticks.clear();
  EXPECT_EQ(WhyNotConvertible(no_ticks), "(red_cube_on_plate) has no executed tick: skipped");
  EpisodeRecordLog with_states = log.episodes[0];  // this log has no SIM_STATE: nothing is missed
  for (TickRecord& t : with_states.ticks) t.sim_qpos = {0.5};
  EXPECT_EQ(WhyNotConvertible(with_states), "");
  with_states.ticks[2].sim_qpos.clear();
  EXPECT_EQ(WhyNotConvertible(with_states), "misses the SIM_STATE of 1 ticks (first 2): skipped");

  WriteRun(lost_path, 1, -1, false);
  const EpisodeLog lost = ReadEpisodes(lost_path);
  ASSERT_EQ(lost.episodes.size(), 2u);
  EXPECT_EQ(lost.episodes[0].task, "");
  EXPECT_EQ(lost.episodes[0].ticks.size(), 5u);  // complete but for its task
  EXPECT_EQ(WhyNotConvertible(lost.episodes[0]), "has no TASK message: skipped");

  WriteRun(short_path, 2, 3);
  EXPECT_EQ(WhyNotConvertible(ReadEpisodes(short_path).episodes[0]), "misses parts of 1 ticks (first 3): skipped");
}

// Privileged series are stored as obs/<name> and read back as goal positions only when
// every demo has both; a series of the wrong length is refused before the demo exists.
TEST(EpisodeDataset, GoalPositionSeriesAreStoredAndReadBack) {
  const std::string log_path = Temp("goals_run.lcm"), h5_path = Temp("goals.h5"), mixed_path = Temp("goals_mixed.h5");
  WriteRun(log_path);
  const EpisodeLog log = ReadEpisodes(log_path);
  const EpisodeRecordLog& first = log.episodes[0];
  std::vector<ObsSeries> goals = {{"goal_object_pos", 3, {}}, {"goal_destination_pos", 3, {}}};
  for (int t = 0; t < 5; ++t) {
    goals[0].values.insert(goals[0].values.end(), {0.1 * t, 0.2, 0.03});
    goals[1].values.insert(goals[1].values.end(), {-0.1, 0.1 * t, 0.0});
  }
  {
    RobomimicWriter writer(h5_path);
    writer.Add(first, "run", goals);
    std::vector<ObsSeries> short_series = goals;
    short_series[0].values.pop_back();
    EXPECT_THROW(writer.Add(first, "run", short_series), std::invalid_argument);
    EXPECT_EQ(writer.Finish().demos, 1);
  }
  const TrainingDemos demos = ReadRobomimicHdf5(h5_path, 4);
  ASSERT_EQ(demos.goal_positions.size(), 5u * 6);
  for (int t = 0; t < 5; ++t) {
    EXPECT_FLOAT_EQ(demos.goal_positions[6 * t + 0], static_cast<float>(0.1 * t));
    EXPECT_FLOAT_EQ(demos.goal_positions[6 * t + 2], 0.03f);
    EXPECT_FLOAT_EQ(demos.goal_positions[6 * t + 3], -0.1f);
    EXPECT_FLOAT_EQ(demos.goal_positions[6 * t + 4], static_cast<float>(0.1 * t));
  }
  {
    RobomimicWriter writer(mixed_path);
    writer.Add(first, "with", goals);
    writer.Add(first, "without");
    writer.Finish();
  }
  EXPECT_TRUE(ReadRobomimicHdf5(mixed_path, 4).goal_positions.empty());
}

// Several files read as one dataset (DAgger: demonstrations plus relabelled rollouts):
// demos in file order with their samples offset, goal positions only if every file has them.
TEST(EpisodeDataset, SeveralFilesReadAsOneDatasetInFileOrder) {
  const std::string log_path = Temp("files_run.lcm"), a_path = Temp("files_a.h5"), b_path = Temp("files_b.h5");
  WriteRun(log_path);
  const EpisodeLog log = ReadEpisodes(log_path);
  std::vector<ObsSeries> goals = {{"goal_object_pos", 3, std::vector<double>(15, 0.5)},
                                  {"goal_destination_pos", 3, std::vector<double>(15, -0.5)}};
  {
    RobomimicWriter writer(a_path);
    writer.Add(log.episodes[0], "a", goals);
    writer.Finish();
  }
  {
    RobomimicWriter writer(b_path);
    writer.Add(log.episodes[0], "b", goals);
    writer.Add(log.episodes[0], "b");
    writer.Finish();
  }
  const TrainingDemos a = ReadRobomimicHdf5(a_path, 4), b = ReadRobomimicHdf5(b_path, 4);
  const TrainingDemos both = ReadRobomimicHdf5Files({a_path, b_path}, 4);
  ASSERT_EQ(both.demo_start.size(), 3u);
  EXPECT_EQ(both.demo_start[0], 0);
  EXPECT_EQ(both.demo_start[1], static_cast<int>(a.samples()));
  EXPECT_EQ(both.demo_start[2], static_cast<int>(a.samples()) + b.demo_start[1]);
  EXPECT_EQ(both.samples(), a.samples() + b.samples());
  std::vector<float> actions = a.actions;
  actions.insert(actions.end(), b.actions.begin(), b.actions.end());
  EXPECT_EQ(both.actions, actions);
  std::vector<uint8_t> images = a.images;
  images.insert(images.end(), b.images.begin(), b.images.end());
  EXPECT_EQ(both.images, images);
  EXPECT_TRUE(both.goal_positions.empty());  // b's second demo has none
  EXPECT_EQ(ReadRobomimicHdf5Files({a_path, a_path}, 4).goal_positions.size(), 2 * a.goal_positions.size());
  EXPECT_EQ(ReadRobomimicHdf5Files({a_path, b_path}, 4, 2).demo_start.size(), 2u);  // max_demos over all files
  EXPECT_THROW(ReadRobomimicHdf5Files({a_path, Temp("missing.h5")}, 4), std::runtime_error);
}

TEST(EpisodeDataset, ATruncatedLogConvertsWhatIsCompleteAndSaysWhere) {
  const std::string log_path = Temp("cut.lcm");
  WriteRun(log_path);
  const auto full = std::filesystem::file_size(log_path);
  std::filesystem::resize_file(log_path, full - 20);  // inside the last event
  const EpisodeLog log = ReadEpisodes(log_path);
  EXPECT_FALSE(log.summary.complete);
  EXPECT_LT(log.summary.bytes_read, static_cast<int64_t>(full - 20));
  ASSERT_EQ(log.episodes.size(), 2u);
  EXPECT_TRUE(log.episodes[0].ended);
  EXPECT_EQ(log.episodes[0].ticks.size(), 5u);
  EXPECT_FALSE(log.episodes[1].ended);
}

TEST(EpisodeDataset, AnotherDatasetsCountsAreMatchedPerTaskThenFilled) {
  const std::string log_path = Temp("counts.lcm"), h5_path = Temp("counts.h5");
  WriteRun(log_path);
  const EpisodeLog log = ReadEpisodes(log_path);
  EpisodeRecordLog bowl = log.episodes[0];
  bowl.task = "red_cube_in_bowl";
  WriteRobomimicHdf5(h5_path, {&log.episodes[0], &bowl, &log.episodes[0]}, {"a", "b", "c"});
  const std::map<std::string, int> counts = DemoCountsPerTask(h5_path);
  EXPECT_EQ(counts, (std::map<std::string, int>{{"red_cube_in_bowl", 1}, {"red_cube_on_plate", 2}}));

  const std::vector<std::string> tasks = {"red_cube_on_plate", "red_cube_in_bowl", "red_cube_on_plate", "stack",
                                          "red_cube_in_bowl",  "red_cube_on_plate"};
  EXPECT_EQ(MatchCounts(tasks, counts), (std::vector<size_t>{0, 1, 2}));
  // stack is 2 short of 3: the fill takes one spare of each other task in turn.
  EXPECT_EQ(MatchCounts(tasks, {{"stack", 3}, {"red_cube_in_bowl", 1}, {"red_cube_on_plate", 1}}),
            (std::vector<size_t>{0, 1, 2, 3, 4}));
  // Not enough episodes: everything of the capped tasks is kept, nothing else.
  EXPECT_EQ(MatchCounts(tasks, {{"stack", 5}, {"red_cube_in_bowl", 1}}), (std::vector<size_t>{1, 3, 4}));
  EXPECT_THROW(DemoCountsPerTask(Temp("missing.h5")), std::runtime_error);

  // The streaming writer gives the same file one episode at a time.
  RobomimicWriter writer(h5_path);
  writer.Add(bowl, "b");
  writer.Add(log.episodes[0], "a");
  const DatasetStats stats = writer.Finish();
  EXPECT_EQ(stats.demos, 2);
  EXPECT_EQ(stats.samples, 10);
  EXPECT_THROW(writer.Add(bowl, "b"), std::logic_error);
  EXPECT_EQ(DemoCountsPerTask(h5_path),
            (std::map<std::string, int>{{"red_cube_in_bowl", 1}, {"red_cube_on_plate", 1}}));
  EXPECT_EQ(ReadRobomimicHdf5(h5_path, 4).tasks, (std::vector<std::string>{"red_cube_in_bowl", "red_cube_on_plate"}));
  EXPECT_FALSE(std::filesystem::exists(h5_path + ".partial"));

  // A build that fails leaves the existing file alone and no partial file behind.
  {
    RobomimicWriter unfinished(h5_path);
    unfinished.Add(bowl, "b");
    EXPECT_TRUE(std::filesystem::exists(h5_path + ".partial"));
  }
  EXPECT_FALSE(std::filesystem::exists(h5_path + ".partial"));
  EXPECT_EQ(DemoCountsPerTask(h5_path).size(), 2u);
  // A file without data/total (written by hand, as an unfinished build would be) is refused.
  const std::string no_total = Temp("no_total.h5");
  {
    H5::H5File file(no_total, H5F_ACC_TRUNC);
    file.createGroup("data");
  }
  EXPECT_THROW(ReadRobomimicHdf5(no_total, 4), std::runtime_error);
}

TEST(EpisodeDataset, PicksAreSplitIntoEachInputsOwnPositions) {
  // Inputs 0 and 2 have episodes, input 1 none, input 3 two; picks in inputs 0 and 3 only.
  const std::vector<size_t> input_of = {0, 0, 0, 2, 3, 3};
  EXPECT_EQ(SplitByInput({0, 2, 5}, input_of, 4), (std::vector<std::vector<size_t>>{{0, 2}, {}, {}, {1}}));
  EXPECT_EQ(SplitByInput({3}, input_of, 4), (std::vector<std::vector<size_t>>{{}, {}, {0}, {}}));
  EXPECT_EQ(SplitByInput({}, input_of, 4), (std::vector<std::vector<size_t>>(4)));
  EXPECT_THROW(SplitByInput({6}, input_of, 4), std::invalid_argument);
  EXPECT_THROW(SplitByInput({0}, {1, 0}, 2), std::invalid_argument);
}

}  // namespace
}  // namespace ems::logger
