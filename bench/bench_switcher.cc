// Benchmark: switcher decision time through the registry (state features,
// normalisation, network, Q-values) for the learned kinds, and training throughput of
// their learners. Not a test.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <unistd.h>

#include "learning/rl/online_dqn.h"
#include "learning/rl/switcher_model.h"
#include "learning/switcher.h"
#include "procs/runtime/flags.h"

namespace {

using namespace ems;
using Clock = std::chrono::steady_clock;

constexpr const char* kUsage = R"(usage: ems bench switcher [--dqn DIR] [--iql DIR] [--decisions N]

Times N decisions (default 20000) of each learned switcher kind on random robot
states, through MakeSwitcher and Switcher::Decide as the switcher process calls it:
dqn and iql from the given model folders (default: freshly initialised models of the
default architecture, 64x64, written to a temporary folder), and dqn learning online
(NoisyNet noise resampled per decision). Then times training steps: DQN (batch 128)
and IQL (batch 256). Budget: 50 us per decision.
)";

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

std::string DefaultModel(const std::string& algorithm, const std::string& dir) {
  learning::rl::SwitcherManifest manifest;
  manifest.algorithm = algorithm;
  if (algorithm == "dqn") {
    learning::rl::DqnLearner learner(learning::rl::kSwitcherStateDim, learning::rl::DqnConfig());
    manifest.config = learning::rl::ToJson(learner.config());
    learning::rl::WriteSwitcherModel(dir, manifest, learner.WeightsJson());
  } else {
    learning::rl::IqlLearner learner(learning::rl::kSwitcherStateDim, learning::rl::IqlConfig());
    manifest.config = learning::rl::ToJson(learner.config());
    learning::rl::WriteSwitcherModel(dir, manifest, learner.WeightsJson());
  }
  return dir;
}

std::vector<learning::SwitchInput> RandomInputs(int n) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<learning::SwitchInput> inputs(n);
  for (int i = 0; i < n; ++i) {
    learning::SwitchInput& in = inputs[i];
    in.decision_id = i;
    in.tick = i % 220;
    in.max_steps = 220;
    in.previous_system = static_cast<int8_t>(i % 3 - 1);
    in.state.ee_position_m = Eigen::Vector3d(0.3 * u(rng), 0.3 * u(rng), 0.95 + 0.15 * u(rng));
    in.state.ee_orientation = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized();
    for (int j = 0; j < 7; ++j) in.state.joints_rad[j] = u(rng);
    in.state.finger_left_m = in.state.finger_right_m = 0.02 + 0.02 * u(rng);
  }
  return inputs;
}

void TimeDecisions(const std::string& label, learning::Switcher& switcher,
                   const std::vector<learning::SwitchInput>& inputs) {
  std::vector<double> us;
  us.reserve(inputs.size());
  int slow = 0;
  switcher.StartEpisode();
  for (const learning::SwitchInput& input : inputs) {
    const auto start = Clock::now();
    const learning::SwitchOutput out = switcher.Decide(input);
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
    slow += out.system;
  }
  std::printf("| %-28s | %7.1f | %7.1f | %7.1f |\n", label.c_str(), Percentile(us, 0.5), Percentile(us, 0.99),
              *std::max_element(us.begin(), us.end()));
  (void)slow;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    procs::Flags flags(argc, argv, kUsage, {"dqn", "iql", "decisions"}, {});
    const int n = flags.GetInt("decisions", 20000);
    const std::string temporary =
        (std::filesystem::temp_directory_path() / ("ems_bench_switcher_" + std::to_string(::getpid()))).string();
    std::filesystem::remove_all(temporary);
    const std::string dqn_dir =
        flags.Get("dqn", "").empty() ? DefaultModel("dqn", temporary + "/dqn") : flags.Get("dqn", "");
    const std::string iql_dir =
        flags.Get("iql", "").empty() ? DefaultModel("iql", temporary + "/iql") : flags.Get("iql", "");
    std::filesystem::create_directories(temporary + "/online");
    learning::rl::WriteJsonFile(temporary + "/online/train_config.json",
                                learning::rl::ToJson(learning::rl::OnlineDqnSettings()));
    const std::vector<learning::SwitchInput> inputs = RandomInputs(n);

    std::printf("Switcher decision time, %d decisions each (Switcher::Decide: features, network, outputs)\n\n", n);
    std::printf("| %-28s | p50 us  | p99 us  | max us  |\n|---|---|---|---|\n", "kind");
    learning::SwitcherConfig config;
    config.kind = "dqn";
    config.model_dir = dqn_dir;
    TimeDecisions("dqn (" + std::filesystem::path(dqn_dir).filename().string() + ")", *learning::MakeSwitcher(config),
                  inputs);
    config.kind = "iql";
    config.model_dir = iql_dir;
    TimeDecisions("iql (" + std::filesystem::path(iql_dir).filename().string() + ")", *learning::MakeSwitcher(config),
                  inputs);
    config.kind = "dqn";
    config.model_dir.clear();
    config.train_dir = temporary + "/online";
    TimeDecisions("dqn online (noise per call)", *learning::MakeSwitcher(config), inputs);
    config.kind = "every-k";
    config.train_dir.clear();
    TimeDecisions("every-k (reference)", *learning::MakeSwitcher(config), inputs);

    // Training throughput.
    learning::rl::DqnConfig dqn_config;
    dqn_config.learning_starts = 1;
    learning::rl::DqnLearner dqn(learning::rl::kSwitcherStateDim, dqn_config);
    learning::rl::IqlLearner iql(learning::rl::kSwitcherStateDim, learning::rl::IqlConfig());
    std::vector<learning::rl::Transition> data;
    std::mt19937_64 rng(2);
    for (int i = 0; i < 5000; ++i) {
      learning::rl::Transition t;
      t.state = learning::rl::Vector::Random(learning::rl::kSwitcherStateDim);
      t.next_state = learning::rl::Vector::Random(learning::rl::kSwitcherStateDim);
      t.action = static_cast<int>(rng() % 2);
      t.reward = 0.01;
      t.steps = 1 + static_cast<int>(rng() % 5);
      t.done = i % 20 == 19;
      dqn.AddTransition(t);
      data.push_back(t);
    }
    auto time_steps = [](int steps, const auto& step) {
      const auto start = Clock::now();
      for (int i = 0; i < steps; ++i) step();
      return steps / std::chrono::duration<double>(Clock::now() - start).count();
    };
    const double dqn_rate = time_steps(300, [&] { dqn.Update(); });
    const double iql_rate = time_steps(100, [&] { iql.Update(data); });
    std::printf("\nTraining: DQN %.0f updates/s (batch %d), IQL %.0f steps/s (batch %d), 1 thread\n", dqn_rate,
                dqn_config.batch_size, iql_rate, iql.config().batch_size);
    std::filesystem::remove_all(temporary);
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "bench_switcher: %s\n", error.what());
    return 1;
  }
}
