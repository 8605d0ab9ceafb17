#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <gtest/gtest.h>

#include "analysis/run_results.h"
#include "tests/test_temp.h"

namespace ems::analysis {
namespace {

namespace fs = std::filesystem;

EpisodeRecord Episode(const std::string& task, long long seed, bool success) {
  EpisodeRecord e;
  e.task = task;
  e.seed = seed;
  e.success = success;
  e.reason = success ? "success" : "timeout";
  e.steps = 100 + static_cast<int>(seed);
  e.n_slow_actions = 3 * seed;
  e.n_fast_actions = 7;
  return e;
}

std::string FileText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

const nlohmann::json kPlan = nlohmann::json::array({{"a", 1}, {"a", 2}, {"b", 1}});

TEST(RunnerProgress, IsThePlanThenOneLinePerFinishedEpisode) {
  const fs::path path = ems::testing::TempPath("progress_lines.jsonl");
  {
    RunnerProgressWriter writer(path.string(), kPlan);
    writer.Append(Episode("a", 1, true));
    writer.Append(Episode("a", 2, false));
  }
  const std::string first = nlohmann::json{{"plan", kPlan}}.dump() + "\n";
  EXPECT_EQ(FileText(path),
            first + ToJson(Episode("a", 1, true)).dump() + "\n" + ToJson(Episode("a", 2, false)).dump() + "\n");
  const RunnerProgress progress = ReadRunnerProgress(path.string());
  EXPECT_EQ(progress.plan, kPlan);
  ASSERT_EQ(progress.episodes.size(), 2u);
  EXPECT_EQ(ToJson(progress.episodes[1]), ToJson(Episode("a", 2, false)));
  EXPECT_EQ(progress.complete_bytes, fs::file_size(path));
}

// A runner killed in the middle of a write leaves a last line without its newline: it
// is not an episode, and a respawned runner's writer cuts it off before appending.
TEST(RunnerProgress, ALineCutOffMidWriteIsDroppedAndOverwritten) {
  const fs::path path = ems::testing::TempPath("progress_cut.jsonl");
  { RunnerProgressWriter(path.string(), kPlan).Append(Episode("a", 1, true)); }
  const std::uintmax_t whole = fs::file_size(path);
  std::ofstream(path, std::ios::app) << ToJson(Episode("a", 2, true)).dump().substr(0, 20);
  const RunnerProgress cut = ReadRunnerProgress(path.string());
  EXPECT_EQ(cut.episodes.size(), 1u);
  EXPECT_EQ(cut.complete_bytes, whole);
  {
    RunnerProgressWriter resumed(path.string(), cut.complete_bytes);
    resumed.Append(Episode("a", 2, false));
  }
  const RunnerProgress after = ReadRunnerProgress(path.string());
  ASSERT_EQ(after.episodes.size(), 2u);
  EXPECT_EQ(ToJson(after.episodes[1]), ToJson(Episode("a", 2, false)));
  EXPECT_EQ(fs::file_size(path), whole + ToJson(Episode("a", 2, false)).dump().size() + 1);
}

TEST(RunnerProgress, AFileThatIsNotOneIsAnErrorNamingIt) {
  const fs::path path = ems::testing::TempPath("progress_bad.jsonl");
  const auto expect_refused = [&](const std::string& text, const std::string& part) {
    std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
    try {
      ReadRunnerProgress(path.string());
      ADD_FAILURE() << "read " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  expect_refused("", "no plan");
  expect_refused("{\"plan\": [[\"a\", 1]]", "no plan");  // the plan itself cut off
  expect_refused("{\"episodes\": []}\n", "first line is not a plan");
  expect_refused("{\"plan\": [[\"a\", 1]]}\nnot json\n", "line 2 is not JSON");
  expect_refused("{\"plan\": [[\"a\", 1]]}\n{\"task\": \"a\"}\n", "line 2");
  EXPECT_THROW(ReadRunnerProgress((path.string() + ".missing")), std::runtime_error);
}

}  // namespace
}  // namespace ems::analysis
