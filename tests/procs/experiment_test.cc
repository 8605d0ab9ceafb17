// Experiment files resolve into process commands: the random behaviour switcher's
// settings reach the switcher's command line, and bad values are errors naming the key.
#include <netinet/in.h>
#include <signal.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "lcmtypes/buses.h"
#include "lcmtypes/channels.h"
#include "learning/config_archive.h"
#include "learning/latency_model.h"
#include "learning/policy.h"
#include "learning/switcher.h"
#include "procs/runtime/launcher/experiment.h"
#include "procs/runtime/launcher/supervisor.h"
#include "procs/runtime/node/process_config.h"
#include "tests/test_temp.h"

namespace ems::launcher {
namespace {

std::string WriteExperiment(const std::string& name, const std::string& text) {
  const std::string path = ems::testing::TempPath("experiment_test_" + name + ".yaml");
  std::ofstream(path) << text;
  return path;
}

const ProcessSpec& Process(const Experiment& experiment, const std::string& name) {
  for (const ProcessSpec& spec : experiment.processes) {
    if (spec.name == name) return spec;
  }
  throw std::runtime_error("no process " + name);
}

std::string FlagValue(const std::vector<std::string>& argv, const std::string& flag) {
  const auto it = std::find(argv.begin(), argv.end(), flag);
  return it != argv.end() && it + 1 != argv.end() ? *(it + 1) : "";
}

// The launcher's error for the experiment at `path` with `overrides`, or "no error".
std::string LoadError(const std::string& path, const std::vector<std::string>& overrides) {
  try {
    LoadExperiment(path, overrides, "/bin", "/tmp/run", "udpm://239.255.76.67:7667?ttl=0");
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "no error";
}

constexpr const char* kRandom =
    "experiment: random_switching\n"
    "tasks: [red_cube_on_plate]\n"
    "slow_policy: {kind: expert, executable: 5, redundant: 1}\n"
    "fast_policy: {kind: expert, executable: 1, redundant: 0}\n"
    "switcher: {kind: random, slow_probability: 0.25, seed: 11}\n";

TEST(Experiment, RandomSwitcherSettingsReachTheSwitchersConfigFile) {
  const std::string dir = ems::testing::TempDir();
  const std::string path = WriteExperiment("random", kRandom);
  const Experiment experiment = LoadExperiment(path, {}, "/bin", dir, "udpm://239.255.76.67:7667?ttl=0");
  const ProcessSpec& spec = Process(experiment, "switcher");
  EXPECT_EQ(spec.config_path, dir + "/config/switcher.json");
  EXPECT_EQ(FlagValue(spec.argv, "--config"), spec.config_path);
  EXPECT_EQ(FlagValue(spec.argv, "--kind"), "");  // no rebuilt argv
  // The file, read back as the switcher process reads it.
  WriteProcessConfigs(experiment);
  const auto config = procs::ReadProcessConfig<learning::SwitcherConfig>(spec.config_path);
  EXPECT_EQ(config.kind, "random");
  EXPECT_EQ(config.slow_probability, 0.25);
  EXPECT_EQ(config.seed, 11u);
  EXPECT_EQ(config.slow_chunk_length, 5);          // slow_policy.executable
  EXPECT_TRUE(config.slow_probabilities.empty());  // no mixture unless asked
  EXPECT_EQ(spec.config, learning::ConfigToJson(config));
  const Experiment mixture = LoadExperiment(path, {"switcher.slow_probabilities=[0, 0.1, 0.5, 1]"}, "/bin",
                                            ems::testing::TempDir(), "udpm://239.255.76.67:7667?ttl=0");
  EXPECT_EQ(Process(mixture, "switcher").config["slow_probabilities"], nlohmann::json({0, 0.1, 0.5, 1}));
}

// The sections that are config structs take their defaults from the structs (one
// definition); the keys the launcher derives are not the file's to set.
TEST(Experiment, SectionDefaultsAreTheirStructsDefaults) {
  const std::string path = WriteExperiment("defaults", "experiment: defaults\ntasks: [red_cube_on_plate]\n");
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  const Experiment e = LoadExperiment(path, {}, "/bin", ems::testing::TempDir(), url);
  const YAML::Node& switcher = e.resolved["switcher"];
  std::vector<std::string> keys;
  for (const auto& item : switcher) keys.push_back(item.first.as<std::string>());
  std::vector<std::string> expected = learning::ConfigKeys<learning::SwitcherConfig>();
  expected.erase(std::find(expected.begin(), expected.end(), "slow_chunk_length"));
  EXPECT_EQ(keys, expected);
  EXPECT_EQ(switcher["every_k"].as<int>(), learning::SwitcherConfig().every_k);
  EXPECT_EQ(switcher["slow_probability"].as<double>(), learning::SwitcherConfig().slow_probability);
  EXPECT_EQ(e.resolved["render"]["size"].as<int>(), procs::RendererProcessConfig().size);
  EXPECT_EQ(e.resolved["slow_policy"]["executable"].as<int>(), learning::kSlowSlotExecutable);
  EXPECT_EQ(e.resolved["fast_policy"]["executable"].as<int>(), learning::PolicyConfig().executable_actions);
  EXPECT_EQ(e.resolved["slow_policy"]["websocket"]["image_size"].as<int>(),
            learning::WebsocketPolicyConfig().image_size);
  EXPECT_EQ(e.resolved["fast_policy"]["latency"]["order"].as<std::string>(), learning::LatencyConfig().order);
  for (const char* derived : {"switcher.slow_chunk_length=3", "slow_policy.latency.seed=1",
                              "fast_policy.noise_seed_offset=2", "slow_policy.resync_every_inference=true"}) {
    try {
      LoadExperiment(path, {derived}, "/bin", ems::testing::TempDir(), url);
      ADD_FAILURE() << derived << " was accepted";
    } catch (const std::invalid_argument& error) {
      const std::string key = std::string(derived).substr(0, std::string(derived).find('='));
      EXPECT_NE(std::string(error.what()).find(key + ": unknown key"), std::string::npos) << error.what();
    }
  }
  // The arm driver's section: the DART disturbance of the collection experiments.
  EXPECT_EQ(Process(e, "arm_driver").config,
            learning::ConfigToJson(procs::ArmDriverProcessConfig()));  // off by default
  const Experiment dart = LoadExperiment(
      path, {"arm_driver.perturbation={translation_std: 0.08, rotation_std: 0.03, seed: 4}", "clock=realtime"}, "/bin",
      "/tmp/run", url);
  const auto driver =
      learning::ConfigFromJson<procs::ArmDriverProcessConfig>(Process(dart, "arm_driver").config, "arm_driver");
  EXPECT_EQ(driver.clock, "realtime");
  EXPECT_EQ(driver.perturbation.translation_std, 0.08);
  EXPECT_EQ(driver.perturbation.rotation_std, 0.03);
  EXPECT_EQ(driver.perturbation.seed, 4u);
  EXPECT_THROW(LoadExperiment(path, {"arm_driver.perturbation.rotation_std=-1"}, "/bin", "/tmp/run", url),
               std::invalid_argument);
  EXPECT_THROW(LoadExperiment(path, {"arm_driver.clock=realtime"}, "/bin", "/tmp/run", url), std::invalid_argument);
  // A websocket's image_keys replace the default views rather than adding to them.
  const Experiment one_view =
      LoadExperiment(path, {"slow_policy.websocket.image_keys={agentview: obs/img}"}, "/bin", "/tmp/run", url);
  EXPECT_EQ(Process(one_view, "slow_policy").config["policy"]["websocket"]["image_keys"],
            nlohmann::json({{"agentview", "obs/img"}}));
}

TEST(Experiment, BadRandomSwitcherSettingsAreErrorsNamingTheKey) {
  const std::string path = WriteExperiment("random_bad", kRandom);
  for (const char* bad : {"switcher.slow_probability=1.5", "switcher.seed=-1", "switcher.seed=x"}) {
    try {
      LoadExperiment(path, {bad}, "/bin", ems::testing::TempDir(), "udpm://239.255.76.67:7667?ttl=0");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::exception& error) {
      const std::string what = error.what();
      EXPECT_NE(what.find("switcher"), std::string::npos) << bad << ": " << what;
    }
  }
}

constexpr const char* kRemote =
    "experiment: remote\n"
    "tasks: [red_cube_on_plate]\n"
    "slow_policy: {kind: websocket, executable: 5, redundant: 1,\n"
    "              websocket: {url: 'ws://127.0.0.1:8123', image_size: 96, rig_extras: true}}\n"
    "switcher: {kind: always-slow}\n";

// Kind websocket (issue 14): the settings reach ems_policy as JSON, with every default
// filled in (and recorded so in config.yaml); bad ones are errors naming the key.
TEST(Experiment, WebsocketSettingsReachThePolicysConfigFileAndBadOnesNameTheKey) {
  const std::string path = WriteExperiment("remote", kRemote);
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  const Experiment experiment = LoadExperiment(path, {}, "/bin", "/tmp/run", url);
  const nlohmann::json& slot = Process(experiment, "slow_policy").config;
  EXPECT_EQ(slot.at("slot"), "slow");
  EXPECT_EQ(slot.at("policy").at("kind"), "websocket");
  EXPECT_EQ(slot.at("policy").at("noise_seed_offset"), 0);
  const nlohmann::json& settings = slot.at("policy").at("websocket");
  EXPECT_EQ(settings.at("url"), "ws://127.0.0.1:8123");
  EXPECT_EQ(settings.at("image_size"), 96);
  EXPECT_EQ(settings.at("resize"), "pad");  // the default
  EXPECT_EQ(settings.at("rig_extras"), true);
  EXPECT_EQ(settings.at("state_layout"), nlohmann::json({"ee_pos", "ee_axis_angle", "fingers_signed"}));
  EXPECT_EQ(experiment.resolved["slow_policy"]["websocket"]["state_key"].as<std::string>(), "observation/state");
  const nlohmann::json& fast = Process(experiment, "fast_policy").config;
  EXPECT_EQ(fast.at("policy").at("kind"), "expert");
  EXPECT_EQ(fast.at("policy").at("noise_seed_offset"), learning::kFastSlotExpertSeedOffset);
  EXPECT_EQ(learning::ConfigFromJson<procs::PolicyProcessConfig>(fast, "fast").policy.executable_actions, 1);
  const std::pair<std::string, std::string> bad[] = {
      {"slow_policy.websocket.bogus=1", "slow_policy.websocket.bogus: unknown key"},
      {"slow_policy.websocket.image_size=8", "slow_policy: websocket.image_size: must be 16..1024 px, got 8"},
      {"slow_policy.websocket.url=localhost:80", "slow_policy: websocket.url: expected ws://HOST:PORT[/PATH]"},
      {"slow_policy.websocket.state_layout=[ee_pos, knee]", "slow_policy: websocket.state_layout: unknown part 'knee'"},
      {"slow_policy.websocket.request_timeout_s=abc", "slow_policy.websocket.request_timeout_s: cannot read"},
      {"slow_policy.websocket=5", "slow_policy.websocket: expected a mapping"},
  };
  for (const auto& [assignment, expected] : bad) {
    try {
      LoadExperiment(path, {assignment}, "/bin", "/tmp/run", url);
      ADD_FAILURE() << assignment << " was accepted";
    } catch (const std::invalid_argument& error) {
      EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << assignment << ": " << error.what();
    }
  }
}

TEST(Experiment, EpisodeOrderReachesTheRunnerAndIsChecked) {
  const std::string path = WriteExperiment("order", kRandom);
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  const nlohmann::json runner = Process(LoadExperiment(path, {}, "/bin", "/tmp/run", url), "runner").config;
  EXPECT_EQ(runner["order"], "tasks");
  EXPECT_EQ(runner["out"], "/tmp/run/results.json");
  EXPECT_EQ(runner["tasks"], nlohmann::json({"red_cube_on_plate"}));
  EXPECT_EQ(runner["seed_base"], 100000);
  EXPECT_EQ(Process(LoadExperiment(path, {"order=trials"}, "/bin", "/tmp/run", url), "runner").config["order"],
            "trials");
  EXPECT_THROW(LoadExperiment(path, {"order=random"}, "/bin", "/tmp/run", url), std::exception);
}

// The experiment's `robot` reaches the arm driver's config and the state estimator's
// command line, and must be the arm its tasks are set for.
TEST(Experiment, RobotReachesTheArmDriverAndStateEstimatorAndMustMatchTheTasks) {
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  const std::string panda = WriteExperiment("robot_panda", kRandom);
  const Experiment spatial = LoadExperiment(panda, {}, "/bin", "/tmp/run", url);
  EXPECT_EQ(Process(spatial, "arm_driver").config["robot"], "panda");
  EXPECT_EQ(FlagValue(Process(spatial, "state_estimator").argv, "--robot"), "panda");
  const std::string rm75 = WriteExperiment("robot_rm75",
                                           "experiment: rm75\n"
                                           "robot: rm75\n"
                                           "suite: single_arm\n"
                                           "slow_policy: {kind: expert, executable: 5, redundant: 1}\n"
                                           "switcher: {kind: always-slow}\n");
  const Experiment single_arm = LoadExperiment(rm75, {}, "/bin", "/tmp/run", url);
  EXPECT_EQ(Process(single_arm, "arm_driver").config["robot"], "rm75");
  EXPECT_EQ(FlagValue(Process(single_arm, "state_estimator").argv, "--robot"), "rm75");
  // A Panda experiment on the RM75's tasks, an RM75 one on the Panda's, an unknown arm.
  EXPECT_NE(LoadError(rm75, {"robot=panda"}).find("task simple_bottle_in_basket is set for robot rm75"),
            std::string::npos);
  EXPECT_NE(LoadError(panda, {"robot=rm75"}).find("task red_cube_on_plate is set for robot panda"), std::string::npos);
  EXPECT_NE(LoadError(panda, {"robot=ur5"}).find("expected panda or rm75"), std::string::npos);
  // A two-arm task: 14-D actions through the fuser; a learned model must act for two
  // arms, a remote policy cannot.
  const std::string both_wrists = "render.cameras=[agentview, left_eye_in_hand, right_eye_in_hand]";
  const Experiment dual =
      LoadExperiment(rm75, {"suite=dual_arm", "fast_policy.kind=expert", both_wrists}, "/bin", "/tmp/run", url);
  EXPECT_EQ(Process(dual, "fuser").config["action_dim"], 14);
  EXPECT_EQ(Process(single_arm, "fuser").config["action_dim"], 7);
  EXPECT_NE(LoadError(rm75, {"suite=dual_arm", both_wrists, "slow_policy.kind=ems-model",
                             std::string("slow_policy.model=") + EMS_SOURCE_DIR + "/models/s2"})
                .find("models/s2 acts for 1 arm(s), the tasks have 2"),
            std::string::npos);
  EXPECT_NE(LoadError(rm75, {"suite=dual_arm", both_wrists, "slow_policy.kind=websocket"})
                .find("needs kind expert, ems-model or torchscript"),
            std::string::npos);
  // The single-arm wrist camera is not in a two-arm scene: named in the error.
  EXPECT_NE(LoadError(rm75, {"suite=dual_arm"}).find("no camera 'eye_in_hand'"), std::string::npos);
}

// A model trained with a target shift (manifest action_lead) reaches the fuser as its
// slot's lead, for a queue that runs on while it computes; with an arm that holds
// meanwhile it is refused.
TEST(Experiment, AModelsActionLeadReachesTheFuserAndNeedsAQueueThatContinues) {
  const std::string model = ems::testing::TempPath("lead_model");
  std::filesystem::remove_all(model);
  std::filesystem::create_directories(model);
  const std::string bundled = std::string(EMS_SOURCE_DIR) + "/models/s2";
  std::filesystem::create_symlink(bundled + "/model.pt", model + "/model.pt");
  nlohmann::json manifest = nlohmann::json::parse(std::ifstream(bundled + "/manifest.json"));
  manifest["action_lead"] = 3;
  std::ofstream(model + "/manifest.json") << manifest.dump();
  const std::string path = WriteExperiment("lead", kRandom);
  const std::vector<std::string> learned = {"slow_policy.kind=ems-model", "slow_policy.model=" + model,
                                            "slow_policy.executable=8"};
  EXPECT_NE(LoadError(path, learned)
                .find("predicts from 3 ticks ahead of its observation (manifest action_lead, "
                      "ems train --target-shift): it needs while_waiting: continue"),
            std::string::npos)
      << LoadError(path, learned);
  std::vector<std::string> prefetching = learned;
  prefetching.insert(prefetching.end(), {"while_waiting=continue", "prefetch_ticks=3"});
  const Experiment experiment =
      LoadExperiment(path, prefetching, "/bin", ems::testing::TempDir(), "udpm://239.255.76.67:7667?ttl=0");
  EXPECT_EQ(Process(experiment, "fuser").config["slow_action_lead"], 3);
  EXPECT_EQ(Process(experiment, "fuser").config["fast_action_lead"], 0);
}

// A learned switcher decides on the state of the arms, and robot, it was trained for:
// the launcher refuses any other.
TEST(Experiment, ALearnedSwitcherMustReadTheTasksArmsAndRobot) {
  const std::string dual = WriteExperiment("switcher_arms",
                                           "experiment: dual\n"
                                           "robot: rm75\n"
                                           "suite: dual_arm\n"
                                           "render: {cameras: [agentview, left_eye_in_hand, right_eye_in_hand]}\n"
                                           "slow_policy: {kind: expert, executable: 5, redundant: 1}\n"
                                           "fast_policy: {kind: expert}\n"
                                           "switcher: {kind: always-slow}\n");
  const std::string spatial = WriteExperiment("switcher_arms_spatial", kRandom);
  auto train_dir = [](const std::string& name, const std::string& config) {
    const std::string dir = ems::testing::TempPath("switcher_arms_" + name);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::ofstream(dir + "/train_config.json") << config;
    return dir;
  };
  const std::string both = train_dir("both", R"({"state_features": ["arm1", "held"], "robot": "rm75"})");
  EXPECT_EQ(LoadError(dual, {"switcher.kind=dqn", "switcher.train_dir=" + both}), "no error");
  // The bundled switcher reads one Panda arm.
  EXPECT_NE(
      LoadError(dual, {"switcher.kind=dqn", std::string("switcher.model=") + EMS_SOURCE_DIR + "/models/switcher_dqn"})
          .find("reads the state of 1 arm(s), the tasks have 2 (a two-arm switcher has the state group arm1)"),
      std::string::npos);
  // Its manifest's joint ranges are the Panda's: refused on the RM75.
  const std::string single_arm = WriteExperiment("switcher_arms_rm75",
                                                 "experiment: rm75\n"
                                                 "robot: rm75\n"
                                                 "suite: single_arm\n"
                                                 "slow_policy: {kind: expert, executable: 5, redundant: 1}\n"
                                                 "fast_policy: {kind: expert}\n"
                                                 "switcher: {kind: always-slow}\n");
  EXPECT_NE(LoadError(single_arm,
                      {"switcher.kind=dqn", std::string("switcher.model=") + EMS_SOURCE_DIR + "/models/switcher_dqn"})
                .find("normalises the state for robot panda, the experiment is rm75"),
            std::string::npos);
  const std::string panda = train_dir("panda", R"({"state_features": ["arm1"], "robot": "panda"})");
  EXPECT_NE(LoadError(dual, {"switcher.kind=dqn", "switcher.train_dir=" + panda})
                .find("normalises the state for robot panda, the experiment is rm75"),
            std::string::npos);
  EXPECT_NE(LoadError(spatial, {"switcher.kind=dqn", "switcher.train_dir=" + both})
                .find("reads the state of 2 arm(s), the tasks have 1"),
            std::string::npos);
  const std::string unknown = train_dir("unknown", R"({"robot": "ur5"})");
  EXPECT_NE(LoadError(spatial, {"switcher.kind=dqn", "switcher.train_dir=" + unknown}).find("expected panda or rm75"),
            std::string::npos);
}

TEST(Experiment, LogWithoutCamerasSubscribesTheLoggerToEveryOtherChannel) {
  const std::string path = WriteExperiment("log_cameras", kRandom);
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  const std::vector<std::string> all =
      Process(LoadExperiment(path, {"lcm_buses=shared"}, "/bin", "/tmp/run", url), "lcm-logger").argv;
  EXPECT_EQ(all, (std::vector<std::string>{"lcm-logger", "--lcm-url=" + url, "--force", "--quiet",
                                           "--flush-interval=20", "/tmp/run/log.lcm"}));
  const std::vector<std::string> no_cameras =
      Process(LoadExperiment(path, {"lcm_buses=shared", "log.cameras=false"}, "/bin", "/tmp/run", url), "lcm-logger")
          .argv;
  EXPECT_EQ(no_cameras,
            (std::vector<std::string>{"lcm-logger", "--lcm-url=" + url, "--force", "--quiet", "--flush-interval=20",
                                      "--channel=(?!CAMERAS$).*", "/tmp/run/log.lcm"}));
}

// A run's port is outside the kernel's ephemeral range, so no socket that sends before
// binding (every LCM publisher's) can be given it between the pick and the run's bind;
// and it is free: a plain bind to it succeeds.
TEST(Experiment, PickedPortsAreFreeAndOutsideTheEphemeralRange) {
  const auto [low, high] = EphemeralPortRange();
  ASSERT_LE(low, high);
  for (int i = 0; i < 20; ++i) {
    const int port = PickFreeUdpPort();
    EXPECT_TRUE((port >= 10000 && port < low) || (port > high && port <= 65535)) << port;
    const int fd = socket(AF_INET, SOCK_DGRAM, 0);
    ASSERT_GE(fd, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_ANY);
    address.sin_port = htons(static_cast<uint16_t>(port));
    EXPECT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)), 0) << port;
    close(fd);
  }
}

