#include "procs/runtime/launcher/sweep.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "analysis/run_results.h"
#include "tests/test_temp.h"

namespace ems::launcher {
namespace {

namespace fs = std::filesystem;

// Writes `text` as a sweep file next to an experiment file it can name.
std::string SweepFile(const std::string& name, const std::string& text) {
  const fs::path dir = ems::testing::TempPath("sweep_" + name);
  fs::create_directories(dir);
  std::ofstream(dir / "exp.yaml") << "experiment: exp\nsystem: S2\n";
  std::ofstream(dir / "sweep.yaml") << text;
  fs::current_path(dir);
  return (dir / "sweep.yaml").string();
}

void ExpectRefused(const std::string& text, const std::string& expected) {
  const std::string path = SweepFile("refused", text);
  try {
    LoadSweep(path, "out");
    FAIL() << "expected an error containing: " << expected;
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find(expected), std::string::npos) << error.what();
    EXPECT_NE(std::string(error.what()).find(path), std::string::npos) << error.what();
  }
}

TEST(Sweep, GridIsCrossedInOrderAndTrialsSplitIntoShards) {
  const std::string path = SweepFile("grid", R"(sweep: demo
experiment: exp.yaml
trials: 5
seed_base: 100
shards: 2
set: [log.cameras=false]
grid:
  switcher.every_k: [2, 4]
  fusion: [true, false]
)");
  const SweepPlan plan = LoadSweep(path, "out");
  EXPECT_EQ(plan.name, "demo");
  ASSERT_EQ(plan.settings.size(), 4u);
  EXPECT_EQ(plan.settings[0].id, "s00");
  EXPECT_EQ(plan.settings[1].label, "exp switcher.every_k=2 fusion=false");
  EXPECT_EQ(plan.settings[2].label, "exp switcher.every_k=4 fusion=true");
  EXPECT_EQ(plan.settings[3].sets,
            (std::vector<std::string>{"log.cameras=false", "switcher.every_k=4", "fusion=false"}));
  ASSERT_EQ(plan.shards.size(), 8u);
  // 5 trials in 2 shards: trials [0, 2) and [2, 5), seeds from 100 and 102.
  EXPECT_EQ(plan.shards[0].trials, 2);
  EXPECT_EQ(plan.shards[0].seed_base, 100);
  EXPECT_EQ(plan.shards[1].first_trial, 2);
  EXPECT_EQ(plan.shards[1].trials, 3);
  EXPECT_EQ(plan.shards[1].seed_base, 102);
  EXPECT_EQ(plan.shards[7].id, "s03_1");
  EXPECT_EQ(plan.shards[7].run_dir, (fs::current_path() / "out" / "s03" / "shard1").string());

  const std::vector<std::string> command = ShardCommand(plan, plan.shards[1], "/bin");
  const std::vector<std::string> expected = {"/bin/ems_launch",
                                             (fs::current_path() / "exp.yaml").string(),
                                             "--out",
                                             plan.shards[1].run_dir,
                                             "--quiet",
                                             "--set",
                                             "log.cameras=false",
                                             "--set",
                                             "switcher.every_k=2",
                                             "--set",
                                             "fusion=true",
                                             "--set",
                                             "trials=3",
                                             "--set",
                                             "seed_base=102"};
  EXPECT_EQ(command, expected);
  const nlohmann::json json = SweepJson(plan, "/bin");
  EXPECT_EQ(json.at("shards").size(), 8u);
  EXPECT_EQ(json.at("shards")[1].at("setting"), "s00");
  EXPECT_EQ(json.at("shards")[1].at("command"), expected);
}

TEST(Sweep, ListValuedGridEntriesBecomeFlowYaml) {
  const std::string path = SweepFile("lists", R"(experiment: exp.yaml
trials: 1
grid: {tasks: [[a, b], [c]]}
)");
  const SweepPlan plan = LoadSweep(path, "out");
  EXPECT_EQ(plan.name, "sweep");  // the file's stem
  ASSERT_EQ(plan.settings.size(), 2u);
  EXPECT_EQ(plan.settings[0].sets, std::vector<std::string>{"tasks=[a, b]"});
  EXPECT_EQ(plan.settings[1].sets, std::vector<std::string>{"tasks=[c]"});
}

TEST(Sweep, BadSweepFilesNameTheFileAndKey) {
  ExpectRefused("experiment: exp.yaml\ntrials: 2\ncolour: red\n", "colour: unknown key");
  ExpectRefused("experiment: exp.yaml\n", "trials: is required");
  ExpectRefused("experiment: exp.yaml\ntrials: 0\n", "trials: must be >= 1");
  ExpectRefused("experiment: exp.yaml\ntrials: 2\nshards: 3\n", "shards: must be between 1 and trials (2)");
  ExpectRefused("experiment: exp.yaml\ntrials: 2\ngrid: {switcher.every_k: []}\n", "grid.switcher.every_k");
  ExpectRefused("experiment: nosuch.yaml\ntrials: 2\n", "nosuch.yaml does not exist");
  ExpectRefused("experiment: exp.yaml\ntrials: 2\nbackend: cloud\n", "backend: must be local or slurm");
  ExpectRefused("experiment: exp.yaml\ntrials: 2\nslurm: {gpus: 1}\n", "slurm.gpus: unknown key");
  ExpectRefused("experiment: exp.yaml\ntrials: two\n", "trials: expected an integer");
  ExpectRefused("experiment: exp.yaml\ntrials: 2\nset: [fusion]\n", "'fusion' is not key=value");
}

TEST(Sweep, AShardIsCompleteWhenItsRunnerFinishedEveryPlannedEpisode) {
  const fs::path dir = ems::testing::TempPath("sweep_complete");
  fs::create_directories(dir);
  SweepShard shard;
  shard.run_dir = dir.string();
  EXPECT_FALSE(ShardComplete(shard));  // nothing there
  const std::string progress = (dir / analysis::kRunnerProgressFile).string();
  const nlohmann::json plan = nlohmann::json::array({{"a", 1}, {"a", 2}});
  {
    analysis::RunnerProgressWriter writer(progress, plan);
    writer.Append(analysis::EpisodeRecord{});
    std::ofstream(dir / "results.json") << "{}";
    EXPECT_FALSE(ShardComplete(shard));  // one of two episodes
    writer.Append(analysis::EpisodeRecord{});
  }
  EXPECT_TRUE(ShardComplete(shard));
  std::ofstream(progress, std::ios::trunc) << R"({"plan": [["a", 1]], "epis)";
  EXPECT_FALSE(ShardComplete(shard));  // cut off mid-write
  fs::remove(dir / "results.json");
  analysis::RunnerProgressWriter(progress, nlohmann::json::array({{"a", 1}})).Append(analysis::EpisodeRecord{});
  EXPECT_FALSE(ShardComplete(shard));  // the launcher did not finish
}

