#include "learning/action_fuser.h"

#include <cmath>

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

// A chunk whose row r has motion entries r / 10 and gripper `gripper`, all executable.
ActionChunk RampChunk(int rows, float gripper) {
  ActionChunk chunk = Chunk(rows, rows, 0.0f, gripper);
  for (int r = 0; r < rows; ++r) {
    for (int i = 0; i < 6; ++i) chunk.values[r * 7 + i] = 0.1f * r;
  }
  return chunk;
}

// One slow decision on a deferred-delivery fuser; returns its id.
int64_t SlowDecision(ActionFuser& fuser, const ActionChunk& chunk) {
  const int64_t id = fuser.OpenDecision();
  EXPECT_TRUE(fuser.OnDecision(id, kSystemSlow));
  EXPECT_EQ(fuser.OnChunk(id, kSystemSlow, chunk), "");
  return id;
}

FuserConfig Deferred(OverlapMerge overlap) {
  FuserConfig config;
  config.deferred_delivery = true;
  config.overlap = overlap;
  return config;
}

TEST(ActionFuserDeferred, CompletedDecisionWaitsForDeliveryAndDropsItsStaleActions) {
  ActionFuser fuser(Deferred(OverlapMerge::kIncoming));
  fuser.StartEpisode();
  const int64_t id = SlowDecision(fuser, RampChunk(8, 1.0f));
  EXPECT_FALSE(fuser.HasAction());  // computed, not yet delivered in modelled time
  ASSERT_TRUE(fuser.HasDelivery());
  const DeliveryCounts counts = fuser.Deliver(3);  // delivered 3 ticks after its observation
  EXPECT_EQ(counts.stale, 3);
  EXPECT_EQ(counts.superseded, 0);
  EXPECT_EQ(counts.merged, 0);
  EXPECT_FALSE(fuser.HasDelivery());
  const std::vector<ExecutableAction> run = Drain(fuser);
  ASSERT_EQ(run.size(), 5u);
  for (size_t j = 0; j < run.size(); ++j) {
    EXPECT_FLOAT_EQ(run[j].action[0], 0.1f * (3 + j)) << "row " << j;  // rows 3..7, in order
    EXPECT_EQ(run[j].source, kSystemSlow);
    EXPECT_EQ(run[j].decision_id, id);
  }
}

TEST(ActionFuserDeferred, AChunkShorterThanItsLatencyIsDroppedWhole) {
  ActionFuser fuser(Deferred(OverlapMerge::kIncoming));
  fuser.StartEpisode();
  SlowDecision(fuser, RampChunk(2, 1.0f));
  const DeliveryCounts counts = fuser.Deliver(3);
  EXPECT_EQ(counts.stale, 2);
  EXPECT_FALSE(fuser.HasAction());
  EXPECT_FALSE(fuser.HasDelivery());
}

TEST(ActionFuserDeferred, IncomingSupersedesWhatTheQueueStillHolds) {
  ActionFuser fuser(Deferred(OverlapMerge::kIncoming));
  fuser.StartEpisode();
  SlowDecision(fuser, Chunk(5, 5, 0.5f, 1.0f));
  fuser.Deliver(0);
  fuser.Pop();
  fuser.Pop();  // 3 left when the next decision is delivered
  const int64_t next = SlowDecision(fuser, RampChunk(6, -1.0f));
  EXPECT_EQ(fuser.queue_size(), 3u);  // the old queue runs on until delivery
  const DeliveryCounts counts = fuser.Deliver(1);
  EXPECT_EQ(counts.stale, 1);
  EXPECT_EQ(counts.superseded, 3);
  const std::vector<ExecutableAction> run = Drain(fuser);
  ASSERT_EQ(run.size(), 5u);
  EXPECT_FLOAT_EQ(run[0].action[0], 0.1f);
  EXPECT_EQ(run[0].decision_id, next);
  EXPECT_FLOAT_EQ(run[0].action[6], -1.0f);
}

// A model with an action lead of 3 (trained with --target-shift 3) delivered 2 ticks
// after its observation: its first action is for the tick after next, so the queue's
// next action runs first and the chunk follows it whole.
TEST(ActionFuserDeferred, AChunkThatLeadsItsObservationRunsAfterTheQueuedActionsBeforeIt) {
  ActionFuser fuser(Deferred(OverlapMerge::kLinear));
  fuser.StartEpisode();
  SlowDecision(fuser, Chunk(5, 5, 0.9f, 1.0f));
  fuser.Deliver(0);
  fuser.Pop();
  fuser.Pop();  // 3 old actions left
  const int64_t next = SlowDecision(fuser, RampChunk(4, -1.0f));
  const DeliveryCounts counts = fuser.Deliver(2 - 3);
  EXPECT_EQ(counts.stale, 0);
  EXPECT_EQ(counts.early, 0);
  EXPECT_EQ(counts.merged, 2);  // the old queue's last two meet the chunk's first two
  EXPECT_EQ(counts.superseded, 0);
  const std::vector<ExecutableAction> run = Drain(fuser);
  ASSERT_EQ(run.size(), 5u);  // 1 old ahead, then the 4 new
  EXPECT_FLOAT_EQ(run[0].action[0], 0.9f);
  EXPECT_EQ(run[0].decision_id, 1);
  EXPECT_EQ(run[0].source, kSystemSlow);
  // Incoming weights 1/3 and 2/3: 0.9 * 2/3 + 0 and 0.9 * 1/3 + 0.1 * 2/3.
  EXPECT_FLOAT_EQ(run[1].action[0], 0.6f);
  EXPECT_FLOAT_EQ(run[2].action[0], 0.3f + 0.2f / 3.0f);
  EXPECT_EQ(run[1].source, kSourceFused);
  EXPECT_FLOAT_EQ(run[3].action[0], 0.2f);
  EXPECT_EQ(run[3].decision_id, next);
  EXPECT_FLOAT_EQ(run[4].action[0], 0.3f);
}