// A respawned logger's file: a part beside the first, which LcmLogReader merges with log.lcm.
TEST(Experiment, RespawnedLoggersWriteNumberedPartsBesideTheirLog) {
  EXPECT_EQ(LogPartPath("/tmp/run/log.lcm", 1), "/tmp/run/log.part1.lcm");
  EXPECT_EQ(LogPartPath("/tmp/run/log.CAMERAS.lcm", 2), "/tmp/run/log.CAMERAS.part2.lcm");
}

// Issue 19: by default CAMERAS travels on a port of its own, which every process is
// told and a second stock lcm-logger records beside log.lcm.
TEST(Experiment, CamerasBusGivesEveryProcessThePlanAndItsOwnLogger) {
  const std::string path = WriteExperiment("buses", kRandom);
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  const Experiment e = LoadExperiment(path, {"lcm_bus_ports={CAMERAS: 7700}"}, "/bin", "/tmp/run", url);
  EXPECT_EQ(e.bus_ports, (std::map<std::string, int>{{ems::channels::kCameras, 7700}}));
  for (const char* name : {"sim", "renderer", "fast_policy", "fuser", "runner"}) {
    EXPECT_EQ(FlagValue(Process(e, name).argv, "--lcm-buses"), "CAMERAS=7700") << name;
    EXPECT_EQ(FlagValue(Process(e, name).argv, "--lcm-url"), url) << name;
  }
  EXPECT_EQ(Process(e, "lcm-logger").argv,
            (std::vector<std::string>{"lcm-logger", "--lcm-url=" + url, "--force", "--quiet", "--flush-interval=20",
                                      "/tmp/run/log.lcm"}));
  EXPECT_EQ(Process(e, "lcm-logger-CAMERAS").argv,
            (std::vector<std::string>{"lcm-logger", "--lcm-url=udpm://239.255.76.67:7700?ttl=0", "--force", "--quiet",
                                      "--flush-interval=20", "/tmp/run/log.CAMERAS.lcm"}));
  EXPECT_TRUE(Process(e, "lcm-logger-CAMERAS").is_logger);
  // The mirror logger (log.mirror, on by default) records the main URL only, into mirror/log.lcm.
  EXPECT_EQ(Process(e, "lcm-logger-mirror").argv,
            (std::vector<std::string>{"lcm-logger", "--lcm-url=" + url, "--force", "--quiet", "--flush-interval=20",
                                      "/tmp/run/mirror/log.lcm"}));
  EXPECT_TRUE(Process(e, "lcm-logger-mirror").is_logger);
  // Every logger under SCHED_BATCH (log.scheduling: batch); the main loggers 5 nice
  // levels above the rig (log.priority_boost), the redundant mirror at the rig's
  // (log.mirror_priority_boost: 0).
  for (const char* name : {"lcm-logger", "lcm-logger-CAMERAS", "lcm-logger-mirror"}) {
    EXPECT_TRUE(Process(e, name).batch_scheduling) << name;
  }
  EXPECT_EQ(Process(e, "lcm-logger").priority_boost, 5);
  EXPECT_EQ(Process(e, "lcm-logger-CAMERAS").priority_boost, 5);
  EXPECT_EQ(Process(e, "lcm-logger-mirror").priority_boost, 0);
  EXPECT_FALSE(Process(e, "sim").batch_scheduling);
  const Experiment normal =
      LoadExperiment(path, {"log.scheduling=normal", "log.mirror_priority_boost=5"}, "/bin", "/tmp/run", url);
  EXPECT_FALSE(Process(normal, "lcm-logger").batch_scheduling);
  EXPECT_FALSE(Process(normal, "lcm-logger-mirror").batch_scheduling);
  EXPECT_EQ(Process(normal, "lcm-logger-mirror").priority_boost, 5);
  // In either clock.
  const Experiment realtime = LoadExperiment(path, {"clock=realtime"}, "/bin", "/tmp/run", url);
  EXPECT_TRUE(Process(realtime, "lcm-logger").batch_scheduling);
  EXPECT_TRUE(Process(realtime, "lcm-logger-mirror").batch_scheduling);
  for (const ProcessSpec& spec : LoadExperiment(path, {"log.mirror=false"}, "/bin", "/tmp/run", url).processes) {
    EXPECT_NE(spec.name, "lcm-logger-mirror");
  }
  EXPECT_EQ(Process(e, "lcm-logger").restart.when, "on-failure");  // respawned into log.part<k>.lcm
  EXPECT_EQ(e.resolved["lcm_bus_ports"][ems::channels::kCameras].as<int>(), 7700);
  // Picked ports never reuse the run's own.
  const Experiment picked = LoadExperiment(path, {}, "/bin", "/tmp/run", url);
  ASSERT_EQ(picked.bus_ports.count(ems::channels::kCameras), 1u);
  EXPECT_NE(picked.bus_ports.at(ems::channels::kCameras), 7667);
  // Without camera logging the frames still travel on their bus, unrecorded.
  const Experiment unlogged = LoadExperiment(path, {"log.cameras=false"}, "/bin", "/tmp/run", url);
  for (const ProcessSpec& spec : unlogged.processes) EXPECT_NE(spec.name, "lcm-logger-CAMERAS");
  const Experiment shared = LoadExperiment(path, {"lcm_buses=shared"}, "/bin", "/tmp/run", url);
  EXPECT_TRUE(shared.bus_ports.empty());
  EXPECT_EQ(FlagValue(Process(shared, "sim").argv, "--lcm-buses"), "");
  // split: the per-tick channels with few readers on buses of their own, each logged apart.
  const Experiment split = LoadExperiment(path, {"lcm_buses=split"}, "/bin", "/tmp/run", url);
  std::set<std::string> split_channels;
  for (const auto& [channel, port] : split.bus_ports) {
    split_channels.insert(channel);
    EXPECT_NE(port, 7667) << channel;
    EXPECT_EQ(Process(split, "lcm-logger-" + channel).argv.back(), "/tmp/run/log." + channel + ".lcm");
  }
  EXPECT_EQ(split_channels, (std::set<std::string>{ems::channels::kCameras, ems::channels::kSimState,
                                                   ems::channels::kArmJoints, ems::channels::kJointCommand}));
  EXPECT_EQ(FlagValue(Process(split, "arm_driver").argv, "--lcm-buses"), ems::buses::Format(split.bus_ports));
  // Each bus but the camera frames' has a mirror logger too (log.mirror, on by default).
  for (const char* channel : {ems::channels::kSimState, ems::channels::kArmJoints, ems::channels::kJointCommand}) {
    const ProcessSpec& mirror = Process(split, std::string("lcm-logger-mirror-") + channel);
    EXPECT_EQ(mirror.argv.back(), std::string("/tmp/run/mirror/log.") + channel + ".lcm");
    // A bus's logger as the main one, its mirror as the main mirror: batch, 5 and 0 levels.
    EXPECT_TRUE(mirror.batch_scheduling);
    EXPECT_EQ(mirror.priority_boost, 0) << channel;
    EXPECT_TRUE(Process(split, std::string("lcm-logger-") + channel).batch_scheduling);
    EXPECT_EQ(Process(split, std::string("lcm-logger-") + channel).priority_boost, 5) << channel;
    EXPECT_EQ(mirror.argv[1], Process(split, std::string("lcm-logger-") + channel).argv[1]);  // --lcm-url=<its bus>
    EXPECT_TRUE(mirror.is_logger);
  }
  for (const ProcessSpec& spec : split.processes) EXPECT_NE(spec.name, "lcm-logger-mirror-CAMERAS");
  EXPECT_THROW(LoadExperiment(path, {"lcm_buses=per-channel"}, "/bin", "/tmp/run", url), std::invalid_argument);
  EXPECT_THROW(LoadExperiment(path, {"lcm_bus_ports={SIM_STATE: 7701}"}, "/bin", "/tmp/run", url),
               std::invalid_argument);
  EXPECT_THROW(LoadExperiment(path, {"lcm_bus_ports={CAMERAS: 70000}"}, "/bin", "/tmp/run", url),
               std::invalid_argument);
}

