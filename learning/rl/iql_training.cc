#include "learning/rl/iql_training.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "learning/provenance.h"
#include "learning/rl/switcher_model.h"
#include "learning/rl/transition_log.h"

namespace ems::learning::rl {

namespace {

using Clock = std::chrono::steady_clock;

// The learner, from out_dir's checkpoint when there is one; *wall_before_s its earlier
// runs' wall time.
void Restore(const IqlTraining& training, IqlLearner& learner, double* wall_before_s) {
  const std::string checkpoint = training.out_dir + "/checkpoint.json";
  if (!std::filesystem::exists(checkpoint)) return;
  if (!training.resume) {
    throw std::invalid_argument(training.out_dir +
                                " already holds a checkpoint: pass --resume or choose another --out");
  }
  learner.LoadCheckpoint(checkpoint);
  const nlohmann::json state = ReadJsonFile(training.out_dir + "/checkpoint_state.json");
  *wall_before_s = state.value("wall_s", 0.0);
  std::printf("resumed at step %lld\n", learner.steps());
}

// Gradient steps to training.steps: a training.csv row and a progress line every 200
// steps, a checkpoint every checkpoint_every. Returns the wall time so far.
double RunSteps(const IqlTraining& training, const D4rlData& data, IqlLearner& learner, double wall_before_s) {
  std::ofstream curve(training.out_dir + "/training.csv", learner.steps() > 0 ? std::ios::app : std::ios::trunc);
  if (learner.steps() == 0) curve << "step,value_loss,q_loss,policy_loss,mean_advantage,wall_s\n";
  const auto started = Clock::now();
  auto wall_s = [&] { return wall_before_s + std::chrono::duration<double>(Clock::now() - started).count(); };
  IqlStats window;
  int window_steps = 0;
  while (learner.steps() < training.steps) {
    const IqlStats s = learner.Update(data.transitions);
    window.value_loss += s.value_loss;
    window.q_loss += s.q_loss;
    window.policy_loss += s.policy_loss;
    window.mean_advantage += s.mean_advantage;
    ++window_steps;
    const long long step = learner.steps();
    if (step % 200 == 0 || step == training.steps) {
      curve << step << ',' << window.value_loss / window_steps << ',' << window.q_loss / window_steps << ','
            << window.policy_loss / window_steps << ',' << window.mean_advantage / window_steps << ',' << wall_s()
            << '\n';
      std::printf("\rstep %lld/%lld  V %.4f  Q %.4f  pi %.4f  %.0f s", step, training.steps,
                  window.value_loss / window_steps, window.q_loss / window_steps, window.policy_loss / window_steps,
                  wall_s());
      std::fflush(stdout);
      window = IqlStats();
      window_steps = 0;
    }
    if (step % training.checkpoint_every == 0 || step == training.steps) {
      curve.flush();
      learner.SaveCheckpoint(training.out_dir + "/checkpoint.json");
      WriteJsonFile(training.out_dir + "/checkpoint_state.json", {{"steps", step}, {"wall_s", wall_s()}});
    }
  }
  std::printf("\n");
  return wall_s();
}

void WriteIqlProvenance(const IqlTraining& training, const D4rlData& data, const nlohmann::json& metrics,
                        double wall_s) {
  Provenance provenance;
  provenance.command = training.command;
  if (training.resume) provenance.commands = CommandsSoFar(training.out_dir, training.command);
  provenance.revision = SourceRevision();
  provenance.trainer = {{"kind", "iql"}, {"config", ToJson(training.config)}};
  provenance.data = FileProvenance(std::filesystem::absolute(training.data_path).string());
  provenance.data["transitions"] = data.transitions.size();
  provenance.data["episodes"] = data.episodes.size();
  provenance.seed = training.config.seed;
  provenance.wall_s = wall_s;
  provenance.metrics = metrics;
  WriteProvenance(training.out_dir, provenance);
}

}  // namespace

void TrainIqlOffline(const IqlTraining& training) {
  if (training.steps < 1 || training.checkpoint_every < 1) {
    throw std::invalid_argument("--steps and --checkpoint-every must be >= 1");
  }
  const D4rlData data = ReadD4rlHdf5(training.data_path);
  if (data.transitions.empty()) throw std::invalid_argument(training.data_path + ": no transitions");
  size_t slow = 0;
  for (const Transition& t : data.transitions) slow += t.action;
  const double n = static_cast<double>(data.transitions.size());
  std::printf("%s: %zu transitions from %zu episodes (%.1f %% slow decisions)\n", training.data_path.c_str(),
              data.transitions.size(), data.episodes.size(), 100.0 * slow / n);

  std::filesystem::create_directories(training.out_dir);
  IqlLearner learner(data.layout.dim(), training.config);
  double wall_before_s = 0;
  Restore(training, learner, &wall_before_s);
  const double wall_s = RunSteps(training, data, learner, wall_before_s);
  // What the trained policy does on the data's states.
  size_t chose_slow = 0, agrees = 0;
  for (const Transition& t : data.transitions) {
    const int action = learner.Act(t.state);
    chose_slow += action;
    agrees += action == t.action;
  }
  SwitcherManifest manifest;
  manifest.algorithm = "iql";
  manifest.features = data.layout.names();
  manifest.normalization = data.normalization;  // the robot's ranges the transitions were made with
  manifest.config = ToJson(training.config);
  manifest.reward = RewardConfigFromJson(data.reward);
  WriteSwitcherModel(training.out_dir, manifest, learner.WeightsJson());
  const nlohmann::json metrics = {
      {"transitions", data.transitions.size()},   {"episodes", data.episodes.size()},
      {"data_slow_fraction", slow / n},           {"policy_slow_fraction_on_data", chose_slow / n},
      {"policy_agreement_with_data", agrees / n}, {"steps", learner.steps()}};
  WriteIqlProvenance(training, data, metrics, wall_s);
  std::printf(
      "wrote %s (manifest.json, weights.json, provenance.json): policy picks slow on %.1f %% of the data's "
      "states, agrees with the logged action on %.1f %%; %.0f s\n",
      training.out_dir.c_str(), 100.0 * chose_slow / n, 100.0 * agrees / n, wall_s);
}

}  // namespace ems::learning::rl
