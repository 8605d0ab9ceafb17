#include "analysis/run_analysis.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "lcmtypes/channels.h"
#include "analysis/report.h"
#include "analysis/run_results.h"
#include "procs/runtime/node/channels.h"
#include "tests/analysis/synthetic_run.h"
#include "tests/test_temp.h"

namespace ems::analysis {
namespace {

namespace fs = std::filesystem;

const std::string kFixture = std::string(EMS_SOURCE_DIR) + "/tests/fixtures/analysis_run";

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string TempCopy(const std::string& name) {
  const fs::path dir = fs::path(ems::testing::TempPath("analysis_" + name));
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const char* file : {"log.lcm", "results.json", "config.yaml"})
    fs::copy_file(fs::path(kFixture) / file, dir / file);
  return dir.string();
}

TEST(SyntheticRun, CommittedFixtureIsWhatTheGeneratorWrites) {
  const fs::path dir = fs::path(ems::testing::TempPath("fixture"));
  analysis_test::WriteSyntheticRun(dir.string());
  for (const char* file : {"log.lcm", "results.json", "config.yaml"}) {
    EXPECT_EQ(Slurp((dir / file).string()), Slurp(kFixture + "/" + file)) << file;
  }
  fs::remove_all(dir);
}

// Completion is averaged over every episode (a timeout counts its whole length) and,
// separately, over the successful ones only: a failure moves the first, not the second.
TEST(RunSummary, CompletionOfTheSuccessesLeavesTheFailuresOut) {
  std::vector<EpisodeRecord> episodes(3);
  episodes[0].success = true, episodes[0].completion_s = 2.0;
  episodes[1].success = false, episodes[1].completion_s = 11.0;
  episodes[2].success = true, episodes[2].completion_s = 3.0;
  const RunSummary summary = Summarize(episodes, "lockstep");
  EXPECT_DOUBLE_EQ(summary.mean_completion_s, 16.0 / 3);
  EXPECT_DOUBLE_EQ(summary.mean_success_completion_s, 2.5);
  EXPECT_DOUBLE_EQ(ResultsJson("e", "lockstep", "s", episodes)["summary"]["mean_success_completion_s"], 2.5);
  episodes = {episodes[1]};
  EXPECT_DOUBLE_EQ(Summarize(episodes, "lockstep").mean_success_completion_s, 0.0);  // none succeeded
}

TEST(RigChannels, AreTheChannelsOfTheProcessSet) {
  namespace c = procs::channels;
  const std::vector<std::string> expected = {c::kSimState,       c::kArmJoints,    c::kEpisode,      c::kEpisodeControl,
                                             c::kTask,           c::kCameras,      c::kRobotState,   c::kBoundary,
                                             c::kSwitchDecision, c::kActionSlow,   c::kActionFast,   c::kArmCommand,
                                             c::kJointCommand,   c::kDriverStatus, c::kProcessStatus};
  EXPECT_EQ(RigChannels(), expected);
}

TEST(Percentile, InterpolatesBetweenClosestRanks) {
  EXPECT_DOUBLE_EQ(Percentile({20, 30, 25, 25}, 50), 25);
  EXPECT_DOUBLE_EQ(Percentile({20, 30, 25, 25}, 90), 28.5);
  EXPECT_DOUBLE_EQ(Percentile({20, 30, 25, 25}, 99), 29.85);
  EXPECT_DOUBLE_EQ(Percentile({7}, 99), 7);
  EXPECT_DOUBLE_EQ(Percentile({1, 2}, 0), 1);
  EXPECT_DOUBLE_EQ(Percentile({1, 2}, 100), 2);
  EXPECT_THROW(Percentile({}, 50), std::invalid_argument);
  EXPECT_THROW(Percentile({1}, 101), std::invalid_argument);
}

TEST(DisambiguateLabels, RunsOfOneSystemGetTheirFolderNames) {
  std::vector<RunAnalysis> runs(4);
  runs[0].label = runs[1].label = "S2";
  runs[2].label = "S1";
  runs[3].label = "S2";
  DisambiguateLabels(runs, {"out/hold", "out/prefetch/", "out/s1", "other/hold"});
  EXPECT_EQ(runs[0].label, "S2 (hold)");
  EXPECT_EQ(runs[1].label, "S2 (prefetch)");
  EXPECT_EQ(runs[2].label, "S1");  // unique: unchanged
  EXPECT_EQ(runs[3].label, "S2 (hold)");
  EXPECT_THROW(DisambiguateLabels(runs, {"a"}), std::invalid_argument);
}

TEST(RunAnalysis, RecomputesTheKnownMetricsOfTheFixture) {
  const RunAnalysis run = AnalyzeRun(kFixture);
  EXPECT_EQ(run.label, "scripted");
  EXPECT_EQ(run.clock, "lockstep");
  ASSERT_TRUE(run.has_results);
  for (const Mismatch& m : run.mismatches)
    ADD_FAILURE() << "episode " << m.episode_id << " " << m.field << ": " << m.logged << " vs " << m.recorded;
  ASSERT_EQ(run.episodes.size(), 3u);
  EXPECT_TRUE(run.lost_episodes.empty());

  const EpisodeRecord& e1 = run.episodes[0].record;
  EXPECT_EQ(e1.steps, 14);
  EXPECT_EQ(e1.n_slow_actions, 9);
  EXPECT_EQ(e1.n_fast_actions, 3);
  EXPECT_EQ(e1.n_fused_actions, 2);
  EXPECT_EQ(e1.slow_calls, 2);
  EXPECT_EQ(e1.fast_calls, 5);  // four fast decisions and the fast extra step of the fast -> slow handoff
  EXPECT_NEAR(e1.wait_s, 0.062, 1e-9);
  const EpisodeMetrics& m2 = run.episodes[1];
  EXPECT_EQ(m2.record.reason, "fault");  // failed with a HOLD: the runner's rule
  EXPECT_EQ(m2.holds, 1);
  EXPECT_EQ(m2.rerequests, 1);
  EXPECT_NEAR(m2.record.wait_s, 1.006, 1e-9);

  const GroupMetrics& all = run.overall;
  EXPECT_EQ(all.trials, 3);
  EXPECT_EQ(all.successes, 2);
  EXPECT_DOUBLE_EQ(all.success_rate, 2.0 / 3.0);
  const Interval wilson = WilsonInterval(2, 3);
  EXPECT_DOUBLE_EQ(all.wilson95.low, wilson.low);
  EXPECT_NEAR(all.wilson95.low, 0.2077, 1e-4);
  EXPECT_NEAR(all.wilson95.high, 0.9385, 1e-4);
  EXPECT_EQ(all.n_slow, 19);
  EXPECT_EQ(all.n_fast, 8);
  EXPECT_EQ(all.n_fused, 2);
  ASSERT_TRUE(all.rho_sw.has_value());
  EXPECT_DOUBLE_EQ(*all.rho_sw, 19.0 / 8.0);
  EXPECT_NEAR(all.f_action_measured_hz, 29 / 0.116, 1e-9);  // executed / inference s
  EXPECT_NEAR(all.f_action_chunk_hz, 30 / 0.116, 1e-9);     // executable predicted / inference s
  EXPECT_NEAR(all.f_action_chunk_slow_hz, 200, 1e-9);       // N_chunk 5 x f_infer 40 Hz
  EXPECT_NEAR(all.f_action_chunk_fast_hz, 625, 1e-9);
  EXPECT_DOUBLE_EQ(all.mean_completion_s, 0.5);
  EXPECT_DOUBLE_EQ(all.mean_success_completion_s, (0.7 + 0.5) / 2);  // the fault episode left out
  EXPECT_DOUBLE_EQ(all.mean_steps, 10);
  EXPECT_NEAR(all.mean_wait_s, (0.062 + 1.006 + 0.051) / 3, 1e-9);
  EXPECT_DOUBLE_EQ(all.slow_calls_per_episode, 4.0 / 3.0);
  EXPECT_EQ(all.latency_slow.calls, 4);
  EXPECT_NEAR(all.latency_slow.p50_ms, 25, 1e-9);
  EXPECT_NEAR(all.latency_slow.p90_ms, 28.5, 1e-9);
  EXPECT_NEAR(all.latency_slow.p99_ms, 29.85, 1e-9);
  EXPECT_EQ(all.latency_fast.calls, 10);
  EXPECT_NEAR(all.latency_fast.p50_ms, 1.5, 1e-9);
  EXPECT_NEAR(all.latency_fast.p90_ms, 2.1, 1e-9);
  EXPECT_NEAR(all.latency_fast.p99_ms, 2.91, 1e-9);

  const GroupMetrics& spatial = run.by_suite.at("spatial");
  EXPECT_EQ(spatial.trials, 2);
  EXPECT_DOUBLE_EQ(spatial.success_rate, 0.5);
  EXPECT_DOUBLE_EQ(*spatial.rho_sw, 9.0 / 8.0);
  const GroupMetrics& goal = run.by_suite.at("goal");
  EXPECT_DOUBLE_EQ(goal.success_rate, 1.0);
  EXPECT_FALSE(goal.rho_sw.has_value());  // no fast action
  EXPECT_EQ(run.by_task.at("bottle_in_basket").successes, 0);

  const std::vector<long long> bins = {2, 0, 0, 0, 0, 1, 1, 0, 0, 0};
  EXPECT_EQ(run.slow_timing.calls_by_time, bins);
  EXPECT_EQ(run.slow_timing.calls_gripper_open, 2);
  EXPECT_EQ(run.slow_timing.calls_gripper_closed, 2);
  EXPECT_EQ(run.slow_timing.ticks_gripper_open, 17);
  EXPECT_EQ(run.slow_timing.ticks_gripper_closed, 13);

  EXPECT_EQ(run.log.read.unknown_channels.at("MYSTERY_CHANNEL"), 3);
  EXPECT_EQ(run.log.read.undecodable.at(ems::channels::kRobotState), 2);
  EXPECT_EQ(run.log.read.TotalRejected(), 0);
  EXPECT_TRUE(run.log.read.summary.complete);
}

TEST(RunAnalysis, ReportsWhereTheLogDisagreesWithResultsJson) {
  const std::string dir = TempCopy("mismatch");
  nlohmann::json results = nlohmann::json::parse(Slurp(dir + "/results.json"));
  results["episodes"][0]["n_fast_actions"] = 4;
  results["episodes"][2]["wait_s"] = 0.5;  // beyond 2 ms a boundary + 5 %
  std::ofstream(dir + "/results.json") << results.dump(2);
  const RunAnalysis run = AnalyzeRun(dir);
  ASSERT_EQ(run.mismatches.size(), 2u);
  EXPECT_EQ(run.mismatches[0].episode_id, 1);
  EXPECT_EQ(run.mismatches[0].field, "n_fast_actions");
  EXPECT_EQ(run.mismatches[0].logged, "3");
  EXPECT_EQ(run.mismatches[0].recorded, "4");
  EXPECT_FALSE(run.mismatches[0].timing);
  EXPECT_EQ(run.mismatches[1].episode_id, 3);
  EXPECT_EQ(run.mismatches[1].field, "wait_s");
  EXPECT_TRUE(run.mismatches[1].timing);  // wall clock: logger vs runner receive times
  fs::remove_all(dir);
}

TEST(RunAnalysis, TruncatedLogIsAnalysedAsFarAsItIsComplete) {
  const std::string dir = TempCopy("truncated");
  // Cut inside episode 3: find the offset after the last event of episode 2.
  int64_t cut = 0;
  {
    logger::LcmLogReader reader(dir + "/log.lcm");
    int episode_ends = 0;
    while (const lcm::LogEvent* event = reader.Next()) {
      if (std::string(event->channel) == ems::channels::kEpisode) episode_ends += 1;
      if (episode_ends == 5) {                   // START 1, END 1, START 2, END 2, START 3
        cut = reader.summary().bytes_read + 30;  // 30 bytes into the next event
        break;
      }
    }
  }
  ASSERT_GT(cut, 0);
  fs::resize_file(dir + "/log.lcm", cut);
  const RunAnalysis run = AnalyzeRun(dir);
  EXPECT_FALSE(run.log.read.summary.complete);
  EXPECT_EQ(run.log.read.summary.bytes_read, cut - 30);
  ASSERT_EQ(run.episodes.size(), 2u);
  EXPECT_EQ(run.lost_episodes, std::vector<int64_t>{3});
  EXPECT_TRUE(run.mismatches.empty());  // the two complete episodes still match results.json
  EXPECT_EQ(run.missing_from_log, 1u);  // and --strict fails on the third one, which is not there
  bool named = false;
  for (const std::string& note : run.notes) {
    named = named || note.find("byte offset " + std::to_string(cut - 30)) != std::string::npos;
  }
  EXPECT_TRUE(named);
  EXPECT_DOUBLE_EQ(run.overall.success_rate, 0.5);
  fs::remove_all(dir);
}

// Real runs of the process set (experiments/expert/fixed_switching.yaml, trials=1, the
// expert in both slots), trimmed by `make_analysis_fixture --trim` to the channels the
// analysis reads: the log must say exactly what the runner wrote.
TEST(RunAnalysis, RealLockstepRunMatchesItsResultsJson) {
  const RunAnalysis run = AnalyzeRun(std::string(EMS_SOURCE_DIR) + "/tests/fixtures/expert_fixed_lockstep");
  EXPECT_EQ(run.clock, "lockstep");
  ASSERT_EQ(run.episodes.size(), 10u);
  for (const Mismatch& m : run.mismatches) {
    // Waiting time is wall clock: the logger's receive times, not the runner's.
    EXPECT_TRUE(m.timing) << "episode " << m.episode_id << " " << m.field << ": " << m.logged << " vs " << m.recorded;
    EXPECT_EQ(m.field, "wait_s");
  }
  EXPECT_EQ(run.overall.successes, 10);
  EXPECT_EQ(run.overall.n_slow, 138);
  EXPECT_EQ(run.overall.n_fast, 341);
  EXPECT_EQ(run.overall.n_fused, 51);
  EXPECT_DOUBLE_EQ(*run.overall.rho_sw, 138.0 / 341.0);
  EXPECT_DOUBLE_EQ(run.overall.slow_calls_per_episode, 3.2);
  EXPECT_DOUBLE_EQ(run.overall.mean_steps, 53.0);
  EXPECT_EQ(run.overall.latency_fast.calls, 392);
  EXPECT_EQ(run.by_task.size(), 10u);
}

TEST(RunAnalysis, RealRealtimeRunMatchesItsResultsJson) {
  const RunAnalysis run = AnalyzeRun(std::string(EMS_SOURCE_DIR) + "/tests/fixtures/expert_fixed_realtime");
  EXPECT_EQ(run.clock, "realtime");
  ASSERT_EQ(run.episodes.size(), 10u);
  for (const Mismatch& m : run.mismatches)
    ADD_FAILURE() << "episode " << m.episode_id << " " << m.field << ": " << m.logged << " vs " << m.recorded;
  EXPECT_EQ(run.overall.n_slow + run.overall.n_fast + run.overall.n_fused, 530);
  EXPECT_DOUBLE_EQ(run.overall.mean_steps, 54.1);
  // Realtime f_action: executed actions over the episodes' wall time, near the 20 Hz control rate.
  EXPECT_NEAR(run.overall.f_action_measured_hz, 20, 1.0);
}

TEST(RunAnalysis, CorruptedBytesInsideTheLogAreSkippedAndCounted) {
  const std::string dir = TempCopy("corrupt");
  // Overwrite the fingerprint of the first ARM_COMMAND's payload: the framing stays intact.
  int64_t fingerprint_offset = 0;
  const std::string channel = ems::channels::kArmCommand;
  {
    logger::LcmLogReader reader(dir + "/log.lcm");
    int64_t start = 0;
    while (const lcm::LogEvent* event = reader.Next()) {
      if (event->channel == channel) break;
      start = reader.summary().bytes_read;
    }
    fingerprint_offset = start + 28 + static_cast<int64_t>(channel.size());  // after the 28-byte event header
  }
  {
    std::fstream file(dir + "/log.lcm", std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(fingerprint_offset);
    const std::string garbage(8, '\xff');
    file.write(garbage.data(), garbage.size());
  }
  const RunAnalysis run = AnalyzeRun(dir);
  EXPECT_TRUE(run.log.read.summary.complete);  // the framing is intact, one payload is not
  EXPECT_EQ(run.log.read.TotalUndecodable(), 2 + 1);
  EXPECT_EQ(run.log.read.undecodable.at(channel), 1);
  ASSERT_EQ(run.episodes.size(), 3u);
  // Episode 1 lost its first command (tick 0, slow): the log is used as far as it goes.
  EXPECT_EQ(run.episodes[0].record.n_slow_actions, 8);
  // ... so the log also shows one of its slow chunk's actions as never executed.
  ASSERT_EQ(run.mismatches.size(), 2u);
  EXPECT_EQ(run.mismatches[0].field, "n_slow_actions");
  EXPECT_EQ(run.mismatches[1].field, "dropped_actions");
  EXPECT_EQ(run.episodes[0].record.dropped_actions, 1);
  fs::remove_all(dir);
}

TEST(RunAnalysis, MissingLogIsAClearError) {
  const fs::path dir = fs::path(ems::testing::TempPath("analysis_nolog"));
  fs::create_directories(dir);
  try {
    AnalyzeRun(dir.string());
    FAIL();
  } catch (const std::runtime_error& error) {
    EXPECT_NE(std::string(error.what()).find("log.lcm"), std::string::npos);
  }
  fs::remove_all(dir);
}

TEST(Report, WritesOneSelfContainedPageACsvAndASummary) {
  const RunAnalysis run = AnalyzeRun(kFixture);
  const fs::path out = fs::path(ems::testing::TempPath("report"));
  WriteReport({run, run}, out.string());
  const std::string html = Slurp((out / "report.html").string());
  EXPECT_NE(html.find("d3={version:\"3."), std::string::npos);  // d3 inlined
  EXPECT_EQ(html.find("<script src"), std::string::npos);       // nothing fetched
  EXPECT_NE(html.find("SSSSSUFFFUSSSS"), std::string::npos);    // episode 1's timeline
  EXPECT_NE(
      html.find("\"phases\":[\"start\",\"approach\",\"grasp\",\"transport\",\"release\",\"regrasp\",\"retreat\"]"),
      std::string::npos);  // the task-phase plot's order
  EXPECT_NE(html.find("id=\"taskphase-0\""), std::string::npos);
  EXPECT_NE(html.find("every recomputed field matches"), std::string::npos);
  EXPECT_NE(html.find("<td>scripted</td><td>50.0</td><td>100.0</td><td>75.0</td><td>1.125</td>"), std::string::npos)
      << "side-by-side row: spatial, goal, mean S.R., mean rho_sw";
  const std::string csv = Slurp((out / "episodes.csv").string());
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 7);  // header + 2 runs x 3 episodes
  EXPECT_EQ(csv.rfind("\"run\",\"episode_id\",\"suite\"", 0), 0u);
  EXPECT_NE(csv.find("\"scripted\",\"2\",\"spatial\",\"bottle_in_basket\",\"100001\",\"0\",\"fault\",\"6\""),
            std::string::npos);
  const nlohmann::json summary = nlohmann::json::parse(Slurp((out / "summary.json").string()));
  ASSERT_EQ(summary["runs"].size(), 2u);
  EXPECT_DOUBLE_EQ(summary["runs"][0]["overall"]["success_rate"].get<double>(), 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(summary["runs"][0]["overall"]["rho_sw"].get<double>(), 2.375);
  EXPECT_TRUE(summary["runs"][0]["by_suite"]["goal"]["rho_sw"].is_null());
  EXPECT_EQ(summary["runs"][0]["log"]["unknown_channels"]["MYSTERY_CHANNEL"].get<int>(), 3);
  fs::remove_all(out);
}

TEST(Report, TimelineStringsMarkEveryTick) {
  EpisodeTrace trace;
  trace.commands[0] = {0, kSourceSlow, 1, -1, 0};
  trace.commands[1] = {1, kSourceFused, 2, -1, 0};
  trace.commands[3] = {3, kSourceHold, 3, -1, 0};
  trace.states[1] = robot_state_t();
  trace.states[1].gripper_closed = {1};
  trace.states[2] = robot_state_t();
  trace.states[2].gripper_closed = {0};
  EXPECT_EQ(SourceString(trace, 5), "SU.H.");
  EXPECT_EQ(GripperString(trace, 4), ".10.");
}

}  // namespace
}  // namespace ems::analysis