// Issue 17, defects 8 and 10: inputs that used to start a run that stalls (or to fail
// with a yaml-cpp message) are errors naming the file and key, before any process starts.
TEST(Experiment, BadValuesAreErrorsNamingTheKeyBeforeAnyProcessStarts) {
  const std::string path = WriteExperiment("bad_values", kRandom);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"render.size=-5", "render.size: must be 16..1024 px, got -5"},
      {"render.cameras=[nosuchcam]", "render.cameras: no camera 'nosuchcam' in the scene (known: "},
      {"render.jpeg_quality=101", "render.jpeg_quality: must be 0 (raw RGB) or 1..100"},
      {"timeouts.stall_s=-1", "timeouts.stall_s: must be > 0 s"},
      {"timeouts.hold_after=0", "timeouts.hold_after: must be at least 1"},
      {"processes.sim.host=robot2", "processes.sim.host: no host 'robot2' under hosts"},
      {"processes.sim.hots=robot2", "processes.sim.hots: unknown key (known: enabled, restart, flags, host)"},
      {"hosts={gpu: {netns: ems_no_such_namespace}}", "hosts.gpu.netns: no network namespace 'ems_no_such_namespace'"},
      {"hosts={gpu: {}}", "hosts.gpu: needs one of netns: NS or ssh: USER@HOST"},
      {"hosts={gpu: {netns: a, ssh: b}}", "hosts.gpu: needs one of netns: NS or ssh: USER@HOST"},
      {"hosts={gpu: {sssh: b}}", "hosts.gpu.sssh: unknown key (known: netns, ssh, ssh_options)"},
      {"hosts={gpu: {ssh: -oProxyCommand=x}}", "hosts.gpu.ssh: expected USER@HOST or HOST"},
      {"hosts={gpu: {netns: a, ssh_options: [-v]}}", "hosts.gpu.ssh_options: only an ssh host has ssh options"},
      // Nothing listens on port 1: ssh is refused at once, and the run never starts.
      {"hosts={gpu: {ssh: root@127.0.0.1, ssh_options: [-p, '1']}}",
       "hosts.gpu.ssh: cannot run a command on root@127.0.0.1 (ssh -T -o BatchMode=yes -o ConnectTimeout=10 -p 1 "
       "root@127.0.0.1 -- true exited 255: ssh: connect to host 127.0.0.1 port 1: Connection refused)"},
      {"lcm_ttl=2", "lcm_ttl: must be 0 (this host only) or 1"},
      {"log.priority_boost=25", "log.priority_boost: must be 0..19 nice levels"},
      {"log.mirror_priority_boost=-3", "log.mirror_priority_boost: must be 0..19 nice levels"},
      {"log.scheduling=idle", "log.scheduling: must be batch or normal"},
      {"processes.sim.enabled=false", "processes.sim.enabled: the rig cannot run without its sim"},
      {"render=5", "render: expected a mapping"},
      {"slow_policy.latency.kind=gamma", "slow_policy: latency.kind: expected none, fixed"},
      {"slow_policy.latency.colour=red", "slow_policy.latency.colour: unknown key"},
      {"while_waiting=wander", "while_waiting: expected hold (the arm stands still"},
      {"prefetch_ticks=2", "prefetch_ticks: needs while_waiting: continue"},
      {"prefetch_ticks=-1", "prefetch_ticks: must be >= 0"},
      {"fast_prefetch_ticks=2", "fast_prefetch_ticks: needs while_waiting: continue"},
      {"fast_prefetch_ticks=-2", "fast_prefetch_ticks: must be >= 0, or -1 for prefetch_ticks"},
      {"overlap=average", "overlap: overlap must be incoming, linear or exponential, got 'average'"},
      {"overlap_k=-1", "overlap_k: must be a finite number >= 0"},
      {"processes.sim.network={delay_ms: 5}", "processes.sim.network: only a policy"},
      {"processes.slow_policy.network={loss: 1.5}", "processes.slow_policy.network: loss must be in [0, 1]"},
      {"processes.slow_policy.network={delay_ms: -1}", "processes.slow_policy.network: delay_ms must be >= 0"},
      {"processes.fast_policy.network={latency: 5}", "processes.fast_policy.network.latency: unknown key"},
      {"processes.fast_policy.network=5", "processes.fast_policy.network: expected a mapping"},
  };
  for (const auto& [bad, expected] : cases) {
    try {
      LoadExperiment(path, {bad}, "/bin", ems::testing::TempDir(), "udpm://239.255.76.67:7667?ttl=0");
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& error) {
      const std::string what = error.what();
      EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << bad << ": " << what;
      EXPECT_NE(what.find(expected), std::string::npos) << bad << ": " << what;
    }
  }
}

