// ems bench fuzz (issue 17): a process set under a flood of hostile datagrams on every
// channel — random bytes, another type's fingerprint, real messages cut short, real
// messages with every length field near 2^28, and (for the types that carry numbers)
// well-formed messages of the running episode and tick full of NaN — must neither crash
// nor change its results: the same seeds run once clean and once fuzzed, and every
// episode field (wall-clock ones aside) must match. Prints what was sent per channel,
// what each process refused, respawns, and the comparison.
#include <sys/wait.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>
#include <nlohmann/json.hpp>

#include "ems/action_chunk_t.hpp"
#include "ems/arm_command_t.hpp"
#include "ems/arm_joints_t.hpp"
#include "ems/boundary_t.hpp"
#include "ems/camera_frame_t.hpp"
#include "ems/episode_control_t.hpp"
#include "ems/episode_t.hpp"
#include "ems/joint_command_t.hpp"
#include "ems/robot_state_t.hpp"
#include "ems/sim_state_t.hpp"
#include "ems/switch_decision_t.hpp"
#include "ems/task_t.hpp"
#include "lcmtypes/wire_check.h"
#include "procs/runtime/flags.h"
#include "procs/runtime/launcher/experiment.h"
#include "procs/runtime/launcher/supervisor.h"
#include "procs/runtime/node/channels.h"

namespace {

constexpr const char* kUsage =
    R"(usage: ems bench fuzz [--per-channel N] [--tasks A,B] [--trials T] [--pause-ms MS] [--out DIR]

Runs experiments/expert/fixed_switching.yaml (lockstep, the expert in both slots, no
cameras logged) twice on the same seeds: clean, then while this program publishes at
least N (default 10000) hostile datagrams on each of the rig's channels, spread over
five kinds: random bytes, a wrong fingerprint (another type), a real message cut short,
a real message filled with 0x10 after its fingerprint (every length near 2^28; for
BOUNDARY, which has none, a well-formed boundary of an episode nobody runs), and a well-formed message of the
running episode and tick full of NaN (types with numbers; the others get a second
random one), about 1000 per channel and second while the run lasts: give enough
tasks and trials for N (the table names the least count reached). Prints per channel what was sent, per process what it refused (PROCESS_STATUS and
results.json), respawns, and whether every episode of the fuzzed run equals the clean
run's (task, seed, success, reason, steps, calls and action counts). Exit 1 when a
process crashed or the results differ. Runs in DIR (default runs/bench_fuzz).
)";

namespace fs = std::filesystem;
namespace ch = ems::channels;

struct Sent {
  long long random = 0, wrong_type = 0, truncated = 0, oversized = 0, nan = 0;
  long long total() const { return random + wrong_type + truncated + oversized + nan; }
};

template <typename T>
std::vector<uint8_t> Encode(const T& message) {
  std::vector<uint8_t> bytes(message.getEncodedSize());
  message.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  return bytes;
}

// A message of the channel's own type (for cutting and forging lengths) and, where the
// type carries numbers, one for `episode` and `tick` with NaN in them.
struct ChannelSample {
  std::string channel;
  std::vector<uint8_t> real;
  std::function<std::vector<uint8_t>(int64_t episode, int tick)> nan;  // empty: none
};

// The state channels: ROBOT_STATE, SIM_STATE, ARM_JOINTS and JOINT_COMMAND.
void AddStateSamples(std::vector<ChannelSample>& samples) {
  using namespace ems;
  const double dnan = std::nan("");
  {
    robot_state_t m{};
    m.num_arms = 1;
    m.ee_position_m = {{0, 0, 0}};
    m.ee_quaternion_wxyz = {{1, 0, 0, 0}};
    m.ee_axis_angle_rad = {{0, 0, 0}};
    m.ee_linear_velocity_m_s = {{0, 0, 0}};
    m.ee_angular_velocity_rad_s = {{0, 0, 0}};
    m.gripper_fingers_m = {{0.04, 0.04}};
    m.gripper_closed = {false};
    m.num_joints = 7;
    m.joint_position_rad.assign(7, 0.0);
    m.joint_velocity_rad_s.assign(7, 0.0);
    samples.push_back({ch::kRobotState, Encode(m), [m, dnan](int64_t episode, int tick) mutable {
                         m.episode_id = episode, m.tick = tick;
                         m.ee_position_m = {{dnan, dnan, dnan}};
                         m.joint_position_rad.assign(7, dnan);
                         return Encode(m);
                       }});
  }
  {
    sim_state_t m{};
    m.nq = 16;
    m.qpos.assign(16, 0.0);
    m.nv = 15;
    m.qvel.assign(15, 0.0);
    samples.push_back({ch::kSimState, Encode(m), [m, dnan](int64_t episode, int tick) mutable {
                         m.episode_id = episode, m.tick = tick;
                         m.qpos.assign(16, dnan);
                         return Encode(m);
                       }});
  }
  {
    arm_joints_t m{};
    m.num_arms = 1;
    m.num_joints = 7;
    m.position_rad.assign(7, 0.0);
    m.velocity_rad_s.assign(7, 0.0);
    m.num_fingers = 2;
    m.finger_position_m = {0.04, 0.04};
    samples.push_back({ch::kArmJoints, Encode(m), [m, dnan](int64_t episode, int tick) mutable {
                         m.episode_id = episode, m.tick = tick;
                         m.position_rad.assign(7, dnan);
                         return Encode(m);
                       }});
  }
  {
    joint_command_t m{};
    m.num_joints = 7;
    m.joint_target_rad.assign(7, 0.0);
    m.num_fingers = 2;
    m.finger_target_m = {0.04, 0.04};
    samples.push_back({ch::kJointCommand, Encode(m), [m, dnan](int64_t episode, int tick) mutable {
                         m.episode_id = episode, m.tick = tick;
                         m.joint_target_rad.assign(7, dnan);
                         return Encode(m);
                       }});
  }
}

