// ems sweep end to end: the same small sweep through the local backend and through a
// real single-node Slurm cluster (tests/slurm/cluster.sh: munged, slurmctld, slurmd from
// Debian's packages, in this test's network namespace) gives the same episodes, and
// `ems analyze` merges each into the same rows.
#include <stdlib.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "procs/runtime/launcher/supervisor.h"
#include "tests/rig/rig_test_util.h"
#include "tests/test_temp.h"

namespace ems::rig_test {
namespace {

namespace fs = std::filesystem;

const std::string kSource = EMS_SOURCE_DIR;

// Runs a shell command from the source folder (relative model paths); its exit status
// and output (stdout and stderr) in *output.
int Shell(const std::string& command, std::string* output) {
  int status = 0;
  *output = launcher::CommandOutput("cd '" + kSource + "' && " + command + " 2>&1", &status);
  return status;
}

// Every episode of every shard, in plan order, without its wall-clock fields.
nlohmann::json EpisodesOf(const std::string& sweep_dir) {
  const nlohmann::json plan = nlohmann::json::parse(std::ifstream(sweep_dir + "/sweep.json"));
  nlohmann::json episodes = nlohmann::json::array();
  for (const auto& shard : plan.at("shards")) {
    const std::string run_dir = shard.at("run_dir");
    const nlohmann::json results = nlohmann::json::parse(std::ifstream(run_dir + "/results.json"));
    for (nlohmann::json episode : results.at("episodes")) {
      for (const char* wall : {"inference_s_slow", "inference_s_fast", "wait_s"}) episode.erase(wall);
      episode["shard"] = shard.at("id");
      episodes.push_back(episode);
    }
  }
  return episodes;
}

// The settings' rows of `ems analyze` (summary.json), without wall-clock fields.
nlohmann::json RowsOf(const std::string& analysis_dir) {
  const nlohmann::json summary = nlohmann::json::parse(std::ifstream(analysis_dir + "/summary.json"));
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& run : summary.at("runs")) {
    rows.push_back({{"label", run.at("label")},
                    {"trials", run.at("overall").at("trials")},
                    {"successes", run.at("overall").at("successes")},
                    {"rho_sw", run.at("overall").at("rho_sw")}});
  }
  return rows;
}

// A Slurm cluster of this test's own, stopped by pid whatever the test's outcome.
class SlurmCluster {
 public:
  SlurmCluster() {
    // munged wants every folder above its socket enterable by everyone: not the
    // test's private temp folder.
    std::string pattern = (fs::temp_directory_path() / "ems_slurm_XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) return;
    dir_ = pattern;
    fs::permissions(dir_, fs::perms::owner_all | fs::perms::group_exec | fs::perms::others_exec |
                              fs::perms::group_read | fs::perms::others_read);
    std::string output;
    started_ = Shell("tests/slurm/cluster.sh start '" + dir_ + "'", &output) == 0;
    if (!started_) error_ = output;
    setenv("SLURM_CONF", (dir_ + "/slurm.conf").c_str(), 1);
  }
  ~SlurmCluster() {
    std::string output;
    if (started_) Shell("tests/slurm/cluster.sh stop '" + dir_ + "'", &output);
    std::error_code ignored;
    if (!dir_.empty()) fs::remove_all(dir_, ignored);
  }
  bool started() const { return started_; }
  const std::string& error() const { return error_; }

 private:
  std::string dir_, error_;
  bool started_ = false;
};

TEST(Sweep, LocalAndSlurmBackendsGiveTheSameEpisodesAndRows) {
  ASSERT_TRUE(InPrivateNetwork()) << "run through ./ems test (a private network namespace)";
  const fs::path dir = ems::testing::TempPath("rig_sweep");
  fs::create_directories(dir);
  const std::string sweep = (dir / "sweep.yaml").string();
  std::ofstream(sweep) << "sweep: fixed_k\n"
                          "experiment: experiments/fixed_switching.yaml\n"
                          "trials: 2\nshards: 2\n"
                          "set: [log.cameras=false, 'tasks=[red_cube_on_plate]']\n"
                          "grid: {switcher.every_k: [2, 8]}\n"
                          "local: {parallel: 2}\n"
                          "slurm: {cpus_per_task: 1, mem: 256M, time: '00:10:00'}\n";
  const std::string bin = BinDir() + "/ems_sweep '" + sweep + "' --out ";
  const std::string local = (dir / "local").string(), slurm = (dir / "slurm").string();
  std::string output;
  ASSERT_EQ(Shell(bin + "'" + local + "' --backend local", &output), 0) << output;
  EXPECT_NE(output.find("4 of 4 shards complete"), std::string::npos) << output;
  // Run again: every shard is complete and skipped.
  ASSERT_EQ(Shell(bin + "'" + local + "' --backend local", &output), 0) << output;
  EXPECT_NE(output.find("0 shards to run"), std::string::npos) << output;
  {
    SlurmCluster cluster;
    ASSERT_TRUE(cluster.started()) << cluster.error();
    ASSERT_EQ(Shell(bin + "'" + slurm + "' --backend slurm", &output), 0) << output;
    EXPECT_NE(output.find("submitted Slurm job array"), std::string::npos) << output;
  }
  for (const char* shard : {"s00_0", "s01_1"}) {
    EXPECT_NE(ReadFile(slurm + "/slurm/" + shard + ".out").find(std::string("shard ") + shard + " on "),
              std::string::npos);
  }
  const nlohmann::json local_episodes = EpisodesOf(local), slurm_episodes = EpisodesOf(slurm);
  ASSERT_EQ(local_episodes.size(), 4u);  // 2 settings x 2 shards x 1 trial x 1 task
  EXPECT_EQ(local_episodes, slurm_episodes);
  for (const std::string& sweep_dir : {local, slurm}) {
    ASSERT_EQ(Shell(BinDir() + "/ems_analyze '" + sweep_dir + "' --strict --out '" + sweep_dir + "/analysis'", &output),
              0)
        << output;
  }
  const nlohmann::json rows = RowsOf(local + "/analysis");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].at("label"), "fixed_switching switcher.every_k=2");
  EXPECT_EQ(rows[0].at("trials"), 2);
  EXPECT_EQ(rows, RowsOf(slurm + "/analysis"));
}

}  // namespace
}  // namespace ems::rig_test
