#include "learning/learned_switcher.h"

#include <stdexcept>

#include "learning/rl/online_dqn.h"
#include "learning/rl/switcher_model.h"

namespace ems::learning {

namespace {

SwitchOutput Output(int action, const rl::Vector& q, const rl::Vector& state) {
  SwitchOutput out;
  out.system = action == 1 ? kSystemSlow : kSystemFast;
  out.q_values.assign(q.data(), q.data() + q.size());
  out.state.assign(state.data(), state.data() + state.size());
  return out;
}

// The input's state in the layout, with the episode's slow calls so far.
rl::Vector State(const SwitchInput& input, const rl::SwitcherStateLayout& layout, const rl::SwitcherHistory& history,
                 const rl::StateNormalization& normalization) {
  const rl::SwitcherContext context =
      history.Context(input.tick, input.max_steps, input.previous_system, input.task_index);
  return layout.Normalized(input.arms(), context, normalization);
}

class TrainedSwitcher : public Switcher {
 public:
  TrainedSwitcher(const std::string& dir, const std::string& algorithm, double slow_bias)
      : model_(dir, algorithm, slow_bias), layout_(model_.manifest().layout()), algorithm_(algorithm) {}
  void StartEpisode() override { history_.Reset(); }
  SwitchOutput Decide(const SwitchInput& input) override {
    const rl::Vector state = State(input, layout_, history_, model_.manifest().normalization);
    rl::Vector q;
    const int action = model_.Decide(state, &q);
    history_.Record(action, input.tick);
    return Output(action, q, state);
  }
  std::string algorithm() const override { return algorithm_; }
  int state_arms() const override { return layout_.num_arms(); }
  // The robot whose joint ranges the manifest's normalisation holds ("" for none's).
  std::string state_robot() const override { return rl::RobotOfNormalization(model_.manifest().normalization); }

 private:
  rl::SwitcherModel model_;
  rl::SwitcherStateLayout layout_;
  rl::SwitcherHistory history_;
  std::string algorithm_;
};

class OnlineDqnSwitcher : public Switcher {
 public:
  explicit OnlineDqnSwitcher(const std::string& dir)
      : trainer_(dir), normalization_(trainer_.layout().DefaultNormalization()) {}
  void StartEpisode() override {
    trainer_.StartEpisode();
    history_.Reset();
  }
  SwitchOutput Decide(const SwitchInput& input) override {
    const rl::Vector state = State(input, trainer_.layout(), history_, normalization_);
    rl::Vector q;
    const int action = trainer_.Decide(state, input.tick, &q);
    history_.Record(action, input.tick);
    return Output(action, q, state);
  }
  void EndEpisode(const SwitchEpisodeEnd& end) override {
    rl::EpisodeOutcome outcome;
    outcome.steps = end.steps;
    outcome.success = end.success;
    outcome.reason = end.reason;
    outcome.final_state = State(end.last, trainer_.layout(), history_, normalization_);
    outcome.idle_ticks = end.idle_ticks;
    trainer_.EndEpisode(outcome, end.task);
  }
  void Stop() override { trainer_.Checkpoint(); }
  std::string algorithm() const override { return "dqn-online"; }
  int state_arms() const override { return trainer_.layout().num_arms(); }
  std::string state_robot() const override { return trainer_.settings().robot; }

 private:
  rl::OnlineDqnTrainer trainer_;
  rl::StateNormalization normalization_;
  rl::SwitcherHistory history_;
};

}  // namespace

std::unique_ptr<Switcher> MakeDqnSwitcher(const SwitcherConfig& config) {
  if (!config.train_dir.empty()) {
    if (!config.model_dir.empty()) throw std::invalid_argument("dqn switcher: set model or train_dir, not both");
    if (config.slow_bias != 0)
      throw std::invalid_argument("dqn switcher: slow_bias is for a trained model, not train_dir");
    return std::make_unique<OnlineDqnSwitcher>(config.train_dir);
  }
  return std::make_unique<TrainedSwitcher>(config.model_dir, "dqn", config.slow_bias);
}

std::unique_ptr<Switcher> MakeIqlSwitcher(const SwitcherConfig& config) {
  if (!config.train_dir.empty()) throw std::invalid_argument("iql switcher: learns offline only (no train_dir)");
  return std::make_unique<TrainedSwitcher>(config.model_dir, "iql", config.slow_bias);
}

}  // namespace ems::learning