// The action channels: ARM_COMMAND, ACTION_SLOW and ACTION_FAST.
void AddActionSamples(std::vector<ChannelSample>& samples) {
  using namespace ems;
  const float fnan = std::nanf("");
  {
    arm_command_t m{};
    m.action_dim = 7;
    m.action.assign(7, 0.0f);
    m.source = arm_command_t::SOURCE_FAST;
    samples.push_back({ch::kArmCommand, Encode(m), [m, fnan](int64_t episode, int tick) mutable {
                         m.episode_id = episode, m.tick = tick;
                         m.action.assign(7, fnan);
                         return Encode(m);
                       }});
  }
  for (const char* channel : {ch::kActionSlow, ch::kActionFast}) {
    action_chunk_t m{};
    m.num_actions = 5;
    m.action_dim = 7;
    m.actions.assign(5, std::vector<float>(7, 0.0f));
    m.num_executable = 5;
    m.source = std::string(channel) == ch::kActionSlow ? action_chunk_t::SOURCE_SLOW : action_chunk_t::SOURCE_FAST;
    samples.push_back({channel, Encode(m), [m, fnan](int64_t episode, int tick) mutable {
                         m.episode_id = episode, m.observation_tick = tick;
                         m.actions.assign(5, std::vector<float>(7, fnan));
                         return Encode(m);
                       }});
  }
}

std::vector<ChannelSample> Samples() {
  using namespace ems;
  std::vector<ChannelSample> samples;
  AddStateSamples(samples);
  AddActionSamples(samples);
  samples.push_back({ch::kCameras, Encode(camera_frame_t{}), {}});
  samples.push_back({ch::kSwitchDecision, Encode(switch_decision_t{}), {}});
  samples.push_back({ch::kBoundary, Encode(boundary_t{}), {}});
  samples.push_back({ch::kTask, Encode(task_t{}), {}});
  samples.push_back({ch::kEpisode, Encode(episode_t{}), {}});
  samples.push_back({ch::kEpisodeControl, Encode(episode_control_t{}), {}});
  return samples;
}