// A policy behind an impaired link (issue 17, multi-host): it gets a port (and bus
// ports) of its own, and a relay between it and the rig carries the channels it reads
// and writes, with the link's settings; the runner waits for the relay's heartbeat too.
TEST(Experiment, NetworkPutsThePolicyOnItsOwnPortBehindARelay) {
  const std::string path = WriteExperiment("network", kRandom);
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  const Experiment e = LoadExperiment(
      path,
      {"lcm_bus_ports={CAMERAS: 7700}",
       "processes.slow_policy.network={delay_ms: 50, jitter_ms: 10, loss: 0.05, duplicate: 0.01, seed: 4}"},
      "/bin", "/tmp/run", url);
  const ProcessSpec& policy = Process(e, "slow_policy");
  const ProcessSpec& relay = Process(e, "slow_policy_link");
  const std::string remote = FlagValue(policy.argv, "--lcm-url");
  EXPECT_NE(remote, url);
  EXPECT_EQ(remote.rfind("udpm://239.255.76.67:", 0), 0u) << remote;
  EXPECT_NE(remote.find("?ttl=0"), std::string::npos) << remote;  // still on this host
  const std::string remote_buses = FlagValue(policy.argv, "--lcm-buses");
  EXPECT_EQ(remote_buses.rfind("CAMERAS=", 0), 0u);
  EXPECT_NE(remote_buses, "CAMERAS=7700");
  EXPECT_EQ(FlagValue(Process(e, "fast_policy").argv, "--lcm-url"), url);  // only the named policy moves
  EXPECT_EQ(relay.argv.front(), "/bin/ems_relay");
  EXPECT_EQ(FlagValue(relay.argv, "--lcm-url"), url);
  EXPECT_EQ(FlagValue(relay.argv, "--lcm-buses"), "CAMERAS=7700");
  EXPECT_EQ(FlagValue(relay.argv, "--remote-url"), remote);
  EXPECT_EQ(FlagValue(relay.argv, "--remote-buses"), remote_buses);
  EXPECT_EQ(FlagValue(relay.argv, "--config"), "/tmp/run/config/slow_policy_link.json");
  const auto c = learning::ConfigFromJson<procs::RelayProcessConfig>(relay.config, "relay");
  EXPECT_EQ(c.to_remote, std::vector<std::string>(
                             {"TASK", "SWITCH_DECISION", "ROBOT_STATE", "SIM_STATE", "CAMERAS", "FUSER_QUEUE"}));
  EXPECT_EQ(c.from_remote, std::vector<std::string>({"ACTION_SLOW", "PROCESS_STATUS"}));
  EXPECT_EQ(c.link.delay_ms, 50);
  EXPECT_EQ(c.link.jitter_ms, 10);
  EXPECT_EQ(c.link.loss, 0.05);
  EXPECT_EQ(c.link.duplicate, 0.01);
  EXPECT_EQ(c.link.reorder, 0);
  EXPECT_EQ(c.link.seed, 4u);
  EXPECT_EQ(c.stats, "/tmp/run/slow_policy_link.json");
  const nlohmann::json expected = Process(e, "runner").config["expect"];
  EXPECT_NE(std::find(expected.begin(), expected.end(), "slow_policy_link"), expected.end()) << expected;
}

