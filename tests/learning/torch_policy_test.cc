// Known-answer and contract tests of the LibTorch models, trainer and policy kinds.
#include <H5Cpp.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "learning/model_manifest.h"
#include "learning/observation_features.h"
#include "learning/policy.h"
#include "learning/temporal_ensemble.h"
#include "learning/torch/trainer.h"
#include "logger/episode_log.h"
#include "logger/hdf5_dataset.h"
#include "sim/task.h"
#include "tests/test_temp.h"

namespace ems::learning {
namespace {

// A model-file policy of `kind` from `dir`, executing `executable` actions of each chunk
// and keeping `redundant` more.
PolicyConfig ModelPolicy(const std::string& kind, int executable, int redundant, const std::string& dir) {
  PolicyConfig config;
  config.kind = kind;
  config.executable_actions = executable;
  config.redundant_actions = redundant;
  config.model_path = dir;
  return config;
}

std::string Temp(const std::string& name) {
  const std::string path = ems::testing::TempPath("torch_" + name);
  std::filesystem::remove_all(path);
  return path;
}

// Both camera views, uniformly filled: agentview with `agentview_value`, the wrist with `wrist_value`.
std::vector<CameraImage> Views(int size, uint8_t agentview_value, uint8_t wrist_value) {
  const size_t bytes = static_cast<size_t>(size) * size * 3;
  return {{"agentview", size, size, std::vector<uint8_t>(bytes, agentview_value)},
          {"eye_in_hand", size, size, std::vector<uint8_t>(bytes, wrist_value)}};
}

// The episode every policy here starts, and an observation of two uniform views.
const EpisodeInfo kEpisode = {1, "spatial", "red_cube_on_plate", "put the red cube on the plate", 0, 220};
Observation ViewsObservation(int size, uint8_t agentview_value, uint8_t wrist_value) {
  Observation observation;
  observation.images = Views(size, agentview_value, wrist_value);
  return observation;
}

// A valid 7-D chunk of `actions` predicted actions, `executable` of them executed.
void ExpectValidChunk(const ActionChunk& chunk, int actions, int executable) {
  EXPECT_EQ(chunk.num_actions(), actions);
  EXPECT_EQ(chunk.num_executable, executable);
  EXPECT_EQ(ValidateChunk(chunk, 7), "");
}

// A tiny dataset the network must fit: the action's first entry is +0.5 when the
// agentview is bright and -0.5 when it is dark; the gripper follows the finger state.
// `ee_offset_m` shifts the end-effector positions (another dataset, other proprio statistics).
// With `goals`, each tick also carries privileged goal positions: the goal object sits at
// x = 0.30 m when the agentview is bright and 0.10 m when dark, the destination at x = 0.5.
// `task` names the demos' task, and its instruction theirs.
std::string TinyDataset(double ee_offset_m = 0.0, bool goals = false, const std::string& task = "red_cube_on_plate") {
  const std::string path = Temp((goals                ? "tiny_goals"
                                 : ee_offset_m == 0.0 ? "tiny"
                                                      : "tiny_shifted") +
                                (task == "red_cube_on_plate" ? std::string() : "_" + task) + ".h5");
  std::vector<logger::EpisodeRecordLog> episodes(4);
  for (int e = 0; e < 4; ++e) {
    logger::EpisodeRecordLog& episode = episodes[e];
    episode.episode_id = e + 1;
    episode.task = task;
    episode.instruction = sim::FindTask(task).instruction;
    episode.ended = episode.success = true;
    for (int t = 0; t < 12; ++t) {
      logger::TickRecord tick;
      tick.tick = t;
      tick.view_names = {"agentview", "eye_in_hand"};
      tick.image_width = tick.image_height = 16;
      const bool bright = (t + e) % 2 == 0;
      tick.views_rgb = {std::vector<uint8_t>(16 * 16 * 3, bright ? 230 : 20), std::vector<uint8_t>(16 * 16 * 3, 128)};
      tick.ee_position_m[0] = 0.01 * t + ee_offset_m;
      tick.gripper_fingers_m[0] = tick.gripper_fingers_m[1] = t < 6 ? 0.04 : 0.01;
      tick.action[0] = bright ? 0.5f : -0.5f;
      tick.action[6] = t < 6 ? -1.0f : 1.0f;
      episode.ticks.push_back(tick);
    }
  }
  logger::RobomimicWriter writer(path);
  for (const auto& e : episodes) {
    std::vector<logger::ObsSeries> extra;
    if (goals) {
      extra = {{"goal_object_pos", 3, {}}, {"goal_destination_pos", 3, {}}};
      for (const logger::TickRecord& tick : e.ticks) {
        const bool bright = tick.views_rgb[0][0] > 128;
        extra[0].values.insert(extra[0].values.end(), {bright ? 0.30 : 0.10, 0.0, 0.02});
        extra[1].values.insert(extra[1].values.end(), {0.5, 0.0, 0.0});
      }
    }
    writer.Add(e, "tiny", extra);
  }
  writer.Finish();
  return path;
}

// A training of `system` on the tiny dataset (with the goal positions when `goals`) into a
// temporary folder of its own, for `epochs` epochs.
TrainConfig TinyTraining(const std::string& system, const std::string& name, int epochs, bool goals = false) {
  TrainConfig config;
  config.system = system;
  config.data_path = TinyDataset(0.0, goals);
  config.out_dir = Temp(name);
  config.epochs = epochs;
  return config;
}

// A trained one-epoch System 2 on 16 px views with FiLM and this patch size.
TrainConfig TrainedPatchS2(const std::string& name, int patch) {
  TrainConfig config = TinyTraining("s2", name, 1, true);
  config.image_size = 16;
  config.film = true;
  config.patch = patch;
  Train(config);
  return config;
}

// `config` again into its own folder, starting from the model in `init_dir`.
TrainConfig FineTuning(TrainConfig config, const std::string& name, const std::string& init_dir) {
  config.out_dir = Temp(name);
  config.init_dir = init_dir;
  return config;
}

// The two model folders answer `observation` with the same actions.
void ExpectSameActions(const std::string& a, const std::string& b, int executable, int redundant,
                       const Observation& observation) {
  std::vector<std::unique_ptr<Policy>> policies;
  for (const std::string& dir : {a, b}) {
    policies.push_back(MakePolicy(ModelPolicy("ems-model", executable, redundant, dir)));
    policies.back()->StartEpisode(kEpisode);
  }
  EXPECT_EQ(policies[0]->Infer(observation).values, policies[1]->Infer(observation).values);
}

// The slow-slot model in `dir` (5 executed + 1 redundant of 6 predicted) answers a 16 px
// observation with finite actions.
void ExpectFiniteSlowChunk(const std::string& dir) {
  auto policy = MakePolicy(ModelPolicy("ems-model", 5, 1, dir));
  policy->StartEpisode(kEpisode);
  const ActionChunk chunk = policy->Infer(ViewsObservation(16, 200, 90));
  ASSERT_EQ(chunk.values.size(), 6u * 7);
  for (const float v : chunk.values) EXPECT_TRUE(std::isfinite(v));
}

// The auxiliary goal-position head of a tiny training fits within 3 cm.
void ExpectGoalHeadLearnt(const TrainResult& result) {
  EXPECT_GE(result.goal_object_error_m, 0.0);
  EXPECT_LT(result.goal_object_error_m, 0.03);
}

// Train(config) must refuse with std::invalid_argument whose message contains `expected`.
void ExpectRefused(const TrainConfig& config, const std::string& expected) {
  try {
    Train(config);
    FAIL() << "expected std::invalid_argument containing: " << expected;
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
  }
}

// A System 1 fitted to the tiny dataset: 60 epochs, 16 px, no validation split.
TrainConfig TinyFit(const std::string& name) {
  TrainConfig config = TinyTraining("s1", name, 60);
  config.batch_size = 16;
  config.learning_rate = 3e-3;
  config.image_size = 16;
  config.validation_fraction = 0;
  return config;
}

TEST(Trainer, SystemOneFitsATinyDataset) {
  TrainConfig config = TinyFit("s1_fit");
  const TrainResult result = Train(config);
  EXPECT_LT(result.train_loss, 0.05) << "L1 on a 48-sample dataset with a visual cue";
  for (const char* file : {"model.pt", "manifest.json", "provenance.json", "checkpoint.pt", "progress.json"}) {
    EXPECT_TRUE(std::filesystem::exists(config.out_dir + "/" + file)) << file;
  }
  // The trained model behind the policy contract reproduces the cue.
  PolicyConfig policy_config;
  policy_config.kind = "ems-model";
  policy_config.model_path = config.out_dir;
  auto policy = MakePolicy(policy_config);
  EXPECT_TRUE(policy->needs_images());
  policy->StartEpisode(kEpisode);
  for (const bool bright : {true, false}) {
    Observation observation = ViewsObservation(16, bright ? 230 : 20, 128);
    observation.robot.finger_left_m = observation.robot.finger_right_m = 0.04;
    const ActionChunk chunk = policy->Infer(observation);
    ASSERT_EQ(chunk.num_actions(), 1);
    EXPECT_NEAR(chunk.values[0], bright ? 0.5 : -0.5, 0.15);
  }
}

// --target-shift 1: each observation learns the action of the tick after it. In the tiny
// dataset brightness alternates tick by tick, so the shifted model answers a bright view
// with the dark one's action (-0.5) and a dark view with +0.5, the unshifted model's cue
// the other way round; its manifest records the lead, which the fuser aligns by.
TEST(Trainer, ATargetShiftTeachesTheActionsAfterTheObservation) {
  TrainConfig config = TinyFit("s1_shift");
  config.target_shift = 1;
  const TrainResult result = Train(config);
  EXPECT_LT(result.train_loss, 0.05);
  EXPECT_EQ(ReadManifest(config.out_dir).action_lead, 1);
  auto policy = MakePolicy(ModelPolicy("ems-model", 1, 0, config.out_dir));
  policy->StartEpisode(kEpisode);
  for (const bool bright : {true, false}) {
    Observation observation = ViewsObservation(16, bright ? 230 : 20, 128);
    observation.robot.finger_left_m = observation.robot.finger_right_m = 0.04;
    EXPECT_NEAR(policy->Infer(observation).values[0], bright ? -0.5 : 0.5, 0.15) << "bright " << bright;
  }
  config.target_shift = kMaxActionLead + 1;
  config.out_dir = Temp("s1_shift_bad");
  ExpectRefused(config, "target_shift must be in 0..");
}

// --read-queue: a fine-tuning that adds the queued-action inputs starts as the model it
// came from (their weights zero: at learning rate 0 it answers as that model whatever the
// queue holds), normalises them by the data (the tiny demos' actions: entry 0 is +-0.5 in
// equal numbers, the gripper -1 for 6 ticks and +1 for 6), and a queue of the wrong width
// is refused.
TEST(Trainer, AModelThatReadsTheQueueStartsAsTheOneItWasTunedFrom) {
  TrainConfig base = TinyTraining("s1", "s1_queue_base", 1);
  base.image_size = 16;
  Train(base);
  TrainConfig config = FineTuning(base, "s1_queue", base.out_dir);
  config.target_shift = 1;
  config.read_queue = true;
  config.learning_rate = 0.0;
  config.validation_fraction = 0;
  Train(config);
  const ModelManifest manifest = ReadManifest(config.out_dir);
  EXPECT_EQ(manifest.action_lead, 1);
  EXPECT_EQ(manifest.queued_inputs, 1);
  ASSERT_EQ(manifest.proprio_mean.size(), static_cast<size_t>(kProprioDim + 7));
  EXPECT_EQ(std::vector<float>(manifest.proprio_mean.begin(), manifest.proprio_mean.begin() + kProprioDim),
            ReadManifest(base.out_dir).proprio_mean);
  EXPECT_NEAR(manifest.proprio_mean[kProprioDim + 0], 0.0, 1e-6);
  EXPECT_NEAR(manifest.proprio_std[kProprioDim + 0], 0.5, 0.01);
  EXPECT_NEAR(manifest.proprio_mean[kProprioDim + 6], 0.0, 1e-6);
  EXPECT_NEAR(manifest.proprio_std[kProprioDim + 6], 1.0, 0.02);
  auto before = MakePolicy(ModelPolicy("ems-model", 1, 0, base.out_dir));
  auto after = MakePolicy(ModelPolicy("ems-model", 1, 0, config.out_dir));
  EXPECT_EQ(after->queued_inputs(), 1);
  EXPECT_EQ(before->queued_inputs(), 0);
  before->StartEpisode(kEpisode);
  after->StartEpisode(kEpisode);
  Observation observation = ViewsObservation(16, 230, 128);
  const std::vector<float> reference = before->Infer(observation).values;
  for (const std::vector<float>& queue : {std::vector<float>{}, std::vector<float>{0.9f, 0, 0, 0, 0, 0, 1.0f},
                                          std::vector<float>{-0.7f, 0.2f, 0, 0, 0, 0, -1.0f}}) {
    observation.queued_actions = queue;
    const std::vector<float> values = after->Infer(observation).values;
    ASSERT_EQ(values.size(), reference.size());
    for (size_t i = 0; i < values.size(); ++i) EXPECT_NEAR(values[i], reference[i], 1e-5) << "entry " << i;
  }
  observation.queued_actions = {0.1f, 0.2f};
  EXPECT_THROW(after->Infer(observation), std::invalid_argument);
  TrainConfig unshifted = config;
  unshifted.target_shift = 0;
  unshifted.out_dir = Temp("s1_queue_bad");
  ExpectRefused(unshifted, "read_queue needs a target_shift >= 1");
}

// The tiny dataset for two arms (stack_bowls_two): three views (agentview, both wrists),
// the first arm's action as before, the second arm's first entry its negative; each
// arm's gripper entry follows its own fingers (closed: +1), and the second arm's fingers
// are the first's the other way round, so only its own proprio tells its gripper.
std::string TinyTwoArmDataset() {
  const std::string path = Temp("tiny_two_arms.h5");
  logger::RobomimicWriter writer(path);
  for (int e = 0; e < 4; ++e) {
    logger::EpisodeRecordLog episode;
    episode.episode_id = e + 1;
    episode.task = "stack_bowls_two";
    episode.instruction = sim::FindTask(episode.task).instruction;
    episode.ended = episode.success = true;
    for (int t = 0; t < 12; ++t) {
      logger::TickRecord tick;
      tick.tick = t;
      tick.view_names = {"agentview", "left_eye_in_hand", "right_eye_in_hand"};
      tick.image_width = tick.image_height = 16;
      const bool bright = (t + e) % 2 == 0;
      tick.views_rgb = {std::vector<uint8_t>(16 * 16 * 3, bright ? 230 : 20), std::vector<uint8_t>(16 * 16 * 3, 128),
                        std::vector<uint8_t>(16 * 16 * 3, 128)};
      tick.gripper_fingers_m[0] = tick.gripper_fingers_m[1] = t < 6 ? 0.04 : 0.01;
      tick.action[0] = bright ? 0.5f : -0.5f;
      tick.action[6] = t < 6 ? -1.0f : 1.0f;
      logger::ArmTick right;
      right.ee_position_m[1] = -0.44;
      right.gripper_fingers_m[0] = right.gripper_fingers_m[1] = t < 6 ? 0.01 : 0.04;
      right.action[0] = -tick.action[0];
      right.action[6] = -tick.action[6];
      tick.further_arms = {right};
      episode.ticks.push_back(tick);
    }
    writer.Add(episode, "tiny");
  }
  writer.Finish();
  return path;
}

// A model trained on two arms' demos acts for both: 14 entries per action, each arm's
// cue learnt (the second arm's the negative of the first's), each gripper from its own
// arm's proprio; an observation of one arm is refused.
TEST(Trainer, ATwoArmModelActsForBothArms) {
  TrainConfig config = TinyTraining("s1", "s1_two_arms", 60);
  config.data_path = TinyTwoArmDataset();
  config.batch_size = 16;
  config.learning_rate = 3e-3;
  config.image_size = 16;
  config.validation_fraction = 0;
  const TrainResult result = Train(config);
  EXPECT_LT(result.train_loss, 0.05);
  const ModelManifest manifest = ReadManifest(config.out_dir);
  EXPECT_EQ(manifest.action_dim, 14);
  EXPECT_EQ(manifest.views, (std::vector<std::string>{"agentview", "left_eye_in_hand", "right_eye_in_hand"}));
  EXPECT_EQ(manifest.proprio_mean.size(), 22u);
  EXPECT_EQ(manifest.model_config.at("inputs").at("num_views"), 3);

  std::unique_ptr<Policy> policy = MakePolicy(ModelPolicy("ems-model", 1, 0, config.out_dir));
  const sim::TaskSpec& task = sim::FindTask("stack_bowls_two");
  policy->StartEpisode({1, task.suite, task.name, task.instruction, 0, task.max_steps});
  for (const bool bright : {true, false}) {
    Observation observation;
    const size_t bytes = 16 * 16 * 3;
    observation.images = {{"agentview", 16, 16, std::vector<uint8_t>(bytes, bright ? 230 : 20)},
                          {"left_eye_in_hand", 16, 16, std::vector<uint8_t>(bytes, 128)},
                          {"right_eye_in_hand", 16, 16, std::vector<uint8_t>(bytes, 128)}};
    // The first arm open, the second closed when bright; the other way round when dark.
    observation.robot.finger_left_m = observation.robot.finger_right_m = bright ? 0.04 : 0.01;
    observation.further_arms.push_back(observation.robot);
    observation.further_arms[0].ee_position_m.y() = -0.44;
    observation.further_arms[0].finger_left_m = observation.further_arms[0].finger_right_m = bright ? 0.01 : 0.04;
    const ActionChunk chunk = policy->Infer(observation);
    ASSERT_EQ(chunk.action_dim, 14);
    ASSERT_EQ(chunk.values.size(), 14u);
    EXPECT_EQ(ValidateChunk(chunk, 14), "");
    EXPECT_NEAR(chunk.values[0], bright ? 0.5 : -0.5, 0.15);
    EXPECT_NEAR(chunk.values[7], bright ? -0.5 : 0.5, 0.15);
    EXPECT_LT(chunk.values[6] * (bright ? 1 : -1), -0.3) << "the first gripper follows the first arm's fingers";
    EXPECT_GT(chunk.values[13] * (bright ? 1 : -1), 0.3) << "the second gripper follows the second arm's fingers";
    if (!bright) {
      observation.further_arms.clear();
      EXPECT_THROW(policy->Infer(observation), std::invalid_argument);
    }
  }
  // A one-arm model does not start a two-arm training.
  TrainConfig from_one_arm = config;
  from_one_arm.out_dir = Temp("s1_two_arms_from_one");
  from_one_arm.epochs = 1;
  TrainConfig one_arm = TinyTraining("s1", "s1_one_arm_for_two", 1);
  one_arm.image_size = 16;
  Train(one_arm);
  from_one_arm.init_dir = one_arm.out_dir;
  ExpectRefused(from_one_arm, "its model_config is");
}

// A short System 1 training on the tiny dataset, into a fresh folder.
TrainConfig TinySystemOne(const std::string& name) {
  TrainConfig config = TinyTraining("s1", name, 2);
  config.image_size = 16;
  return config;
}

TEST(Trainer, ResumesFromItsCheckpoint) {
  TrainConfig config = TinySystemOne("s1_resume");
  Train(config);
  config.epochs = 3;
  config.resume = true;
  const TrainResult resumed = Train(config);
  EXPECT_EQ(resumed.epochs_done, 3);
  std::ifstream progress(config.out_dir + "/progress.json");
  EXPECT_NE(std::string(std::istreambuf_iterator<char>(progress), {}).find("\"epochs_done\": 3"), std::string::npos);
}

TEST(Trainer, SystemTwoPredictsAChunkWithARedundantAction) {
  TrainConfig config = TinyTraining("s2", "s2_smoke", 1);
  config.image_size = 16;
  Train(config);
  const ModelManifest manifest = ReadManifest(config.out_dir);
  EXPECT_EQ(manifest.chunk, 6);
  EXPECT_EQ(manifest.executable, 5);
  PolicyConfig policy_config = ModelPolicy("ems-model", 5, 1, config.out_dir);
  auto policy = MakePolicy(policy_config);
  policy->StartEpisode(kEpisode);
  Observation observation = ViewsObservation(128, 90, 90);
  const ActionChunk chunk = policy->Infer(observation);
  ExpectValidChunk(chunk, 6, 5);
}

TEST(Trainer, CosineScheduleHasKnownRates) {
  TrainConfig config;
  config.learning_rate = 1e-3;
  config.epochs = 4;
  EXPECT_DOUBLE_EQ(ScheduledLearningRate(config, 2), 1e-3);
  config.lr_schedule = "cosine";
  EXPECT_DOUBLE_EQ(ScheduledLearningRate(config, 0), 1e-3);
  EXPECT_DOUBLE_EQ(ScheduledLearningRate(config, 1), 1e-3 * (1 + std::sqrt(0.5)) / 2);
  EXPECT_DOUBLE_EQ(ScheduledLearningRate(config, 2), 5e-4);
  config.lr_schedule = "step";
  EXPECT_THROW(ScheduledLearningRate(config, 0), std::invalid_argument);
}

TEST(Trainer, WarmupCosineScheduleHasKnownRatesPerStep) {
  TrainConfig config;
  config.learning_rate = 1e-3;
  config.lr_schedule = "warmup-cosine";
  config.warmup_steps = 4;
  EXPECT_DOUBLE_EQ(StepLearningRate(config, 0, 100, 0), 1e-3 * 0.25 * 0.5 * (1 + std::cos(0.0)));
  EXPECT_DOUBLE_EQ(StepLearningRate(config, 1, 100, 0), 1e-3 * 0.5 * 0.5 * (1 + std::cos(M_PI * 0.01)));
  EXPECT_DOUBLE_EQ(StepLearningRate(config, 50, 100, 3), 5e-4);
  EXPECT_NEAR(StepLearningRate(config, 100, 100, 9), 0.0, 1e-18);
  // The per-epoch schedules ignore the step.
  config.lr_schedule = "cosine";
  config.epochs = 4;
  EXPECT_DOUBLE_EQ(StepLearningRate(config, 77, 100, 2), 5e-4);
}

// The S2 options of issue 11 train and load: FiLM, 10 predicted of which 5 + 1 are used,
// per-sample shifts and the normalised loss; the chunk sent has all 10 rows, 5 executable.
TEST(Trainer, SystemTwoWithFilmAndALongerPredictedChunk) {
  TrainConfig config = TinyTraining("s2", "s2_film", 1);
  config.image_size = 16;
  config.predicted = 10;
  config.film = true;
  config.augmentation = "sample";
  config.normalise_loss = true;
  config.lr_schedule = "warmup-cosine";
  Train(config);
  const ModelManifest manifest = ReadManifest(config.out_dir);
  EXPECT_EQ(manifest.chunk, 10);
  EXPECT_EQ(manifest.executable, 5);
  EXPECT_EQ(manifest.model_config.at("film"), true);
  PolicyConfig policy_config = ModelPolicy("ems-model", 5, 1, config.out_dir);
  auto policy = MakePolicy(policy_config);
  policy->StartEpisode(kEpisode);
  Observation observation = ViewsObservation(128, 90, 90);
  const ActionChunk chunk = policy->Infer(observation);
  EXPECT_EQ(chunk.num_actions(), 6);  // the slot's 5 executed + 1 redundant of the 10 predicted
  EXPECT_EQ(chunk.num_executable, 5);
  EXPECT_EQ(policy->description().substr(policy->description().find(", chunk")), ", chunk 5+1 of 10 predicted");
  // Without a slot's setting (ems serve) the whole prediction goes out.
  PolicyConfig served = ModelPolicy("ems-model", 0, 1, config.out_dir);
  auto whole = MakePolicy(served);
  whole->StartEpisode(kEpisode);
  EXPECT_EQ(whole->Infer(observation).num_actions(), 10);
  EXPECT_EQ(ValidateChunk(chunk, 7), "");
  config.predicted = 4;  // fewer than executable + redundant
  config.out_dir = Temp("s2_short");
  EXPECT_THROW(Train(config), std::invalid_argument);
}

// The model in `dir` (its manifest asks for temporal ensembling) executes one action per
// tick. On the first tick: row 0 of its chunk, the gripper as its sign. On the next (same
// views, the arm not moved): the step towards the mean of the targets of that chunk's
// rows 0-1 and the new row 0 (weights 1 and exp(-0.01)), the gripper their vote. Checked
// against the raw `chunk` rows of the same weights with the ensemble switched off,
// integrated from the observed TCP pose.
void ExpectEnsembleOfRawRows(const std::string& dir, const std::string& raw_name, int chunk) {
  const ModelManifest manifest = ReadManifest(dir);
  auto policy = MakePolicy(ModelPolicy("ems-model", 1, 0, dir));
  policy->StartEpisode(kEpisode);
  Observation observation = ViewsObservation(16, 120, 60);
  observation.robot.ee_position_m = Eigen::Vector3d(0.1, -0.05, 0.3);
  const Eigen::AngleAxisd down(M_PI, Eigen::Vector3d::UnitX());  // pointing down
  observation.robot.ee_orientation = Eigen::Quaterniond(down);
  observation.robot.ee_axis_angle_rad = down.axis() * down.angle();
  Eigen::Isometry3d tcp = Eigen::Isometry3d::Identity();
  tcp.translation() = observation.robot.ee_position_m;
  tcp.linear() = down.toRotationMatrix();
  const ActionChunk first = policy->Infer(observation);
  ExpectValidChunk(first, 1, 1);
  const std::string raw_dir = Temp(raw_name);
  std::filesystem::copy(dir, raw_dir);
  ModelManifest raw_manifest = manifest;
  raw_manifest.temporal_ensemble_decay = -1.0;
  WriteManifest(raw_manifest, raw_dir + "/manifest.json");
  auto raw_policy = MakePolicy(ModelPolicy("ems-model", 0, 0, raw_dir));  // no slot setting: the whole chunk
  raw_policy->StartEpisode(kEpisode);
  const ActionChunk raw = raw_policy->Infer(observation);
  ASSERT_EQ(raw.num_actions(), chunk);
  observation.tick = 1;
  const ActionChunk second = policy->Infer(observation);
  TemporalEnsemble expected(0.01);
  expected.Add(0, raw.values, {tcp});
  const std::vector<float> want = expected.Add(1, raw.values, {tcp});
  auto vote = [](float g) { return g > 0 ? 1.0 : g < 0 ? -1.0 : 0.0; };
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(first.values[i], i < 6 ? raw.Row(0)[i] : vote(raw.Row(0)[6]), 1e-5) << i;
    EXPECT_NEAR(second.values[i], want[i], 1e-5) << i;
  }
  // The gripper command is the weighted vote of row 1 and the new row 0.
  const double w = std::exp(-0.01);
  EXPECT_NEAR(second.values[6], (vote(raw.Row(1)[6]) + w * vote(raw.Row(0)[6])) / (1 + w), 1e-5);
}

// S1 with FiLM and 3 predicted actions executes one per tick: the temporal ensemble of
// the chunks that cover the tick (the first tick: its own row 0).
TEST(Trainer, SystemOneWithAShortChunkExecutesItsTemporalEnsemble) {
  TrainConfig config = TinySystemOne("s1_chunk");
  config.epochs = 1;
  config.predicted = 3;
  config.film = true;
  config.augmentation = "sample";
  Train(config);
  const ModelManifest manifest = ReadManifest(config.out_dir);
  EXPECT_EQ(manifest.chunk, 3);
  EXPECT_EQ(manifest.executable, 1);
  EXPECT_DOUBLE_EQ(manifest.temporal_ensemble_decay, 0.01);
  ExpectEnsembleOfRawRows(config.out_dir, "s1_chunk_raw", 3);
}

// An ACT-style fast system: the transformer (small: width 32, one layer) predicting 20
// actions, executing one per tick as the temporal ensemble of the chunks covering it.
TEST(Trainer, SystemTwoWithEnsembleIsAnActStyleFastSystem) {
  TrainConfig config = TinyTraining("s2", "s2_act", 1);
  config.image_size = 16;
  config.predicted = 20;
  config.ensemble = true;
  config.width = 32;
  config.layers = 1;
  Train(config);
  const ModelManifest manifest = ReadManifest(config.out_dir);
  EXPECT_EQ(manifest.system, "s2");
  EXPECT_EQ(manifest.chunk, 20);
  EXPECT_EQ(manifest.executable, 1);
  EXPECT_DOUBLE_EQ(manifest.temporal_ensemble_decay, 0.01);
  EXPECT_EQ(manifest.model_config["width"], 32);
  EXPECT_EQ(manifest.model_config["layers"], 1);
  ExpectEnsembleOfRawRows(config.out_dir, "s2_act_raw", 20);
  // Settings that make no ACT-style system are refused.
  TrainConfig bad = TinyTraining("s2", "s2_act_bad", 1);
  bad.ensemble = true;
  ExpectRefused(bad, "ensemble is for s2 with predicted >= 2");
  bad.predicted = 20;
  bad.width = 30;
  ExpectRefused(bad, "width must be a multiple of 4");
}

// Fine-tuning at learning rate 0 on another dataset must hand back the starting model
// unchanged: its weights and its normalisation, not the new data's.
TEST(Trainer, FineTuningStartsFromTheGivenModelAndItsNormalisation) {
  const TrainConfig base = TinySystemOne("s1_init_base");
  Train(base);

  TrainConfig tuned = base;
  tuned.data_path = TinyDataset(0.3);
  tuned.out_dir = Temp("s1_init_tuned");
  tuned.epochs = 1;
  tuned.learning_rate = 0.0;
  tuned.init_dir = base.out_dir;
  Train(tuned);
  const ModelManifest before = ReadManifest(base.out_dir), after = ReadManifest(tuned.out_dir);
  EXPECT_EQ(after.proprio_mean, before.proprio_mean);
  EXPECT_EQ(after.proprio_std, before.proprio_std);
  std::ifstream provenance_file(tuned.out_dir + "/provenance.json");
  const nlohmann::json provenance = nlohmann::json::parse(provenance_file);
  EXPECT_EQ(provenance.at("initialised_from").at("model"), base.out_dir);
  EXPECT_EQ(provenance.at("initialised_from").at("weights_fnv1a64"), FileHash(base.out_dir + "/model.pt"));

  Observation observation = ViewsObservation(16, 200, 90);
  observation.robot.ee_position_m[0] = 0.05;
  observation.robot.finger_left_m = observation.robot.finger_right_m = 0.03;
  ExpectSameActions(base.out_dir, tuned.out_dir, 1, 0, observation);

  // Resumed, the fine-tuning keeps that normalisation and its provenance.
  tuned.epochs = 2;
  tuned.resume = true;
  tuned.init_dir.clear();
  Train(tuned);
  EXPECT_EQ(ReadManifest(tuned.out_dir).proprio_mean, before.proprio_mean);
  std::ifstream resumed_provenance(tuned.out_dir + "/provenance.json");
  EXPECT_EQ(nlohmann::json::parse(resumed_provenance).at("initialised_from").at("model"), base.out_dir);

  // A model of another system is refused before any training.
  TrainConfig wrong = base;
  wrong.system = "s2";
  wrong.out_dir = Temp("s2_init_from_s1");
  wrong.init_dir = base.out_dir;
  ExpectRefused(wrong, "its system is s1, this training builds s2");
}

// A fine-tuning may predict a longer chunk than the model it starts from (System 2 from
// a System 1 of the same architecture): the saved actions keep their weights, the new
// ones start as copies of the last saved action, so with a zero learning rate the
// 4-action model answers the 2-action model's chunk with its last action repeated.
TEST(Trainer, FineTuningExtendsTheChunkByRepeatingTheLastAction) {
  TrainConfig base = TinySystemOne("s1_chunk2");
  base.predicted = 2;
  Train(base);
  TrainConfig longer = base;
  longer.out_dir = Temp("s1_chunk4_from_2");
  longer.predicted = 4;
  longer.epochs = 1;
  longer.learning_rate = 0.0;
  longer.init_dir = base.out_dir;
  Train(longer);
  EXPECT_EQ(ReadManifest(longer.out_dir).chunk, 4);
  EXPECT_EQ(ReadManifest(longer.out_dir).model_config.at("chunk"), 4);

  Observation observation = ViewsObservation(16, 200, 90);
  observation.robot.ee_position_m[0] = 0.05;
  observation.robot.finger_left_m = observation.robot.finger_right_m = 0.03;
  std::vector<std::vector<float>> chunks;
  for (const auto& [dir, executable] : {std::pair{base.out_dir, 2}, std::pair{longer.out_dir, 4}}) {
    PolicyConfig policy_config = ModelPolicy("ems-model", executable, 0, dir);
    std::unique_ptr<Policy> policy = MakePolicy(policy_config);
    policy->StartEpisode(kEpisode);
    chunks.push_back(policy->Infer(observation).values);
  }
  ASSERT_EQ(chunks[0].size(), 14u);
  ASSERT_EQ(chunks[1].size(), 28u);
  for (int i = 0; i < 14; ++i) EXPECT_FLOAT_EQ(chunks[1][i], chunks[0][i]) << i;
  for (int i = 14; i < 28; ++i) EXPECT_FLOAT_EQ(chunks[1][i], chunks[0][7 + i % 7]) << i;
  EXPECT_NE(chunks[0][0], chunks[0][7]);  // the two saved actions differ, so the copy is of the last

  // Another architecture is still refused.
  TrainConfig wider = longer;
  wider.out_dir = Temp("s1_wider_from_2");
  wider.channels = 16;
  ExpectRefused(wider, "its model_config is");
}

// A model of one suite may start a training on another (its words differ): the new
// vocabulary is both suites' words, the word embedding is remapped word by word, and a
// word the model never saw starts as its unknown word, so at learning rate 0 the new
// model reads every instruction, of either suite, as the old one did.
TEST(Trainer, FineTuningOnAnotherSuiteRemapsTheVocabulary) {
  const TrainConfig base = TinySystemOne("s1_vocab_spatial");
  Train(base);
  TrainConfig tuned = FineTuning(base, "s1_vocab_object", base.out_dir);
  tuned.data_path = TinyDataset(0.0, false, "pick_ketchup_into_basket");
  tuned.epochs = 1;
  tuned.learning_rate = 0.0;
  Train(tuned);
  const ModelManifest before = ReadManifest(base.out_dir), after = ReadManifest(tuned.out_dir);
  EXPECT_NE(after.vocabulary, before.vocabulary);
  EXPECT_NE(std::find(after.vocabulary.begin(), after.vocabulary.end(), "ketchup"), after.vocabulary.end());
  EXPECT_EQ(std::find(before.vocabulary.begin(), before.vocabulary.end(), "ketchup"), before.vocabulary.end());
  for (const std::string& word : before.vocabulary) {
    EXPECT_NE(std::find(after.vocabulary.begin(), after.vocabulary.end(), word), after.vocabulary.end()) << word;
  }
  EXPECT_EQ(after.model_config.at("inputs").at("vocabulary_size"), after.vocabulary.size() + 2);

  Observation observation = ViewsObservation(16, 200, 90);
  observation.robot.finger_left_m = observation.robot.finger_right_m = 0.03;
  for (const char* task : {"pick_ketchup_into_basket", "red_cube_on_plate"}) {
    const sim::TaskSpec& spec = sim::FindTask(task);
    std::vector<std::vector<float>> actions;
    for (const std::string& dir : {base.out_dir, tuned.out_dir}) {
      std::unique_ptr<Policy> policy = MakePolicy(ModelPolicy("ems-model", 1, 0, dir));
      policy->StartEpisode({1, spec.suite, spec.name, spec.instruction, 0, spec.max_steps});
      actions.push_back(policy->Infer(observation).values);
    }
    EXPECT_EQ(actions[0], actions[1]) << task;
  }

  // Resumed, the training keeps its vocabulary (the data's alone would not fit its weights).
  tuned.epochs = 2;
  tuned.resume = true;
  tuned.init_dir.clear();
  Train(tuned);
  EXPECT_EQ(ReadManifest(tuned.out_dir).vocabulary, after.vocabulary);
}

// The auxiliary goal-position head learns where the goal object is from the views: on
// the tiny dataset the object's place follows the agentview's brightness, which only the
// images show (the proprio does not), so a small error means the views were used.
TEST(Trainer, AuxiliaryHeadLearnsTheGoalPositionFromTheViews) {
  TrainConfig config = TinyTraining("s1", "s1_aux", 60, true);
  config.batch_size = 16;
  config.learning_rate = 3e-3;
  config.image_size = 16;
  config.validation_fraction = 0.5;  // demos 1 and 3 held out
  config.aux_weight = 1.0;
  const TrainResult result = Train(config);
  // Predicting the mean offset would miss by ~0.1 m (the object moves 0.2 m with the cue).
  EXPECT_GE(result.goal_object_error_m, 0.0);
  EXPECT_LT(result.goal_object_error_m, 0.03);
  EXPECT_EQ(ReadManifest(config.out_dir).model_config.at("aux_dim"), 6);
  std::ifstream provenance_file(config.out_dir + "/provenance.json");
  const nlohmann::json provenance = nlohmann::json::parse(provenance_file);
  EXPECT_EQ(provenance.at("trainer").at("aux_weight"), 1.0);
  EXPECT_DOUBLE_EQ(provenance.at("metrics").at("validation_goal_object_error_m").get<double>(),
                   result.goal_object_error_m);

  // A dataset without the goal positions is refused before training.
  TrainConfig without = config;
  without.data_path = TinyDataset();
  without.out_dir = Temp("s1_aux_no_goals");
  ExpectRefused(without, "obs/goal_object_pos");
}

// Fine-tuning may add the auxiliary head to a model trained without one: every other
// weight comes from the initial model, so at learning rate 0 it acts exactly as that one.
TEST(Trainer, FineTuningAddsAnAuxiliaryHeadAndKeepsTheInitialWeights) {
  const TrainConfig base = TrainedPatchS2("s2_aux_base", 4);
  TrainConfig tuned = FineTuning(base, "s2_aux_tuned", base.out_dir);
  tuned.aux_weight = 0.5;
  tuned.learning_rate = 0.0;
  Train(tuned);
  EXPECT_EQ(ReadManifest(base.out_dir).model_config.at("aux_dim"), 0);
  EXPECT_EQ(ReadManifest(tuned.out_dir).model_config.at("aux_dim"), 6);
  Observation observation = ViewsObservation(16, 200, 90);
  observation.robot.ee_position_m[0] = 0.05;
  ExpectSameActions(base.out_dir, tuned.out_dir, 5, 1, observation);
}

// Keypoint tokens: S2 with a keypoint token per view learns the view-only cue of the
// tiny dataset, records the branch in its manifest and acts through the registry; a
// fine-tune may add the branch to a model trained without it.
TEST(Trainer, SystemTwoWithKeypointTokensLearnsFromTheViews) {
  const TrainConfig base = TrainedPatchS2("s2_plain", 8);
  TrainConfig config = FineTuning(base, "s2_keypoints", base.out_dir);  // adds the branch
  config.keypoints = 8;
  config.epochs = 60;
  config.batch_size = 16;
  config.learning_rate = 3e-3;
  config.validation_fraction = 0.5;
  config.aux_weight = 1.0;
  ExpectGoalHeadLearnt(Train(config));
  EXPECT_EQ(ReadManifest(config.out_dir).model_config.at("keypoints"), 8);
  ExpectFiniteSlowChunk(config.out_dir);
}

// System 2 on System 1's keypoint CNN: its image tokens are the CNN's keypoints (one
// token each, and one per view); it learns the view-only cue of the tiny dataset, records
// the encoder in its manifest and acts through the registry. A patch-stem model cannot
// start it (another architecture).
TEST(Trainer, SystemTwoOnKeypointCnnTokensLearnsFromTheViews) {
  TrainConfig config = TinyTraining("s2", "s2_cnn_tokens", 60, true);
  config.encoder = "keypoint-cnn";
  config.channels = 8;
  config.keypoints = 8;
  config.film = true;
  config.batch_size = 16;
  config.learning_rate = 3e-3;
  config.image_size = 16;
  config.validation_fraction = 0.5;
  config.aux_weight = 1.0;
  ExpectGoalHeadLearnt(Train(config));
  const nlohmann::json model_config = ReadManifest(config.out_dir).model_config;
  EXPECT_EQ(model_config.at("encoder"), "keypoint-cnn");
  EXPECT_EQ(model_config.at("cnn_channels"), 8);
  EXPECT_EQ(model_config.at("keypoints"), 8);
  ExpectFiniteSlowChunk(config.out_dir);

  const TrainConfig patches = TrainedPatchS2("s2_cnn_tokens_patches", 4);
  ExpectRefused(FineTuning(config, "s2_cnn_tokens_from_patches", patches.out_dir), "model_config");
}

// System 1's CNN width and keypoint count are training options, recorded in the manifest.
TEST(Trainer, SystemOneCnnWidthAndKeypointsAreOptions) {
  TrainConfig config = TinyTraining("s1", "s1_narrow", 1);
  config.image_size = 16;
  config.channels = 8;
  config.keypoints = 4;
  Train(config);
  const nlohmann::json model_config = ReadManifest(config.out_dir).model_config;
  EXPECT_EQ(model_config.at("channels"), 8);
  EXPECT_EQ(model_config.at("keypoints"), 4);
  PolicyConfig policy_config = ModelPolicy("ems-model", 1, 0, config.out_dir);
  auto policy = MakePolicy(policy_config);
  policy->StartEpisode(kEpisode);
  Observation observation = ViewsObservation(16, 200, 90);
  EXPECT_EQ(policy->Infer(observation).values.size(), 7u);
}

TEST(ModelFiles, MissingOrMismatchedModelsAreClearErrors) {
  PolicyConfig config = ModelPolicy("ems-model", 1, 0, "/nonexistent/model");
  try {
    MakePolicy(config);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(), "model manifest /nonexistent/model/manifest.json is missing");
  }
  const std::string dir = Temp("bad_manifest");
  std::filesystem::create_directories(dir);
  ModelManifest manifest;
  manifest.system = "s1";
  manifest.action_dim = 9;
  WriteManifest(manifest, dir + "/manifest.json");
  std::ofstream(dir + "/model.pt") << "x";
  try {
    ReadManifest(dir);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("action_dim is 9, an arm takes 7 (two arms 14)"), std::string::npos)
        << error.what();
  }
  manifest.action_dim = 7;
  manifest.action_lead = -2;
  WriteManifest(manifest, dir + "/manifest.json");
  try {
    ReadManifest(dir);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("action_lead is -2, expected 0..20 ticks"), std::string::npos)
        << error.what();
  }
}