std::string ReadText(const fs::path& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The episodes of a run's results.json without their wall-clock fields.
nlohmann::json Episodes(const fs::path& run) {
  nlohmann::json episodes = nlohmann::json::parse(std::ifstream(run / "results.json")).at("episodes");
  for (nlohmann::json& e : episodes) {
    for (const char* wall : {"inference_s_slow", "inference_s_fast", "wait_s"}) e.erase(wall);
  }
  return episodes;
}

std::vector<std::string> LaunchArgs(const std::string& bin, const fs::path& run, const std::string& url,
                                    int camera_port, const std::string& tasks, int trials) {
  std::vector<std::string> args = {bin + "/ems_launch",
                                   "experiments/expert/fixed_switching.yaml",
                                   "--out",
                                   run.string(),
                                   "--quiet",
                                   "--set",
                                   "lcm_url=" + url,
                                   "--set",
                                   "lcm_bus_ports={CAMERAS: " + std::to_string(camera_port) + "}",
                                   "--set",
                                   "log.cameras=false",
                                   "--set",
                                   "trials=" + std::to_string(trials)};
  if (!tasks.empty()) args.insert(args.end(), {"--set", "tasks=[" + tasks + "]"});
  return args;
}

// The newest episode and tick the sim has published, heard on the fuzzed run's bus.
struct Watcher {
  std::atomic<int64_t> episode{-1};
  std::atomic<int> tick{-1};
  void OnState(const lcm::ReceiveBuffer* buffer, const std::string&) {
    ems::sim_state_t m;
    const auto* data = static_cast<const uint8_t*>(buffer->data);
    if (ems::lcmtypes::WireLengthsFit("sim_state_t", data, buffer->data_size) &&
        m.decode(buffer->data, 0, static_cast<int>(buffer->data_size)) >= 0 &&
        std::isfinite(m.qpos.empty() ? 0.0 : m.qpos[0])) {
      episode = m.episode_id;
      tick = m.tick;
    }
  }
};

// One round of hostile datagrams: on every channel one random, one of another type, one
// truncated, one with every length near 2^28, and two with NaN (or another random one).
class Fuzzer {
 public:
  Fuzzer(lcm::LCM& bus, lcm::LCM& camera_bus) : bus_(bus), camera_bus_(camera_bus), samples_(Samples()) {}

  void Round(int64_t episode, int tick) {
    for (size_t i = 0; i < samples_.size(); ++i) {
      const ChannelSample& s = samples_[i];
      lcm::LCM& to = s.channel == ch::kCameras ? camera_bus_ : bus_;
      Sent& count = sent_[s.channel];
      const auto publish = [&](const std::vector<uint8_t>& bytes) {
        to.publish(s.channel, bytes.data(), static_cast<unsigned int>(bytes.size()));
      };
      for (uint8_t& b : random_) b = static_cast<uint8_t>(rng_());
      random_.resize(8 + rng_() % 392);
      publish(random_), ++count.random;
      publish(samples_[(i + 1) % samples_.size()].real), ++count.wrong_type;  // another type's fingerprint
      std::vector<uint8_t> cut = s.real;
      cut.resize(8 + rng_() % std::max<size_t>(1, cut.size() - 8));
      publish(cut), ++count.truncated;
      // Every byte after the fingerprint 0x10: each int32 length near 2^28 (refused by
      // the length check), or for a type with no length (boundary_t) a well-formed
      // message of episode 0x1010... that nobody announced (stale to every process).
      std::vector<uint8_t> forged = s.real;
      forged.resize(std::max<size_t>(forged.size(), 64));
      std::fill(forged.begin() + 8, forged.end(), uint8_t{0x10});
      publish(forged), ++count.oversized;
      if (s.nan) {
        publish(s.nan(episode, tick)), publish(s.nan(episode, tick + 1));
        count.nan += 2;
      } else {
        random_.resize(8 + rng_() % 392);
        for (uint8_t& b : random_) b = static_cast<uint8_t>(rng_());
        publish(random_), ++count.random;
      }
    }
  }

  const std::map<std::string, Sent>& sent() const { return sent_; }

 private:
  lcm::LCM& bus_;
  lcm::LCM& camera_bus_;
  const std::vector<ChannelSample> samples_;
  std::map<std::string, Sent> sent_;
  std::mt19937_64 rng_{17};
  std::vector<uint8_t> random_ = std::vector<uint8_t>(400);
};

struct RunOutcome {
  int exit_code = 0;
  double wall_s = 0;
};

RunOutcome CleanRun(const std::string& bin, const fs::path& out, const std::string& tasks, int trials) {
  using namespace ems;
  const int port = launcher::PickFreeUdpPort(), camera_port = launcher::PickFreeUdpPort();
  std::printf("clean run ...\n");
  std::fflush(stdout);
  const auto start = std::chrono::steady_clock::now();
  RunOutcome outcome;
  outcome.exit_code = launcher::WaitForExit(
      launcher::SpawnCommand(LaunchArgs(bin, out / "clean", launcher::LocalLcmUrl(port), camera_port, tasks, trials),
                             (out / "clean.out").string()));
  outcome.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (outcome.exit_code != 0) throw std::runtime_error("the clean run failed (" + (out / "clean.out").string() + ")");
  return outcome;
}

// The run on the same seeds with a round of hostile datagrams every pause_ms once the
// sim publishes: about 1000 datagrams per channel and second (a flood that overran the
// sockets' buffers would drop genuine messages too, which tests the network, not the
// processes).
RunOutcome FuzzedRun(const std::string& bin, const fs::path& out, const std::string& tasks, int trials, double pause_ms,
                     long long per_channel, std::map<std::string, Sent>* sent) {
  using namespace ems;
  int port = launcher::PickFreeUdpPort(), camera_port = launcher::PickFreeUdpPort();
  while (camera_port == port) camera_port = launcher::PickFreeUdpPort();
  const std::string url = launcher::LocalLcmUrl(port);
  lcm::LCM bus(url), camera_bus(launcher::LocalLcmUrl(camera_port));
  if (!bus.good() || !camera_bus.good()) throw std::runtime_error("cannot open the LCM URLs");
  Watcher watcher;
  bus.subscribe(ch::kSimState, &Watcher::OnState, &watcher);
  std::atomic<bool> done{false};
  std::thread handler([&] {
    while (!done) bus.handleTimeout(20);
  });
  std::printf("fuzzed run (at least %lld datagrams per channel) ...\n", per_channel);
  std::fflush(stdout);
  const auto start = std::chrono::steady_clock::now();
  const pid_t launcher_pid = launcher::SpawnCommand(LaunchArgs(bin, out / "fuzzed", url, camera_port, tasks, trials),
                                                    (out / "fuzzed.out").string());
  Fuzzer fuzzer(bus, camera_bus);
  int status = 0;
  while (waitpid(launcher_pid, &status, WNOHANG) != launcher_pid) {
    if (watcher.tick < 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      continue;
    }
    fuzzer.Round(watcher.episode, watcher.tick);
    std::this_thread::sleep_for(std::chrono::duration<double, std::milli>(pause_ms));
  }
  done = true;
  handler.join();
  *sent = fuzzer.sent();
  RunOutcome outcome;
  outcome.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  outcome.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return outcome;
}

// The datagrams sent per channel; the least total.
long long PrintSent(const std::map<std::string, Sent>& sent) {
  std::printf(
      "\n| channel | random | wrong type | truncated | 0x10-filled | NaN | total |\n|---|---|---|---|---|---|---|\n");
  long long least = -1;
  for (const auto& [channel, s] : sent) {
    std::printf("| %s | %lld | %lld | %lld | %lld | %lld | %lld |\n", channel.c_str(), s.random, s.wrong_type,
                s.truncated, s.oversized, s.nan, s.total());
    least = least < 0 ? s.total() : std::min(least, s.total());
  }
  return least;
}

// What each process counted and refused (results.json "processes").
void PrintRefusals(const fs::path& run) {
  const nlohmann::json results = nlohmann::json::parse(std::ifstream(run / "results.json"));
  std::printf("\n| process | incarnations | bad messages | stale | rejected actions |\n|---|---|---|---|---|\n");
  for (const auto& [name, p] : results.at("processes").items()) {
    std::printf("| %s | %d | %lld | %lld | %lld |\n", name.c_str(), p.at("incarnations").get<int>(),
                p.at("bad_messages").get<long long>(), p.at("stale_messages").get<long long>(),
                p.at("rejected_actions").get<long long>());
  }
}

// Episodes of the fuzzed run that differ from the clean run's, each printed.
size_t DifferingEpisodes(const nlohmann::json& clean, const nlohmann::json& fuzzed) {
  size_t differ = 0;
  for (size_t i = 0; i < clean.size(); ++i) {
    if (i >= fuzzed.size() || clean[i] != fuzzed[i]) {
      ++differ;
      std::printf("episode %zu differs:\n  clean  %s\n  fuzzed %s\n", i + 1, clean[i].dump().c_str(),
                  i < fuzzed.size() ? fuzzed[i].dump().c_str() : "(missing)");
    }
  }
  return differ;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace ems;
  return ems::procs::RunMain("ems bench fuzz", [&] {
    procs::Flags flags(argc, argv, kUsage, {"per-channel", "tasks", "trials", "out", "pause-ms"}, {});
    const double pause_ms = flags.GetDouble("pause-ms", 4.0);
    const long long per_channel = flags.GetInt64("per-channel", 10000);
    const std::string tasks = flags.Get("tasks", "");
    const int trials = flags.GetInt("trials", 1);
    const fs::path out = flags.Get("out", "runs/bench_fuzz");
    const std::string bin = fs::canonical("/proc/self/exe").parent_path().string();
    launcher::SetRigEnvironment();
    fs::remove_all(out);
    fs::create_directories(out);
    const RunOutcome clean_run = CleanRun(bin, out, tasks, trials);
    std::map<std::string, Sent> sent;
    const RunOutcome fuzzed_run = FuzzedRun(bin, out, tasks, trials, pause_ms, per_channel, &sent);
    const long long least = PrintSent(sent);
    PrintRefusals(out / "fuzzed");
    const std::string events = ReadText(out / "fuzzed" / "events.txt");
    long long respawns = 0;
    for (size_t at = events.find("respawned"); at != std::string::npos; at = events.find("respawned", at + 1)) {
      ++respawns;
    }
    const nlohmann::json clean = Episodes(out / "clean");
    const size_t differ = DifferingEpisodes(clean, Episodes(out / "fuzzed"));
    std::printf(
        "\nclean run %.1f s, fuzzed run %.1f s (launcher exit %d); least per channel %lld (asked %lld); "
        "respawns %lld; %zu of %zu episodes equal the clean run's\n",
        clean_run.wall_s, fuzzed_run.wall_s, fuzzed_run.exit_code, least, per_channel, respawns, clean.size() - differ,
        clean.size());
    if (least < per_channel) std::printf("note: fewer than asked on some channel: raise --trials\n");
    return fuzzed_run.exit_code == 0 && respawns == 0 && differ == 0 ? 0 : 1;
  });
}
