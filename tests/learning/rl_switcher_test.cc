// The learned switcher kinds of the registry: model folders load and decide (with
// Q-values and the state they used), broken folders are clear errors, and the online
// DQN switcher learns from episode ends, checkpoints and resumes.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "learning/rl/online_dqn.h"
#include "learning/rl/switcher_model.h"
#include "learning/switcher.h"
#include "tests/test_temp.h"

namespace ems::learning {
namespace {

std::string FreshDir(const std::string& name) {
  const std::string dir = ems::testing::TempPath("rl_switcher_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

SwitchInput Input(int tick, int8_t previous) {
  SwitchInput input;
  input.tick = tick;
  input.max_steps = 220;
  input.previous_system = previous;
  input.state.ee_position_m = Eigen::Vector3d(0.1, 0.0, 1.0);
  return input;
}

std::string WriteModel(const std::string& name, const std::string& algorithm) {
  const std::string dir = FreshDir(name);
  rl::SwitcherManifest manifest;
  manifest.algorithm = algorithm;
  if (algorithm == "dqn") {
    rl::DqnLearner learner(rl::kSwitcherStateDim, rl::DqnConfig());
    manifest.config = rl::ToJson(learner.config());
    rl::WriteSwitcherModel(dir, manifest, learner.WeightsJson());
  } else {
    rl::IqlLearner learner(rl::kSwitcherStateDim, rl::IqlConfig());
    manifest.config = rl::ToJson(learner.config());
    rl::WriteSwitcherModel(dir, manifest, learner.WeightsJson());
  }
  return dir;
}

std::string ErrorOf(const SwitcherConfig& config) {
  try {
    MakeSwitcher(config);
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "";
}

TEST(LearnedSwitchers, EveryRegisteredKindMakesADecision) {
  const std::string dqn = WriteModel("every_dqn", "dqn"), iql = WriteModel("every_iql", "iql");
  for (const SwitcherKind& kind : SwitcherKinds()) {
    SwitcherConfig config;
    config.kind = kind.name;
    if (kind.name == "dqn") config.model_dir = dqn;
    if (kind.name == "iql") config.model_dir = iql;
    auto switcher = MakeSwitcher(config);
    switcher->StartEpisode();
    const SwitchOutput out = switcher->Decide(Input(0, kSystemNone));
    EXPECT_TRUE(out.system == kSystemFast || out.system == kSystemSlow) << kind.name;
    if (kind.name == "dqn" || kind.name == "iql") {
      EXPECT_EQ(out.q_values.size(), 2u) << kind.name;
      EXPECT_EQ(out.state.size(), static_cast<size_t>(rl::kSwitcherStateDim)) << kind.name;
      const SwitchOutput again = switcher->Decide(Input(0, kSystemNone));
      EXPECT_EQ(out.q_values, again.q_values) << kind.name << ": evaluation must be deterministic";
    }
  }
}

// slow_bias moves the decision exactly where the slow score, shifted by it, crosses the
// fast one: for DQN its Q-values (reported unshifted), for IQL its policy logits.
TEST(LearnedSwitchers, SlowBiasShiftsTheSlowScoreBeforeTheArgmax) {
  for (const std::string algorithm : {"dqn", "iql"}) {
    const std::string dir = WriteModel("bias_" + algorithm, algorithm);
    rl::IqlLearner iql(rl::kSwitcherStateDim, rl::IqlConfig());
    if (algorithm == "iql") iql.LoadWeightsJson(rl::ReadJsonFile(dir + "/weights.json"));
    SwitcherConfig config;
    config.kind = algorithm;
    config.model_dir = dir;
    const SwitchInput input = Input(10, kSystemFast);
    const SwitchOutput plain = MakeSwitcher(config)->Decide(input);
    // (the output's state and Q-values are floats: 1e-3 is far above their rounding)
    const rl::Vector state = Eigen::Map<const Eigen::VectorXf>(plain.state.data(), plain.state.size()).cast<double>();
    const rl::Vector q = Eigen::Map<const Eigen::VectorXf>(plain.q_values.data(), plain.q_values.size()).cast<double>();
    const rl::Vector scores = algorithm == "dqn" ? q : iql.ActionScores(state);
    const double crossing = scores(0) - scores(1);  // slow wins once the bias exceeds this
    for (const double offset : {-1e-3, 1e-3}) {
      config.slow_bias = crossing + offset;
      const SwitchOutput out = MakeSwitcher(config)->Decide(input);
      EXPECT_EQ(out.system, offset > 0 ? kSystemSlow : kSystemFast) << algorithm << " bias " << config.slow_bias;
      EXPECT_EQ(out.q_values, plain.q_values) << algorithm << ": the reported Q-values are the model's own";
    }
  }
  // A bias calibrated into the manifest acts the same, and the experiment's adds to it.
  const std::string dir = WriteModel("bias_manifest", "dqn");
  SwitcherConfig calibrated;
  calibrated.kind = "dqn";
  calibrated.model_dir = dir;
  const SwitchOutput plain = MakeSwitcher(calibrated)->Decide(Input(10, kSystemFast));
  const double crossing = plain.q_values[0] - plain.q_values[1];
  nlohmann::json manifest = rl::ReadJsonFile(dir + "/manifest.json");
  manifest["slow_bias"] = crossing + 1e-3;
  rl::WriteJsonFile(dir + "/manifest.json", manifest);
  EXPECT_EQ(rl::ReadSwitcherManifest(dir, "dqn").slow_bias, crossing + 1e-3);
  EXPECT_EQ(MakeSwitcher(calibrated)->Decide(Input(10, kSystemFast)).system, kSystemSlow);
  calibrated.slow_bias = -2e-3;
  EXPECT_EQ(MakeSwitcher(calibrated)->Decide(Input(10, kSystemFast)).system, kSystemFast);
  manifest["slow_bias"] = "high";
  rl::WriteJsonFile(dir + "/manifest.json", manifest);
  EXPECT_NE(ErrorOf(calibrated).find("manifest.json"), std::string::npos) << ErrorOf(calibrated);

  SwitcherConfig config;
  config.kind = "every-k";
  config.slow_bias = 0.5;
  EXPECT_NE(ErrorOf(config).find("kind 'every-k' has none"), std::string::npos) << ErrorOf(config);
  config.kind = "dqn";
  config.model_dir = WriteModel("bias_nan", "dqn");
  config.slow_bias = std::nan("");
  EXPECT_NE(ErrorOf(config).find("slow_bias must be a finite number"), std::string::npos) << ErrorOf(config);
}

TEST(LearnedSwitchers, MissingOrMismatchedModelIsAClearError) {
  SwitcherConfig config;
  config.kind = "dqn";
  EXPECT_NE(ErrorOf(config).find("needs a model folder"), std::string::npos) << ErrorOf(config);
  config.model_dir = FreshDir("empty");
  EXPECT_NE(ErrorOf(config).find("no " + config.model_dir + "/manifest.json"), std::string::npos) << ErrorOf(config);
  config.model_dir = WriteModel("iql_as_dqn", "iql");
  EXPECT_NE(ErrorOf(config).find("algorithm 'iql', but the switcher kind is 'dqn'"), std::string::npos)
      << ErrorOf(config);
  // A feature list of another build.
  config.model_dir = WriteModel("features", "dqn");
  nlohmann::json manifest = rl::ReadJsonFile(config.model_dir + "/manifest.json");
  manifest["state"]["features"][0] = "ee_position_x";
  rl::WriteJsonFile(config.model_dir + "/manifest.json", manifest);
  EXPECT_NE(ErrorOf(config).find("are not a switcher state of this build"), std::string::npos) << ErrorOf(config);
  // Weights of another architecture than the manifest's config.
  config.model_dir = WriteModel("weights", "dqn");
  manifest = rl::ReadJsonFile(config.model_dir + "/manifest.json");
  manifest["config"]["hidden"] = {32};
  rl::WriteJsonFile(config.model_dir + "/manifest.json", manifest);
  EXPECT_NE(ErrorOf(config).find("weights.json does not match"), std::string::npos) << ErrorOf(config);
  std::filesystem::remove(config.model_dir + "/weights.json");
  EXPECT_NE(ErrorOf(config).find("is missing"), std::string::npos) << ErrorOf(config);
}

// An episode of decisions every 5 ticks; success when the switcher chose slow at the
// first boundary (a bandit the online learner can solve from episode outcomes).
SwitchEpisodeEnd PlayEpisode(Switcher& switcher, int* first_choice) {
  switcher.StartEpisode();
  const int steps = 30;
  int8_t previous = kSystemNone;
  for (int tick = 0; tick < steps; tick += 5) {
    const SwitchOutput out = switcher.Decide(Input(tick, previous));
    if (tick == 0) *first_choice = out.system;
    previous = out.system;
  }
  SwitchEpisodeEnd end;
  end.steps = steps;
  end.success = *first_choice == kSystemSlow;
  end.reason = end.success ? "success" : "timeout";
  end.task = "probe";
  end.last = Input(steps, previous);
  return end;
}

TEST(OnlineDqnSwitcher, LearnsFromEpisodeOutcomesCheckpointsAndResumes) {
  const std::string dir = FreshDir("online");
  rl::OnlineDqnSettings settings;
  settings.dqn.learning_starts = 12;
  settings.dqn.batch_size = 32;
  settings.dqn.learning_rate = 1e-3;
  settings.dqn.target_sync_every = 50;
  settings.dqn.updates_per_transition = 4;
  settings.checkpoint_every = 20;
  settings.snapshot_every = 25;
  settings.dqn.replay.capacity = 2000;
  rl::WriteJsonFile(dir + "/train_config.json", rl::ToJson(settings));
  SwitcherConfig config;
  config.kind = "dqn";
  config.train_dir = dir;
  {
    auto switcher = MakeSwitcher(config);
    EXPECT_EQ(switcher->algorithm(), "dqn-online");
    int first = 0;
    for (int episode = 0; episode < 60; ++episode) switcher->EndEpisode(PlayEpisode(*switcher, &first));
    switcher->Stop();
  }
  // The exported model prefers slow at the first boundary, and its Q there is near the
  // return of +1 (gamma^k discounting aside).
  SwitcherConfig trained;
  trained.kind = "dqn";
  trained.model_dir = dir;
  auto greedy = MakeSwitcher(trained);
  const SwitchOutput first = greedy->Decide(Input(0, kSystemNone));
  EXPECT_EQ(first.system, kSystemSlow);
  EXPECT_GT(first.q_values[1], first.q_values[0]);
  // Snapshots after episodes 25 and 50 (not 60): dqn model folders that load.
  std::vector<std::string> snapshots;
  for (const auto& entry : std::filesystem::directory_iterator(dir + "/snapshots")) {
    snapshots.push_back(entry.path().filename().string());
  }
  std::sort(snapshots.begin(), snapshots.end());
  EXPECT_EQ(snapshots, (std::vector<std::string>{"episode_00025", "episode_00050"}));
  trained.model_dir = dir + "/snapshots/episode_00050";
  EXPECT_EQ(MakeSwitcher(trained)->Decide(Input(0, kSystemNone)).q_values.size(), 2u);
  // Resume: the curve keeps 60 rows and training continues from episode 61.
  {
    auto resumed = MakeSwitcher(config);
    int choice = 0;
    resumed->EndEpisode(PlayEpisode(*resumed, &choice));
    resumed->Stop();
  }
  std::ifstream curve(dir + "/learning_curve.csv");
  std::string line, last;
  int rows = -1;
  while (std::getline(curve, line)) {
    ++rows;
    last = line;
  }
  EXPECT_EQ(rows, 61);
  EXPECT_EQ(last.substr(0, 3), "61,");
  EXPECT_EQ(rl::ReadJsonFile(dir + "/checkpoint/trainer.json")["episodes"], 61);
}

// The last two columns of the curve's rows: the episode's slow share and the price after it.
std::vector<std::pair<double, double>> SharesAndPrices(const std::string& path) {
  std::ifstream curve(path);
  std::string line;
  std::getline(curve, line);
  EXPECT_EQ(line.substr(line.size() - 25), "slow_share,slow_call_cost");
  std::vector<std::pair<double, double>> rows;
  while (std::getline(curve, line)) {
    const size_t price = line.rfind(','), share = line.rfind(',', price - 1);
    rows.emplace_back(std::stod(line.substr(share + 1, price - share - 1)), std::stod(line.substr(price + 1)));
  }
  return rows;
}

TEST(OnlineDqnSwitcher, PricesSlowCallsTowardsATargetShareAndResumesThePrice) {
  const std::string dir = FreshDir("priced");
  rl::OnlineDqnSettings settings;
  settings.dqn.learning_starts = 12;
  settings.dqn.batch_size = 16;
  settings.checkpoint_every = 5;
  settings.reward.target_slow_share = 0.1;
  settings.reward.cost_step = 0.2;
  settings.reward.slow_call_cost = 0.05;
  rl::WriteJsonFile(dir + "/train_config.json", rl::ToJson(settings));
  SwitcherConfig config;
  config.kind = "dqn";
  config.train_dir = dir;
  const auto play = [&](int episodes) {
    auto switcher = MakeSwitcher(config);
    int first = 0;
    for (int episode = 0; episode < episodes; ++episode) switcher->EndEpisode(PlayEpisode(*switcher, &first));
    switcher->Stop();
  };
  play(10);
  play(1);  // resumes from the checkpoint after episode 10
  const auto rows = SharesAndPrices(dir + "/learning_curve.csv");
  ASSERT_EQ(rows.size(), 11u);
  double price = 0.05;  // every price is the one before plus 0.2 (share - 0.1), never below 0
  for (const auto& [share, cost] : rows) {
    EXPECT_GE(share, 0.0);
    EXPECT_LE(share, 1.0);
    price = std::max(0.0, price + 0.2 * (share - 0.1));
    EXPECT_NEAR(cost, price, 1e-4);
  }
  const nlohmann::json trainer = rl::ReadJsonFile(dir + "/checkpoint/trainer.json");
  EXPECT_NEAR(trainer["slow_call_cost"].get<double>(), price, 1e-4);  // the curve rounds to 6 digits
  EXPECT_EQ(trainer["replay_rewards"], "without the slow call's cost");
  // The exported model records the price its Q-values were learnt at.
  EXPECT_NEAR(rl::ReadJsonFile(dir + "/manifest.json")["reward"]["slow_call_cost"].get<double>(),
              trainer["slow_call_cost"].get<double>(), 1e-12);
}

TEST(OnlineDqnSwitcher, MonteCarloReturnsGoIntoTheReplay) {
  const std::string dir = FreshDir("monte_carlo");
  rl::OnlineDqnSettings settings;
  settings.dqn.n_step = 0;
  settings.dqn.learning_starts = 1000;  // no updates: the replay is all this test reads
  settings.checkpoint_every = 1;
  rl::WriteJsonFile(dir + "/train_config.json", rl::ToJson(settings));
  SwitcherConfig config;
  config.kind = "dqn";
  config.train_dir = dir;
  std::vector<int> outcomes;
  {
    auto switcher = MakeSwitcher(config);
    for (int episode = 0; episode < 2; ++episode) {
      int first = 0;
      const SwitchEpisodeEnd end = PlayEpisode(*switcher, &first);
      outcomes.push_back(end.success ? 1 : -1);
      switcher->EndEpisode(end);
    }
    switcher->Stop();
  }
  rl::ReplayBuffer replay(settings.dqn.replay);
  replay.Load(dir + "/checkpoint/replay.bin");
  ASSERT_EQ(replay.size(), 12);  // 6 decisions of 5 ticks per episode
  for (int episode = 0; episode < 2; ++episode) {
    for (int k = 0; k < 6; ++k) {
      // Decision k's return: R / 6 for each remaining decision, discounted 0.99^5 per decision.
      double expected = 0;
      for (int j = k; j < 6; ++j) expected += std::pow(0.99, 5 * (j - k)) * outcomes[episode] / 6.0;
      const rl::Transition& t = replay.at(episode * 6 + k);
      EXPECT_NEAR(t.reward, expected, 1e-12) << episode << " " << k;
      EXPECT_TRUE(t.done);
      EXPECT_EQ(t.steps, 30 - 5 * k);
    }
  }
  EXPECT_EQ(rl::ReadJsonFile(dir + "/train_config.json")["dqn"]["n_step"], 0);
}

}  // namespace
}  // namespace ems::learning