TEST(Experiment, ModelledLatencyAndPrefetchReachTheFusersConfigFile) {
  const std::string dir = ems::testing::TempDir();
  const std::string path = WriteExperiment("latency", kRandom);
  const Experiment experiment =
      LoadExperiment(path, {"slow_policy.latency={kind: normal, mean_ms: 100, std_ms: 10}", "latency_seed=5"}, "/bin",
                     dir, "udpm://239.255.76.67:7667?ttl=0");
  const ProcessSpec& spec = Process(experiment, "fuser");
  // The binary, its file, then only the transport (no rebuilt argv).
  EXPECT_EQ(std::vector<std::string>(spec.argv.begin(), spec.argv.begin() + 5),
            std::vector<std::string>({"/bin/ems_fuser", "--config", dir + "/config/fuser.json", "--lcm-url",
                                      "udpm://239.255.76.67:7667?ttl=0"}));
  WriteProcessConfigs(experiment);
  const auto fuser = procs::ReadProcessConfig<procs::FuserProcessConfig>(spec.config_path);
  EXPECT_EQ(fuser.clock, "lockstep");
  EXPECT_EQ(fuser.slow_latency.kind, "normal");
  EXPECT_EQ(fuser.slow_latency.mean_ms, 100.0);
  EXPECT_EQ(fuser.slow_latency.std_ms, 10.0);
  EXPECT_EQ(fuser.slow_latency.seed, 11u);  // 2 latency_seed + 1: the slots draw independently
  EXPECT_EQ(fuser.fast_latency.kind, "none");
  EXPECT_EQ(fuser.fast_latency.seed, 10u);
  EXPECT_EQ(fuser.while_waiting, "hold");
  EXPECT_EQ(fuser.rerequest_s, 1.0);
  EXPECT_EQ(fuser.hold_after, 10);
  EXPECT_TRUE(fuser.fusion);
  // Realtime models latency too (the fuser waits it out in wall time); continue does not.
  const Experiment realtime =
      LoadExperiment(path, {"slow_policy.latency={kind: fixed, mean_ms: 100}", "clock=realtime"}, "/bin",
                     ems::testing::TempDir(), "udpm://239.255.76.67:7667?ttl=0");
  EXPECT_EQ(Process(realtime, "fuser").config["slow_latency"]["kind"], "fixed");
  EXPECT_EQ(Process(realtime, "fuser").config["clock"], "realtime");
  EXPECT_THROW(LoadExperiment(path, {"while_waiting=continue", "clock=realtime"}, "/bin", ems::testing::TempDir(),
                              "udpm://239.255.76.67:7667?ttl=0"),
               std::invalid_argument);
  const Experiment prefetch = LoadExperiment(
      path, {"while_waiting=continue", "prefetch_ticks=3", "fast_prefetch_ticks=0", "overlap=linear", "fusion=false"},
      "/bin", ems::testing::TempDir(), "udpm://239.255.76.67:7667?ttl=0");
  const nlohmann::json& config = Process(prefetch, "fuser").config;
  EXPECT_EQ(config["while_waiting"], "continue");
  EXPECT_EQ(config["prefetch_ticks"], 3);
  EXPECT_EQ(config["fast_prefetch_ticks"], 0);
  EXPECT_EQ(config["overlap"], "linear");
  EXPECT_EQ(config["overlap_k"], 0.01);
  EXPECT_EQ(config["fusion"], false);
  // A process without settings gets no file.
  EXPECT_TRUE(Process(prefetch, "state_estimator").config.is_null());
  EXPECT_EQ(FlagValue(Process(prefetch, "state_estimator").argv, "--config"), "");
  EXPECT_EQ(Process(prefetch, "sim").config["wait_cameras"], true);  // lockstep with rendering
}

