#include "procs/runtime/node/process_config.h"

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/test_temp.h"

namespace ems::procs {
namespace {

// Flags as a node's main parses them: --config FILE, --print-config.
Flags NodeFlags(std::vector<std::string> args) {
  static std::vector<std::string> storage;
  storage = std::move(args);
  storage.insert(storage.begin(), "ems_node");
  static std::vector<char*> argv;
  argv.clear();
  for (std::string& arg : storage) argv.push_back(arg.data());
  return Flags(static_cast<int>(argv.size()), argv.data(), "usage", {"config"}, {"print-config"});
}

TEST(NodeSettings, ReadsTheFileOverTheDefaultsOrTakesTheDefaults) {
  const std::string file = ems::testing::TempDir() + "/sim.json";
  std::ofstream(file) << R"({"republish_s": 2.5})";
  const auto read = NodeSettings<SimProcessConfig>(NodeFlags({"--config", file}));
  ASSERT_TRUE(read.has_value());
  EXPECT_EQ(read->republish_s, 2.5);
  EXPECT_EQ(read->camera_lag, SimProcessConfig().camera_lag);
  const auto defaults = NodeSettings<SimProcessConfig>(NodeFlags({}));
  ASSERT_TRUE(defaults.has_value());
  EXPECT_EQ(learning::ConfigToJson(*defaults), learning::ConfigToJson(SimProcessConfig()));
}

TEST(NodeSettings, ARequiredSectionWithoutAFileIsAnError) {
  try {
    NodeSettings<RunnerProcessConfig>(NodeFlags({}), true);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("--config FILE is required"), std::string::npos) << error.what();
  }
}

// --print-config prints the section's defaults as JSON that reads back as them.
TEST(NodeSettings, PrintConfigPrintsTheDefaultsAndRunsNothing) {
  ::testing::internal::CaptureStdout();
  const auto none = NodeSettings<FuserProcessConfig>(NodeFlags({"--print-config"}));
  const std::string printed = ::testing::internal::GetCapturedStdout();
  EXPECT_FALSE(none.has_value());
  EXPECT_EQ(nlohmann::json::parse(printed), learning::ConfigToJson(FuserProcessConfig()));
}

}  // namespace
}  // namespace ems::procs