TEST(Sweep, SlurmArrayRunsEachListedShardWithItsResources) {
  const std::string path = SweepFile("slurm", R"(sweep: k
experiment: exp.yaml
trials: 2
grid: {switcher.every_k: [2, 4, 8]}
slurm: {partition: short, cpus_per_task: 1, mem: 2G, time: "00:10:00", max_parallel: 2, sbatch_args: [--qos=low]}
)");
  const SweepPlan plan = LoadSweep(path, "out");
  const std::string script = SlurmArrayScript(plan, {0, 2}, "/bin");
  EXPECT_NE(script.find("shards=( s00_0 s02_0)"), std::string::npos) << script;
  EXPECT_NE(script.find("switcher.every_k=8"), std::string::npos);
  EXPECT_EQ(script.find("switcher.every_k=4"), std::string::npos);  // s01 is not listed
  EXPECT_NE(script.find("eval \"${commands[$SLURM_ARRAY_TASK_ID]}\""), std::string::npos);
  const std::vector<std::string> args = SbatchArguments(plan, 2);
  const std::vector<std::string> expected = {"--parsable",
                                             "--job-name=ems-k",
                                             "--array=0-1%2",
                                             "--cpus-per-task=1",
                                             "--mem=2G",
                                             "--time=00:10:00",
                                             "--output=" + plan.dir + "/slurm/array_%A_%a.out",
                                             "--partition=short",
                                             "--qos=low"};
  EXPECT_EQ(args, expected);
}

TEST(Sweep, ShellWordsAreQuotedOnlyWhenTheyNeedIt) {
  EXPECT_EQ(ShellQuote("/bin/ems_launch"), "/bin/ems_launch");
  EXPECT_EQ(ShellQuote("switcher.every_k=2"), "switcher.every_k=2");
  EXPECT_EQ(ShellQuote("tasks=[a, b]"), "'tasks=[a, b]'");
  EXPECT_EQ(ShellQuote("it's"), "'it'\\''s'");
  EXPECT_EQ(ShellQuote(""), "''");
}

// The command a process on an ssh host runs under: ssh's options, the target, then one
// remote line that cds, and runs the command with its environment under the script that
// ends it with its connection.
TEST(Shell, SshArgvRunsTheCommandWithItsEnvironmentUnderTheLifelineScript) {
  const std::vector<std::string> argv = SshArgv("me@gpu", {"-p", "2222"}, {"EMS_INCARNATION=1", "A=b c"}, "/work dir",
                                                {"/bin/ems_policy", "--slot", "slow", "--x=[1, 2]"}, 3);
  const std::string script =
      "exec 3<&0; \"$@\" </dev/null & child=$!; ( while read -r _ <&3; do :; done; kill -INT \"$child\" "
      "2>/dev/null; sleep 3; kill -KILL \"$child\" 2>/dev/null ) & watcher=$!; wait \"$child\"; status=$?; "
      "kill \"$watcher\" 2>/dev/null; exit \"$status\"";
  const std::vector<std::string> expected = {
      "ssh",
      "-T",
      "-o",
      "BatchMode=yes",
      "-o",
      "ServerAliveInterval=2",
      "-o",
      "ServerAliveCountMax=3",
      "-p",
      "2222",
      "me@gpu",
      "--",
      "cd '/work dir' 2>/dev/null; exec bash -c " + ShellQuote(script) +
          " ems-host env EMS_INCARNATION=1 'A=b c' /bin/ems_policy --slot slow '--x=[1, 2]'"};
  EXPECT_EQ(argv, expected);
  EXPECT_EQ(ShellLine({"a", "b c"}), "a 'b c'");
}

}  // namespace
}  // namespace ems::launcher