TEST(Experiment, AProcessConfigFileThatIsWrongIsAnErrorNamingTheFileAndKey) {
  const std::string dir = ems::testing::TempDir();
  const auto expect_refused = [&](const std::string& text, const std::string& expected) {
    const std::string file = dir + "/fuser.json";
    std::ofstream(file) << text;
    try {
      procs::ReadProcessConfig<procs::FuserProcessConfig>(file);
      ADD_FAILURE() << text << " was accepted";
    } catch (const std::invalid_argument& error) {
      const std::string what = error.what();
      // The parser's own words follow "not JSON (".
      EXPECT_EQ(expected.back() == '(' ? what.substr(0, expected.size()) : what, expected);
    }
  };
  expect_refused("{\"hold_afer\": 3}", dir + "/fuser.json: unknown key 'hold_afer'");
  expect_refused("{\"slow_latency\": {\"mean_ms\": \"slow\"}}",
                 dir + "/fuser.json: slow_latency.mean_ms: expected a number, got \"slow\"");
  expect_refused("{\"hold_after\": 2.5}", dir + "/fuser.json: hold_after: expected an integer, got 2.5");
  expect_refused("{\"hold_after\": ", "--config " + dir + "/fuser.json: not JSON (");
  expect_refused("", "--config " + dir + "/fuser.json: not JSON (");
  try {
    procs::ReadProcessConfig<procs::FuserProcessConfig>(dir + "/missing.json");
    ADD_FAILURE();
  } catch (const std::invalid_argument& error) {
    EXPECT_EQ(std::string(error.what()), "--config " + dir + "/missing.json: cannot read the file");
  }
}

}  // namespace
}  // namespace ems::launcher

