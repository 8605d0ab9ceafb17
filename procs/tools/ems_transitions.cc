// ems dataset transitions: run logs -> D4RL-style HDF5 of switcher transitions.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "learning/rl/transition_log.h"
#include "sim/task.h"
#include "procs/runtime/flags.h"
#include "lcmtypes/convert.h"

namespace {
constexpr const char* kUsage = R"(usage: ems dataset transitions RUN_DIR|LOG... --out FILE.h5
                             [--outcome-reward R] [--slow-call-cost C] [--idle-tick-cost I]
                             [--tick-cost K] [--state-features arm1,held,since_slow,slow_calls,task]
                             [--robot panda|rm75]

Reads each run's log.lcm (or a .lcm file given directly) and writes one transition
per executed decision boundary, D4RL-style: observations, actions (0 fast, 1 slow),
rewards, next_observations, terminals, timeouts, plus infos/steps, infos/ticks,
infos/episode (learning/rl/transition_log.h). s_t is the switcher state of
learning/rl/switcher_state.h from ROBOT_STATE at the boundary tick; the reward is
R = +-outcome-reward (default 1) spread as R/T per tick, minus slow-call-cost
(default 0) per slow decision and idle-tick-cost (default 0) per idle tick (commanded
WAIT: a modelled inference pending) within the decision, and tick-cost (default 0) per
tick of the decision, whatever ran it (a price on completion time). Fault episodes and episodes without END are skipped
and reported. Logs of S1-only, S2-only, fixed-schedule and learned-switcher runs mix.
--state-features adds those groups of derived features after the 28 base ones (the
slow calls so far come from the episode's logged decisions); arm1 adds the second
arm's features (two-arm logs; a log of other arms than the layout's is refused).
--robot (default panda) sets the joint ranges the features are normalised with; a log of
a task set for another robot is refused.
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace ems;
  return ems::procs::RunTool("ems dataset transitions", [&] {
    procs::Flags flags(
        argc, argv, kUsage,
        {"out", "outcome-reward", "slow-call-cost", "idle-tick-cost", "tick-cost", "state-features", "robot"}, {});
    std::vector<std::string> inputs = flags.positional();
    if (!inputs.empty() && inputs.front() == "transitions") inputs.erase(inputs.begin());
    if (inputs.empty() || !flags.Has("out")) throw std::invalid_argument("need RUN_DIR... and --out (see --help)");
    learning::rl::RewardConfig reward;
    reward.outcome_reward = flags.GetDouble("outcome-reward", reward.outcome_reward);
    reward.slow_call_cost = flags.GetDouble("slow-call-cost", reward.slow_call_cost);
    reward.idle_tick_cost = flags.GetDouble("idle-tick-cost", reward.idle_tick_cost);
    reward.tick_cost = flags.GetDouble("tick-cost", reward.tick_cost);
    const learning::rl::SwitcherStateLayout layout(flags.GetList("state-features", {}), flags.Get("robot", "panda"));
    std::vector<learning::rl::TransitionEpisode> episodes;
    size_t transitions = 0, slow = 0;
    for (const std::string& input : inputs) {
      const std::filesystem::path path = std::filesystem::is_directory(input) ? std::filesystem::path(input) / "log.lcm"
                                                                              : std::filesystem::path(input);
      const learning::rl::LogTransitions log = learning::rl::ReadLogTransitions(
          path.string(), std::filesystem::path(input).filename().string(), reward, layout);
      size_t log_transitions = 0;
      for (const auto& episode : log.episodes) {
        // Normalised for the robot the task is set for, or refused.
        const auto& tasks = sim::AllTasks();
        const auto task =
            std::find_if(tasks.begin(), tasks.end(), [&](const sim::TaskSpec& t) { return t.name == episode.task; });
        if (task != tasks.end() && task->robot != layout.robot()) {
          throw std::invalid_argument(path.string() + ": episode " + std::to_string(episode.episode_id) + " is task " +
                                      episode.task + ", set for robot " + task->robot + ": pass --robot " +
                                      task->robot);
        }
        log_transitions += episode.transitions.size();
        for (const auto& t : episode.transitions) slow += t.action;
        episodes.push_back(episode);
      }
      transitions += log_transitions;
      std::printf("%s: %zu episodes, %zu transitions, %zu skipped\n", path.c_str(), log.episodes.size(),
                  log_transitions, log.skipped.size());
      for (const std::string& note : log.skipped) std::printf("  skipped %s\n", note.c_str());
    }
    if (episodes.empty()) throw std::runtime_error("no usable episodes in the given logs");
    learning::rl::WriteD4rlHdf5(flags.Get("out", ""), episodes, reward, layout);
    std::printf("wrote %s: %zu episodes, %zu transitions (%zu slow decisions)\n", flags.Get("out", "").c_str(),
                episodes.size(), transitions, slow);
    return 0;
  });
}
