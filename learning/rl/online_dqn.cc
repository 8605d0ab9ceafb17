#include "learning/rl/online_dqn.h"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "learning/config_archive.h"

namespace ems::learning::rl {

namespace {

constexpr const char* kCurveHeader =
    "episode,task,success,reason,steps,return,decisions,slow_decisions,replay,updates,loss,mean_abs_td,mean_q,"
    "wall_s,slow_share,slow_call_cost";

// Keeps the header and the rows of episodes 1..episodes. A curve written before the
// last columns existed gets today's header, its rows "nan" in the new columns.
void TruncateCurve(const std::string& path, int episodes) {
  std::ifstream in(path);
  if (!in) return;
  const auto columns = [](const std::string& row) { return std::count(row.begin(), row.end(), ',') + 1; };
  const long header_columns = columns(kCurveHeader);
  std::vector<std::string> kept;
  std::string line;
  while (std::getline(in, line)) {
    if (kept.empty()) {
      kept.push_back(kCurveHeader);
    } else if (std::stoi(line.substr(0, line.find(','))) <= episodes) {
      for (long c = columns(line); c < header_columns; ++c) line += ",nan";
      kept.push_back(line);
    }
  }
  in.close();
  // Written beside and renamed over, so a reader (ems train switcher polls the curve)
  // sees the old file or the new one, never a half-written one.
  const std::string temporary = path + ".tmp";
  {
    std::ofstream out(temporary, std::ios::trunc);
    for (const std::string& row : kept) out << row << '\n';
  }
  std::filesystem::rename(temporary, path);
}

}  // namespace

nlohmann::json ToJson(const OnlineDqnSettings& s) { return ConfigToJson(s); }

OnlineDqnSettings OnlineDqnSettingsFromJson(const nlohmann::json& j) {
  const OnlineDqnSettings s = ConfigFromJson<OnlineDqnSettings>(j, "online dqn settings");
  DqnConfigFromJson(ToJson(s.dqn));  // the sections' own checks
  RewardConfigFromJson(ToJson(s.reward));
  if (s.checkpoint_every < 1) throw std::invalid_argument("online dqn settings: checkpoint_every must be >= 1");
  if (s.snapshot_every < 0) throw std::invalid_argument("online dqn settings: snapshot_every must be >= 0");
  SwitcherStateLayout{s.state_features, s.robot};  // names the bad group or robot
  return s;
}

OnlineDqnTrainer::OnlineDqnTrainer(const std::string& dir)
    : dir_(dir),
      settings_([&] {
        try {
          return OnlineDqnSettingsFromJson(ReadJsonFile(dir + "/train_config.json"));
        } catch (const std::invalid_argument& error) {
          throw std::invalid_argument(dir + "/train_config.json: " + error.what());
        }
      }()),
      layout_(settings_.state_features, settings_.robot),
      learner_(layout_.dim(), settings_.dqn),
      price_(settings_.reward),
      started_(std::chrono::steady_clock::now()) {
  const std::string checkpoint = dir_ + "/checkpoint";
  if (std::filesystem::exists(checkpoint + "/trainer.json")) {
    const nlohmann::json trainer = ReadJsonFile(checkpoint + "/trainer.json");
    if (!trainer.contains("replay_rewards") && settings_.reward.slow_call_cost != 0) {
      throw std::invalid_argument(checkpoint +
                                  "/trainer.json: a checkpoint from before the slow call was priced "
                                  "at sampling (its replay rewards include the cost); start a new training");
    }
    learner_.LoadCheckpoint(checkpoint + "/learner.json", checkpoint + "/replay.bin");
    episodes_ = trainer.at("episodes");
    wall_s_ = trainer.at("wall_s");
    price_.Restore(trainer.value("slow_call_cost", settings_.reward.slow_call_cost), trainer.value("slow_share", -1.0));
  }
  learner_.SetSlowCallCost(price_.cost());
  TruncateCurve(dir_ + "/learning_curve.csv", episodes_);
  if (!std::filesystem::exists(dir_ + "/learning_curve.csv")) {
    std::ofstream(dir_ + "/learning_curve.csv") << kCurveHeader << '\n';
  }
}

void OnlineDqnTrainer::StartEpisode() { decisions_.clear(); }

int OnlineDqnTrainer::Decide(const Vector& state, int tick, Vector* q_values) {
  const int action = learner_.Act(state, true, q_values);
  decisions_.push_back({state, action, tick});
  return action;
}

void OnlineDqnTrainer::EndEpisode(const EpisodeOutcome& outcome, const std::string& task) {
  RewardConfig unpriced = settings_.reward;
  unpriced.slow_call_cost = 0;  // the learner prices slow calls when it samples them
  std::vector<Transition> transitions;
  if (!decisions_.empty() && outcome.steps > 0) transitions = EpisodeTransitions(decisions_, outcome, unpriced);
  double episode_return = 0;
  int slow = 0;
  for (const Transition& t : transitions) {
    episode_return += PricedReward(t, price_.cost());
    slow += t.action;
  }
  for (Transition& t : NStepTransitions(transitions, settings_.dqn.n_step, settings_.dqn.gamma)) {
    learner_.AddTransition(std::move(t));
  }
  const double slow_share = SlowShare(transitions);
  if (!transitions.empty()) price_.Observe(slow_share);
  learner_.SetSlowCallCost(price_.cost());
  UpdateStats mean;
  int updates = 0;
  if (learner_.ReadyToUpdate()) {
    updates = static_cast<int>(std::lround(settings_.dqn.updates_per_transition * transitions.size()));
    for (int i = 0; i < updates; ++i) {
      const UpdateStats s = learner_.Update();
      mean.loss += s.loss / updates;
      mean.mean_abs_td += s.mean_abs_td / updates;
      mean.mean_q += s.mean_q / updates;
    }
  }
  ++episodes_;
  decisions_.clear();
  const double wall_s = wall_s_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  // One row per write, so a concurrent reader never sees a partial row with a newline.
  std::ostringstream row;
  row << episodes_ << ',' << task << ',' << (outcome.success ? 1 : 0) << ',' << outcome.reason << ',' << outcome.steps
      << ',' << episode_return << ',' << transitions.size() << ',' << slow << ',' << learner_.replay().size() << ','
      << learner_.updates() << ',' << mean.loss << ',' << mean.mean_abs_td << ',' << mean.mean_q << ',' << wall_s << ','
      << slow_share << ',' << price_.cost() << '\n';
  std::ofstream curve(dir_ + "/learning_curve.csv", std::ios::app);
  curve << row.str() << std::flush;
  curve.close();
  if (episodes_ % settings_.checkpoint_every == 0) Checkpoint();
  if (settings_.snapshot_every > 0 && episodes_ % settings_.snapshot_every == 0) {
    char name[32];
    std::snprintf(name, sizeof(name), "episode_%05d", episodes_);
    WriteSwitcherModel(dir_ + "/snapshots/" + name, Manifest(), learner_.WeightsJson());
  }
}

SwitcherManifest OnlineDqnTrainer::Manifest() const {
  SwitcherManifest manifest;
  manifest.algorithm = "dqn";
  manifest.features = layout_.names();
  manifest.normalization = layout_.DefaultNormalization();
  manifest.config = ToJson(settings_.dqn);
  manifest.reward = settings_.reward;
  manifest.reward.slow_call_cost = price_.cost();  // the price the exported Q-values were learnt at
  return manifest;
}

void OnlineDqnTrainer::Checkpoint() {
  const std::string checkpoint = dir_ + "/checkpoint";
  std::filesystem::create_directories(checkpoint);
  learner_.SaveCheckpoint(checkpoint + "/learner.json", checkpoint + "/replay.bin");
  const double wall_s = wall_s_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  WriteJsonFile(checkpoint + "/trainer.json", {{"episodes", episodes_},
                                               {"wall_s", wall_s},
                                               {"updates", learner_.updates()},
                                               {"replay", learner_.replay().size()},
                                               {"replay_rewards", "without the slow call's cost"},
                                               {"slow_call_cost", price_.cost()},
                                               {"slow_share", price_.share()}});
  WriteSwitcherModel(dir_, Manifest(), learner_.WeightsJson());
}

}  // namespace ems::learning::rl