// A module exported from PyTorch (Debian's python3-torch) runs in either slot.
TEST(TorchScriptPolicy, AForeignModuleRunsInEitherSlot) {
  for (const int chunk : {1, 6}) {
    const std::string dir = Temp("torchscript_" + std::to_string(chunk));
    const std::string command = "/usr/bin/python3 " + std::string(EMS_SOURCE_DIR) +
                                "/tests/fixtures/make_torchscript_policy.py " + dir + " " + std::to_string(chunk);
    ASSERT_EQ(std::system(command.c_str()), 0) << "needs Debian's python3-torch: " << command;
    PolicyConfig config = ModelPolicy("torchscript", chunk == 1 ? 1 : 5, chunk == 1 ? 0 : 1, dir);
    auto policy = MakePolicy(config);
    policy->StartEpisode(kEpisode);
    Observation observation = ViewsObservation(128, 0, 0);
    const ActionChunk out = policy->Infer(observation);
    ASSERT_EQ(out.num_actions(), chunk);
    // Dark images and zero proprio: the fixture outputs tanh(bias) + tanh of the weighted
    // normalised proprio; entry 6 is tanh(1 + 0.01 * sum(features)).
    EXPECT_NEAR(out.values[0], std::tanh(0.1 + 0.01 * 2.0), 0.02);  // rotation columns of identity add 2 x 0.01
    EXPECT_EQ(ValidateChunk(out, 7), "");
  }
}

}  // namespace
}  // namespace ems::learning
