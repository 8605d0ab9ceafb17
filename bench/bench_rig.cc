// Benchmark: the whole process set in lockstep, with and without rendering, against
// the same work done in one process (the cost of distribution), plus per-hop LCM
// latencies read from the run's log. Prints a table; not a test.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "lcmtypes/channels.h"
#include "lcmtypes/wire_check.h"
#include "ems/episode_t.hpp"
#include "learning/action_fuser.h"
#include "learning/policy.h"
#include "learning/switcher.h"
#include "logger/lcm_log_reader.h"
#include "procs/flags.h"
#include "procs/launcher/supervisor.h"
#include "robot/arm_driver.h"
#include "robot/state_estimator.h"
#include "sim/renderer.h"
#include "sim/world.h"

namespace {

using namespace ems;

constexpr const char* kUsage = R"(usage: ems bench rig [--tasks a,b] [--trials N] [--experiment FILE]

Runs the experiment (default experiments/expert/fixed_switching.yaml: expert in both slots,
slow every 4 chunks, fusion) for the given tasks and trials
  1. in one process: world, renderer, state estimator, switcher, both policies,
     fuser and arm driver called in a loop (no LCM),
  2. as the LCM process set in lockstep with rendering,
  3. as the process set without the renderer,
and prints ticks per second, the distributed / in-process ratio and the median
latency of each hop (from lcm-logger's receive times).
)";

double Now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Throughput {
  long ticks = 0;
  double seconds = 0;
  double per_s() const { return seconds > 0 ? ticks / seconds : 0; }
};

// The same per-tick work as the process set, in one loop.
Throughput InProcess(const std::vector<std::string>& tasks, int trials, long long seed_base, bool render) {
  Throughput total;
  learning::PolicyConfig slow_config{"expert", 5, 1, 0, ""};
  learning::PolicyConfig fast_config{"expert", 1, 0, 7919, ""};
  auto slow = learning::MakePolicy(slow_config);
  auto fast = learning::MakePolicy(fast_config);
  learning::SwitcherConfig switcher_config;
  switcher_config.kind = "every-k";
  auto switcher = learning::MakeSwitcher(switcher_config);
  learning::ActionFuser fuser;
  robot::StateEstimator estimator(sim::RobotBaseInWorld());
  robot::ArmDriver driver(sim::RobotBaseInWorld());
  for (const std::string& name : tasks) {
    sim::World world(sim::FindTask(name));
    std::unique_ptr<sim::OffscreenRenderer> renderer;
    if (render) {
      renderer = std::make_unique<sim::OffscreenRenderer>(world.model());
      renderer->Render(world.data().qpos);  // shader compilation, as the process does at start
    }
    for (int trial = 0; trial < trials; ++trial) {
      const uint64_t seed = static_cast<uint64_t>(seed_base + trial);
      double start = 0;  // the clock starts after tick 0: per-task model loading is not throughput
      world.Reset(seed);
      learning::EpisodeInfo info{trial + 1, world.task().suite, name, world.task().instruction, seed,
                                 world.task().max_steps};
      slow->StartEpisode(info);
      fast->StartEpisode(info);
      switcher->StartEpisode();
      fuser.StartEpisode();
      estimator.Reset();
      while (true) {
        std::vector<double> qpos(world.data().qpos, world.data().qpos + world.model().nq);
        std::vector<double> qvel(world.data().qvel, world.data().qvel + world.model().nv);
        if (renderer) renderer->Render(qpos);
        learning::Observation observation;
        observation.tick = world.tick();
        observation.robot = estimator.Update(world.ArmJoints(), world.ArmVelocities(), world.FingerOpening(),
                                             world.FingerOpening());
        observation.sim_qpos = qpos;
        observation.sim_qvel = qvel;
        if (!fuser.HasAction()) {
          const int64_t id = fuser.OpenDecision();
          learning::SwitchInput input;
          input.decision_id = id;
          input.tick = world.tick();
          input.previous_system = fuser.previous_system();
          input.state = observation.robot;
          const int8_t system = switcher->Decide(input).system;
          const bool fast_step = fuser.FastFusionStepFor(system);
          fuser.OnDecision(id, system);
          if (system == learning::kSystemSlow) {
            fuser.OnChunk(id, learning::kSystemSlow, slow->Infer(observation));
            if (fast_step) fuser.OnChunk(id, learning::kSystemFast, fast->Infer(observation));
          } else {
            fuser.OnChunk(id, learning::kSystemFast, fast->Infer(observation));
          }
        }
        const learning::ExecutableAction next = fuser.Pop();
        robot::ArmAction action;
        for (int i = 0; i < 7; ++i) action[i] = next.action[i];
        const auto command = driver.Command(world.ArmJoints(), action);
        world.Step({command.command.joints_rad, command.command.finger_opening_m});
        if (world.tick() == 1) start = Now();
        if (world.Succeeded() || world.TimedOut()) break;
      }
      total.ticks += world.tick() - 1;
      total.seconds += Now() - start;
    }
  }
  return total;
}

struct RigRun {
  Throughput throughput;
  std::map<std::string, std::vector<double>> hop_ms;
};

// Runs the launcher and measures from its log: wall time from the receipt of tick 1's
// SIM_STATE to the episode's END (ticks 1..steps, as the in-process clock), and
// per-hop latencies.
RigRun Distributed(const std::string& bin_dir, const std::string& experiment, const std::vector<std::string>& sets,
                   const std::string& run_dir) {
  std::vector<std::string> args = {bin_dir + "/ems_launch", experiment, "--out", run_dir, "--quiet"};
  for (const std::string& set : sets) {
    args.push_back("--set");
    args.push_back(set);
  }
  if (launcher::WaitForExit(launcher::SpawnCommand(args, run_dir + ".launch.out")) != 0) {
    throw std::runtime_error("the launcher failed; see " + run_dir + ".launch.out and " + run_dir);
  }
  RigRun run;
  logger::LcmLogReader reader(run_dir + "/log.lcm");
  // Receive time (us) of the first message per (channel, episode, tick).
  std::map<std::tuple<std::string, int64_t, int32_t>, int64_t> first_seen;
  std::map<int64_t, int64_t> start_us, end_us;
  std::map<int64_t, int32_t> steps;
  while (const lcm::LogEvent* event = reader.Next()) {
    const auto* data = static_cast<const uint8_t*>(event->data);
    if (event->channel == channels::kEpisode) {
      episode_t m;
      if (!lcmtypes::WireLengthsFit("episode_t", data, static_cast<size_t>(event->datalen)) ||
          m.decode(data, 0, event->datalen) < 0) {
        continue;
      }
      (m.event == episode_t::EVENT_START ? start_us : end_us)[m.episode_id] = event->timestamp;
      if (m.event == episode_t::EVENT_END) steps[m.episode_id] = m.steps;
      continue;
    }
    // Every per-tick message starts with utime (8), episode_id (8), tick (4) after the
    // 8-byte fingerprint; action_chunk_t's tick is its observation tick at the same place.
    if (event->datalen < 28) continue;
    auto read = [&](int offset, int bytes) {
      int64_t value = 0;
      for (int i = 0; i < bytes; ++i) value = (value << 8) | data[offset + i];
      return value;
    };
    const int64_t episode = read(16, 8);
    const int32_t tick = static_cast<int32_t>(read(24, 4));
    first_seen.emplace(std::make_tuple(event->channel, episode, tick), event->timestamp);
  }
  for (const auto& [episode, start] : start_us) {
    const auto tick1 = first_seen.find({channels::kSimState, episode, 1});
    if (!end_us.count(episode) || tick1 == first_seen.end()) continue;
    run.throughput.ticks += steps[episode] - 1;
    run.throughput.seconds += (end_us[episode] - tick1->second) * 1e-6;
  }
  const std::vector<std::pair<std::string, std::string>> hops = {
      {channels::kSimState, channels::kCameras},   {channels::kArmJoints, channels::kRobotState},  {channels::kRobotState, channels::kArmCommand},
      {channels::kArmCommand, channels::kJointCommand}, {channels::kRobotState, channels::kBoundary}, {channels::kBoundary, channels::kSwitchDecision}};
  for (const auto& [key, received] : first_seen) {
    const auto& [channel, episode, tick] = key;
    for (const auto& [from, to] : hops) {
      if (channel != to) continue;
      const auto before = first_seen.find({from, episode, tick});
      if (before != first_seen.end()) run.hop_ms[from + " -> " + to].push_back((received - before->second) * 1e-3);
    }
    if (channel == channels::kSimState && tick > 0) {
      const auto command = first_seen.find({channels::kJointCommand, episode, tick - 1});
      if (command != first_seen.end()) run.hop_ms["JOINT_COMMAND -> SIM_STATE (step)"].push_back((received - command->second) * 1e-3);
    }
  }
  return run;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    procs::Flags flags(argc, argv, kUsage, {"tasks", "trials", "experiment"}, {});
    const std::string tasks_flag = flags.Get("tasks", "red_cube_on_plate,bottle_in_basket,blue_cube_in_bowl");
    std::vector<std::string> tasks;
    for (size_t start = 0; start < tasks_flag.size();) {
      const size_t comma = tasks_flag.find(',', start);
      tasks.push_back(tasks_flag.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      start = comma == std::string::npos ? tasks_flag.size() : comma + 1;
    }
    const int trials = flags.GetInt("trials", 3);
    const long long seed_base = 100000;
    const std::string bin_dir = std::filesystem::canonical("/proc/self/exe").parent_path().string();
    const char* root = std::getenv("EMS_ROOT");
    const std::string experiment =
        flags.Get("experiment", std::string(root ? root : ".") + "/experiments/expert/fixed_switching.yaml");
    const std::string base = (std::filesystem::temp_directory_path() / ("ems_bench_rig_" + std::to_string(getpid()))).string();
    const std::string task_list = "tasks=[" + tasks_flag + "]";
    const std::string trial_set = "trials=" + std::to_string(trials);

    // Interleave the configurations so machine noise hits each alike.
    const Throughput local_render = InProcess(tasks, trials, seed_base, true);
    const RigRun rig_render = Distributed(bin_dir, experiment, {task_list, trial_set}, base + "_render");
    const Throughput local_plain = InProcess(tasks, trials, seed_base, false);
    const RigRun rig_plain =
        Distributed(bin_dir, experiment, {task_list, trial_set, "render.enabled=false"}, base + "_norender");

    std::printf("lockstep throughput, %zu tasks x %d trials (expert both slots, every-4, fusion), 2 cores\n",
                tasks.size(), trials);
    std::printf("| configuration | ticks | seconds | ticks/s | process set / in-process |\n|---|---|---|---|---|\n");
    std::printf("| in-process, rendering 2x128x128 | %ld | %.2f | %.0f | |\n", local_render.ticks,
                local_render.seconds, local_render.per_s());
    std::printf("| process set, rendering 2x128x128 | %ld | %.2f | %.0f | %.2f |\n", rig_render.throughput.ticks,
                rig_render.throughput.seconds, rig_render.throughput.per_s(),
                rig_render.throughput.per_s() / local_render.per_s());
    std::printf("| in-process, no rendering | %ld | %.2f | %.0f | |\n", local_plain.ticks, local_plain.seconds,
                local_plain.per_s());
    std::printf("| process set, no rendering | %ld | %.2f | %.0f | %.2f |\n", rig_plain.throughput.ticks,
                rig_plain.throughput.seconds, rig_plain.throughput.per_s(),
                rig_plain.throughput.per_s() / local_plain.per_s());
    std::printf("\nper-hop latency (median ms, lcm-logger receive times, includes the receiver's work)\n");
    std::printf("| hop | with rendering | without rendering |\n|---|---|---|\n");
    for (const auto& [hop, values] : rig_render.hop_ms) {
      const auto plain = rig_plain.hop_ms.find(hop);
      std::printf("| %s | %.3f (n=%zu) | %s |\n", hop.c_str(), Median(values), values.size(),
                  plain == rig_plain.hop_ms.end() ? "-" : std::to_string(Median(plain->second)).substr(0, 5).c_str());
    }
    std::filesystem::remove_all(base + "_render");
    std::filesystem::remove_all(base + "_norender");
    return 0;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "ems bench rig: %s\n", error.what());
    return 2;
  }
}