namespace ems::launcher {
namespace {

// A logger runs kLoggerPriorityBoost nice levels above the rig's processes where the
// system lets the launcher raise a priority (root here, as ./ems test runs); otherwise
// at the same one. With batch_scheduling it runs under SCHED_BATCH, the rig under the
// launcher's policy.
TEST(Supervisor, LoggersRunAtAHigherPriorityThanTheRig) {
  const std::string dir = ems::testing::TempPath("supervisor_priority");
  std::filesystem::create_directories(dir);
  Supervisor supervisor(dir);
  ProcessSpec logger, rig;
  logger.name = "lcm-logger";
  logger.argv = {"sleep", "30"};
  logger.is_logger = true;
  logger.priority_boost = kLoggerPriorityBoost;
  logger.batch_scheduling = true;
  rig.name = "sim";
  rig.argv = {"sleep", "30"};
  // The test itself is not under SCHED_BATCH, or the logger would inherit it.
  ASSERT_NE(sched_getscheduler(0), SCHED_BATCH);
  supervisor.Start(logger);
  supervisor.Start(rig);
  errno = 0;
  const int logger_nice = getpriority(PRIO_PROCESS, supervisor.child("lcm-logger").pid);
  const int rig_nice = getpriority(PRIO_PROCESS, supervisor.child("sim").pid);
  const int own = getpriority(PRIO_PROCESS, 0);
  const int logger_policy = sched_getscheduler(supervisor.child("lcm-logger").pid);
  const int rig_policy = sched_getscheduler(supervisor.child("sim").pid);
  supervisor.StopAll(1.0);
  EXPECT_EQ(rig_nice, own);
  // log.scheduling: batch, allowed without privileges.
  EXPECT_EQ(logger_policy, SCHED_BATCH);
  EXPECT_EQ(rig_policy, sched_getscheduler(0));
  if (geteuid() == 0) {
    EXPECT_EQ(logger_nice, std::max(-20, own - kLoggerPriorityBoost));
  } else {
    EXPECT_LE(logger_nice, own);
  }
}

// The files the probe's active instances wrote: pid -> the incarnation it was given.
std::map<int, std::string> ActiveProbes(const std::string& dir) {
  std::map<int, std::string> active;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("active.", 0) != 0) continue;
    std::ifstream in(entry.path());
    std::string incarnation;
    in >> incarnation;
    active[std::stoi(name.substr(7))] = incarnation;
  }
  return active;
}