TEST(ActionFuserDeferred, AChunkLeadingPastTheQueuesEndCountsTheGap) {
  ActionFuser fuser(Deferred(OverlapMerge::kIncoming));
  fuser.StartEpisode();
  SlowDecision(fuser, Chunk(2, 2, 0.9f, 1.0f));
  fuser.Deliver(0);
  fuser.Pop();  // 1 old action left, the chunk is for 3 ticks from now
  SlowDecision(fuser, RampChunk(3, 1.0f));
  const DeliveryCounts counts = fuser.Deliver(-3);
  EXPECT_EQ(counts.stale, 0);
  EXPECT_EQ(counts.early, 2);
  EXPECT_EQ(counts.superseded, 0);
  const std::vector<ExecutableAction> run = Drain(fuser);
  ASSERT_EQ(run.size(), 4u);
  EXPECT_FLOAT_EQ(run[0].action[0], 0.9f);
  EXPECT_FLOAT_EQ(run[1].action[0], 0.0f);
  EXPECT_FLOAT_EQ(run[3].action[0], 0.2f);
}

TEST(ActionFuserDeferred, LinearOverlapRampsFromTheOldToTheNewAndTakesTheNewGripper) {
  ActionFuser fuser(Deferred(OverlapMerge::kLinear));
  fuser.StartEpisode();
  SlowDecision(fuser, Chunk(5, 5, 0.9f, 1.0f));
  fuser.Deliver(0);
  fuser.Pop();
  fuser.Pop();
  fuser.Pop();  // 2 old actions (motion 0.9, gripper closed) overlap the new chunk
  SlowDecision(fuser, Chunk(4, 4, 0.0f, -1.0f));
  const DeliveryCounts counts = fuser.Deliver(0);
  EXPECT_EQ(counts.merged, 2);
  EXPECT_EQ(counts.superseded, 0);
  const std::vector<ExecutableAction> run = Drain(fuser);
  ASSERT_EQ(run.size(), 4u);
  // Incoming weights 1/3 and 2/3 over the two overlapping ticks: 0.9 * 2/3, 0.9 * 1/3.
  EXPECT_FLOAT_EQ(run[0].action[0], 0.6f);
  EXPECT_FLOAT_EQ(run[1].action[5], 0.3f);
  EXPECT_FLOAT_EQ(run[0].action[6], -1.0f);
  EXPECT_FLOAT_EQ(run[1].action[6], -1.0f);
  EXPECT_EQ(run[0].source, kSourceFused);
  EXPECT_EQ(run[1].source, kSourceFused);
  EXPECT_EQ(run[2].source, kSystemSlow);
  EXPECT_FLOAT_EQ(run[2].action[0], 0.0f);
}

TEST(ActionFuserDeferred, ExponentialOverlapUsesActsWeights) {
  FuserConfig config = Deferred(OverlapMerge::kExponential);
  config.ensemble_k = std::log(3.0);  // the newer prediction weighs 1/3 of the older: 1/4 of the blend
  ActionFuser fuser(config);
  fuser.StartEpisode();
  SlowDecision(fuser, Chunk(2, 2, 0.8f, 1.0f));
  fuser.Deliver(0);
  SlowDecision(fuser, Chunk(3, 3, 0.4f, 1.0f));
  const DeliveryCounts counts = fuser.Deliver(0);
  EXPECT_EQ(counts.merged, 2);
  const std::vector<ExecutableAction> run = Drain(fuser);
  ASSERT_EQ(run.size(), 3u);
  EXPECT_NEAR(run[0].action[0], 0.7f, 1e-6);  // 0.75 * 0.8 + 0.25 * 0.4
  EXPECT_NEAR(run[1].action[2], 0.7f, 1e-6);
  EXPECT_FLOAT_EQ(run[2].action[0], 0.4f);
}

TEST(ActionFuserDeferred, OverlapNamesRoundTripAndAnUnknownOneIsRefused) {
  for (const OverlapMerge merge : {OverlapMerge::kIncoming, OverlapMerge::kLinear, OverlapMerge::kExponential}) {
    EXPECT_EQ(ParseOverlapMerge(OverlapMergeName(merge)), merge);
  }
  EXPECT_THROW(ParseOverlapMerge("average"), std::invalid_argument);
}

}  // namespace
}  // namespace ems::learning
