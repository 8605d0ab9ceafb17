#include "learning/action_fuser.h"

#include <gtest/gtest.h>

namespace ems::learning {
namespace {

// A chunk of `rows` actions whose motion entries are `motion` and gripper `gripper`.
ActionChunk Chunk(int rows, int executable, float motion, float gripper) {
  ActionChunk chunk;
  chunk.action_dim = 7;
  chunk.num_executable = executable;
  for (int r = 0; r < rows; ++r) {
    for (int i = 0; i < 6; ++i) chunk.values.push_back(motion);
    chunk.values.push_back(gripper);
  }
  return chunk;
}

std::vector<ExecutableAction> Drain(ActionFuser& fuser) {
  std::vector<ExecutableAction> out;
  while (fuser.HasAction()) out.push_back(fuser.Pop());
  return out;
}

TEST(ActionFuser, SlowToFastAveragesMotionAndTakesTheFastGripper) {
  ActionFuser fuser;
  fuser.StartEpisode();
  int64_t id = fuser.OpenDecision();
  ASSERT_TRUE(fuser.OnDecision(id, kSystemSlow));
  // Slow: 2 executed + 1 redundant, gripper closed (+1).
  ASSERT_EQ(fuser.OnChunk(id, kSystemSlow, Chunk(3, 2, 0.4f, 1.0f)), "");
  ASSERT_EQ(Drain(fuser).size(), 2u);
  id = fuser.OpenDecision();
  ASSERT_TRUE(fuser.OnDecision(id, kSystemFast));
  // Fast wants the gripper open (-1): the handoff opens it, motion is the mean.
  ASSERT_EQ(fuser.OnChunk(id, kSystemFast, Chunk(1, 1, 0.0f, -1.0f)), "");
  const std::vector<ExecutableAction> fused = Drain(fuser);
  ASSERT_EQ(fused.size(), 1u);
  EXPECT_EQ(fused[0].source, kSourceFused);
  for (int i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(fused[0].action[i], 0.2f);
  EXPECT_FLOAT_EQ(fused[0].action[6], -1.0f);
}

TEST(ActionFuser, FastToSlowAveragesMotionAndTakesTheSlowGripper) {
  ActionFuser fuser;
  fuser.StartEpisode();
  int64_t id = fuser.OpenDecision();
  ASSERT_TRUE(fuser.OnDecision(id, kSystemFast));
  ASSERT_EQ(fuser.OnChunk(id, kSystemFast, Chunk(1, 1, 0.0f, -1.0f)), "");
  Drain(fuser);
  id = fuser.OpenDecision();
  ASSERT_TRUE(fuser.OnDecision(id, kSystemSlow));
  ASSERT_EQ(fuser.OnChunk(id, kSystemSlow, Chunk(3, 2, 0.6f, 1.0f)), "");
  ASSERT_EQ(fuser.OnChunk(id, kSystemFast, Chunk(1, 1, 0.2f, -1.0f)), "");
  const std::vector<ExecutableAction> actions = Drain(fuser);
  ASSERT_EQ(actions.size(), 2u);
  EXPECT_EQ(actions[0].source, kSourceFused);
  for (int i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(actions[0].action[i], 0.4f);
  EXPECT_FLOAT_EQ(actions[0].action[6], 1.0f);  // never the half-closed 0
  EXPECT_EQ(actions[1].source, kSystemSlow);
  EXPECT_FLOAT_EQ(actions[1].action[0], 0.6f);
}

TEST(ActionFuser, DualArmKeepsEachArmsIncomingGripper) {
  FuserConfig config;
  config.action_dim = 14;
  ActionFuser fuser(config);
  fuser.StartEpisode();
  ActionChunk slow;
  slow.action_dim = 14;
  slow.num_executable = 1;
  slow.values.assign(28, 1.0f);
  ActionChunk fast;
  fast.action_dim = 14;
  fast.num_executable = 1;
  fast.values.assign(14, -1.0f);
  int64_t id = fuser.OpenDecision();
  ASSERT_TRUE(fuser.OnDecision(id, kSystemSlow));
  ASSERT_EQ(fuser.OnChunk(id, kSystemSlow, slow), "");
  Drain(fuser);
  id = fuser.OpenDecision();
  ASSERT_TRUE(fuser.OnDecision(id, kSystemFast));
  ASSERT_EQ(fuser.OnChunk(id, kSystemFast, fast), "");
  const std::vector<ExecutableAction> fused = Drain(fuser);
  ASSERT_EQ(fused.size(), 1u);
  for (int i = 0; i < 14; ++i) EXPECT_FLOAT_EQ(fused[0].action[i], (i == 6 || i == 13) ? -1.0f : 0.0f) << i;
}

}  // namespace
}  // namespace ems::learning