// Polls the supervisor until `done` or 10 s.
template <typename Done>
bool PollUntil(Supervisor& supervisor, Done done) {
  const double deadline = MonotonicNowS() + 10;
  while (!done() && MonotonicNowS() < deadline) {
    supervisor.Poll();
    usleep(5000);
  }
  return done();
}

// A process with a standby: the standby waits unheard (it never writes its file) until
// the active one dies; then it is the one promoted, as incarnation 1, and a new
// standby waits behind it. Stopping the set stops the standby too, without it joining.
TEST(Supervisor, AStandbyTakesOverWhenTheActiveProcessDies) {
  const std::string dir = ems::testing::TempPath("supervisor_standby");
  std::filesystem::create_directories(dir);
  Supervisor supervisor(dir);
  ProcessSpec policy;
  policy.name = "slow_policy";
  policy.argv = {EMS_STANDBY_PROBE, dir};
  policy.standby = true;
  supervisor.Start(policy);
  const pid_t first = supervisor.child("slow_policy").pid;
  const pid_t standby = supervisor.child("slow_policy").standby_pid;
  ASSERT_GT(standby, 0);
  ASSERT_TRUE(PollUntil(supervisor, [&] { return ActiveProbes(dir).size() == 1; }));
  usleep(200000);  // the standby has had time to start: it must still be waiting
  EXPECT_EQ(ActiveProbes(dir), (std::map<int, std::string>{{first, "0"}}));
  kill(first, SIGKILL);
  ASSERT_TRUE(PollUntil(supervisor, [&] { return ActiveProbes(dir).size() == 2; }));
  const Supervisor::Child& child = supervisor.child("slow_policy");
  EXPECT_EQ(child.pid, standby);
  EXPECT_TRUE(child.running);
  EXPECT_EQ(ActiveProbes(dir).at(standby), "1");
  EXPECT_EQ(child.promotions, 1);
  EXPECT_EQ(child.standbys, 2);
  EXPECT_EQ(child.starts, 2);
  const pid_t next_standby = child.standby_pid;
  EXPECT_GT(next_standby, 0);
  EXPECT_NE(next_standby, standby);
  supervisor.StopAll(3.0);
  EXPECT_EQ(supervisor.child("slow_policy").standby_pid, -1);
  EXPECT_EQ(kill(next_standby, 0), -1);     // reaped
  EXPECT_EQ(ActiveProbes(dir).size(), 2u);  // the last standby never joined
  EXPECT_EQ(supervisor.child("slow_policy").last_exit_code, 0);
  const nlohmann::json resources = nlohmann::json::parse(supervisor.ResourcesJson());
  EXPECT_EQ(resources["slow_policy"]["promotions"], 1);
}

// standby: auto is on for the policies in the realtime clock only; a standby for
// anything but a policy, or a value other than auto/true/false, is an error.
TEST(Experiment, PoliciesHaveAStandbyInRealtimeUnlessTurnedOff) {
  const std::string path = ems::testing::TempPath("standby.yaml");
  std::ofstream(path) << "experiment: standby\nsuite: spatial\n";
  const auto load = [&](const std::vector<std::string>& overrides) {
    return LoadExperiment(path, overrides, "/bin", ems::testing::TempDir(), "udpm://239.255.76.67:7667?ttl=0");
  };
  EXPECT_FALSE(Process(load({}), "slow_policy").standby);
  const Experiment realtime = load({"clock=realtime"});
  EXPECT_TRUE(Process(realtime, "slow_policy").standby);
  EXPECT_TRUE(Process(realtime, "fast_policy").standby);
  EXPECT_FALSE(Process(realtime, "sim").standby);
  EXPECT_FALSE(Process(realtime, "fuser").standby);
  EXPECT_FALSE(Process(load({"clock=realtime", "restart.standby=false"}), "slow_policy").standby);
  EXPECT_TRUE(Process(load({"processes.fast_policy.restart.standby=true"}), "fast_policy").standby);
  EXPECT_FALSE(Process(load({"processes.fast_policy.restart.standby=true"}), "slow_policy").standby);
  EXPECT_THROW(load({"processes.sim.restart.standby=true"}), std::invalid_argument);
  EXPECT_THROW(load({"restart.standby=maybe"}), std::invalid_argument);
  EXPECT_THROW(load({"processes.slow_policy.restart.standbye=true"}), std::invalid_argument);
}

}  // namespace
}  // namespace ems::launcher