namespace ems::analysis {
namespace {

// A 90-tick episode: grasp at 20, release at 35, grasp again at 60, release at 70.
EpisodeTrace TwoGraspEpisode() {
  EpisodeTrace trace;
  trace.episode_id = 1;
  trace.ended = true;
  trace.steps = 90;
  for (int tick = 0; tick < 90; ++tick) {
    robot_state_t state{};
    state.num_arms = 1;
    state.gripper_closed = {(tick >= 20 && tick < 35) || (tick >= 60 && tick < 70)};
    trace.states[tick] = state;
  }
  for (int tick : {0, 12, 20, 28, 45, 80}) trace.chunks.push_back({tick, kSourceSlow, tick, 5, 1000, 0});
  trace.chunks.push_back({50, kSourceFast, 50, 1, 100, 0});
  return trace;
}

TEST(SlowCallPhases, TicksAndSlowCallsFallInTheKnownPhases) {
  const EpisodeTrace trace = TwoGraspEpisode();
  const std::vector<std::string> phases = PhaseOfTicks(trace, 90);
  EXPECT_EQ(phases[9], "start");
  EXPECT_EQ(phases[14], "approach");
  EXPECT_EQ(phases[15], "grasp");
  EXPECT_EQ(phases[26], "transport");
  EXPECT_EQ(phases[30], "release");
  EXPECT_EQ(phases[41], "regrasp");
  EXPECT_EQ(phases[66], "release");
  EXPECT_EQ(phases[76], "retreat");
  const SlowCallTiming timing = TimeSlowCalls({&trace});
  const std::map<std::string, long long> ticks = {{"start", 10},   {"approach", 5}, {"grasp", 22},  {"transport", 4},
                                                  {"release", 21}, {"regrasp", 14}, {"retreat", 14}};
  EXPECT_EQ(timing.ticks_by_phase, ticks);
  const std::map<std::string, long long> calls = {{"start", 1},   {"approach", 1}, {"grasp", 1},  {"transport", 1},
                                                  {"release", 0}, {"regrasp", 1},  {"retreat", 1}};
  EXPECT_EQ(timing.calls_by_phase, calls);  // the fast call at 50 is not counted
}

// A sweep folder: the shards of each setting are read and put together as one row, a
// task and seed run twice is noted, a shard without results is noted, and a setting
// with no shard at all still has its row.
TEST(AnalyzeSweep, ShardsOfASettingBecomeOneRowAndGapsAreNoted) {
  const fs::path dir = fs::path(ems::testing::TempPath("analysis_sweep"));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string a0 = TempCopy("sweep_a0"), a1 = TempCopy("sweep_a1"), b0 = TempCopy("sweep_b0");
  const nlohmann::json plan = {
      {"sweep", "demo"},
      {"settings",
       {{{"id", "s00"}, {"label", "exp k=2"}},
        {{"id", "s01"}, {"label", "exp k=4"}},
        {{"id", "s02"}, {"label", "exp k=8"}}}},
      {"shards",
       {{{"id", "s00_0"}, {"setting", "s00"}, {"run_dir", a0}},
        {{"id", "s00_1"}, {"setting", "s00"}, {"run_dir", a1}},
        {{"id", "s01_0"}, {"setting", "s01"}, {"run_dir", b0}},
        {{"id", "s01_1"}, {"setting", "s01"}, {"run_dir", (dir / "s01" / "shard1").string()}},
        {{"id", "s02_0"}, {"setting", "s02"}, {"run_dir", (dir / "s02" / "shard0").string()}}}}};
  std::ofstream(dir / "sweep.json") << plan.dump();
  ASSERT_TRUE(IsSweepDir(dir.string()));
  ASSERT_FALSE(IsSweepDir(a0));
  std::vector<RunAnalysis> shards;
  const std::vector<RunAnalysis> settings = AnalyzeSweep(dir.string(), &shards);
  ASSERT_EQ(shards.size(), 3u);
  ASSERT_EQ(settings.size(), 3u);
  // s00: the fixture twice (3 episodes, 2 successes each), so every task and seed twice.
  EXPECT_EQ(settings[0].label, "exp k=2");
  EXPECT_EQ(settings[0].combined_from, 2u);
  EXPECT_EQ(settings[0].overall.trials, 6);
  EXPECT_EQ(settings[0].overall.successes, 4);
  EXPECT_EQ(settings[0].by_task.at("red_cube_on_plate").trials, 2);
  EXPECT_EQ(settings[0].sweep_problems, 3u);
  ASSERT_EQ(settings[0].notes.size(), 3u);
  EXPECT_EQ(settings[0].notes[0], "bottle_in_basket seed 100001 occurs 2 times");
  EXPECT_EQ(settings[0].dir, a0 + " + " + a1);
  // s01: one shard read, one without results.
  EXPECT_EQ(settings[1].overall.trials, 3);
  EXPECT_EQ(settings[1].sweep_problems, 1u);
  ASSERT_EQ(settings[1].notes.size(), 1u);
  EXPECT_EQ(settings[1].notes[0], "shards without results.json (not run, or failed): s01_1");
  EXPECT_EQ(settings[1].slow_timing.ticks_by_phase, shards[2].slow_timing.ticks_by_phase);
  // s02: nothing ran, the row is there and empty.
  EXPECT_EQ(settings[2].label, "exp k=8");
  EXPECT_EQ(settings[2].overall.trials, 0);
  EXPECT_EQ(settings[2].sweep_problems, 1u);
  // The report of the rows is written (one row per setting, no timelines of their own).
  const std::string out = (dir / "report").string();
  WriteReport(settings, out, nullptr);
  const std::string html = Slurp(out + "/report.html");
  EXPECT_NE(html.find("The episodes of 2 run folder(s)"), std::string::npos);
  EXPECT_NE(html.find("exp k=8"), std::string::npos);
}

}  // namespace
}  // namespace ems::analysis
