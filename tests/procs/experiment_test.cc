// Experiment files resolve into process commands: the random behaviour switcher's
// settings reach the switcher's command line, and bad values are errors naming the key.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "procs/launcher/experiment.h"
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

constexpr const char* kRandom =
    "experiment: random_switching\n"
    "tasks: [red_cube_on_plate]\n"
    "slow_policy: {kind: expert, executable: 5, redundant: 1}\n"
    "fast_policy: {kind: expert, executable: 1, redundant: 0}\n"
    "switcher: {kind: random, slow_probability: 0.25, seed: 11}\n";

TEST(Experiment, RandomSwitcherSettingsReachTheSwitcherCommand) {
  const std::string path = WriteExperiment("random", kRandom);
  const Experiment experiment = LoadExperiment(path, {}, "/bin", ems::testing::TempDir(), "udpm://239.255.76.67:7667?ttl=0");
  const std::vector<std::string>& argv = Process(experiment, "switcher").argv;
  EXPECT_EQ(FlagValue(argv, "--kind"), "random");
  EXPECT_EQ(std::stod(FlagValue(argv, "--slow-probability")), 0.25);
  EXPECT_EQ(FlagValue(argv, "--seed"), "11");
  // Other kinds do not get the random switcher's flags.
  const Experiment fixed = LoadExperiment(path, {"switcher.kind=every-k"}, "/bin", ems::testing::TempDir(),
                                          "udpm://239.255.76.67:7667?ttl=0");
  EXPECT_EQ(FlagValue(Process(fixed, "switcher").argv, "--seed"), "");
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

TEST(Experiment, EpisodeOrderReachesTheRunnerAndIsChecked) {
  const std::string path = WriteExperiment("order", kRandom);
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  EXPECT_EQ(FlagValue(Process(LoadExperiment(path, {}, "/bin", "/tmp/run", url), "runner").argv, "--order"), "tasks");
  EXPECT_EQ(FlagValue(Process(LoadExperiment(path, {"order=trials"}, "/bin", "/tmp/run", url), "runner").argv,
                      "--order"),
            "trials");
  EXPECT_THROW(LoadExperiment(path, {"order=random"}, "/bin", "/tmp/run", url), std::exception);
}

TEST(Experiment, LogWithoutCamerasSubscribesTheLoggerToEveryOtherChannel) {
  const std::string path = WriteExperiment("log_cameras", kRandom);
  const std::string url = "udpm://239.255.76.67:7667?ttl=0";
  const std::vector<std::string> all = Process(LoadExperiment(path, {}, "/bin", "/tmp/run", url), "lcm-logger").argv;
  EXPECT_EQ(all, (std::vector<std::string>{"lcm-logger", "--lcm-url=" + url, "--force", "--quiet", "/tmp/run/log.lcm"}));
  const std::vector<std::string> no_cameras =
      Process(LoadExperiment(path, {"log.cameras=false"}, "/bin", "/tmp/run", url), "lcm-logger").argv;
  EXPECT_EQ(no_cameras, (std::vector<std::string>{"lcm-logger", "--lcm-url=" + url, "--force", "--quiet",
                                                  "--channel=(?!CAMERAS$).*", "/tmp/run/log.lcm"}));
}

}  // namespace
}  // namespace ems::launcher
