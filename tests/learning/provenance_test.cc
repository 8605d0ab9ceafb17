// The one provenance schema every trainer writes (learning/provenance.h).
#include "learning/provenance.h"

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "learning/model_manifest.h"
#include "tests/test_temp.h"

namespace ems::learning {
namespace {

TEST(Provenance, EveryTrainerWritesTheSameKeys) {
  const std::string dir = ems::testing::TempPath("provenance");
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/data.bin") << "abc";
  Provenance p;
  p.command = "ems train switcher --algo iql";
  p.revision = "0123abc";
  p.trainer = {{"kind", "iql"}};
  p.data = FileProvenance(dir + "/data.bin");
  p.seed = 7;
  p.wall_s = 1.5;
  p.metrics = {{"steps", 10}};
  WriteProvenance(dir, p);
  std::ifstream in(dir + "/provenance.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j, (nlohmann::json{
                   {"command", "ems train switcher --algo iql"},
                   {"commands", {"ems train switcher --algo iql"}},
                   {"revision", "0123abc"},
                   {"trainer", {{"kind", "iql"}}},
                   {"data", {{"path", dir + "/data.bin"}, {"fnv1a64", FileHash(dir + "/data.bin")}, {"bytes", 3}}},
                   {"seed", 7},
                   {"wall_s", 1.5},
                   {"metrics", {{"steps", 10}}}}));
  EXPECT_FALSE(std::filesystem::exists(dir + "/provenance.json.tmp"));
  // Fine-tuned: where it started from; several commands (a resumed run): all of them.
  p.initialised_from = {{"model", "models/s1_v4"}, {"weights_fnv1a64", "00ff"}};
  p.commands = {"ems train s1 --epochs 2", "ems train s1 --epochs 2 --resume"};
  const nlohmann::json tuned = ToJson(p);
  EXPECT_EQ(tuned["initialised_from"]["model"], "models/s1_v4");
  EXPECT_EQ(tuned["commands"].size(), 2u);
}

// A resumed training lists every command that trained the model.
TEST(Provenance, AResumedRunKeepsTheEarlierCommands) {
  const std::string dir = ems::testing::TempPath("provenance_resumed");
  std::filesystem::create_directories(dir);
  EXPECT_EQ(CommandsSoFar(dir, "ems train switcher --resume"), std::vector<std::string>{"ems train switcher --resume"});
  Provenance first;
  first.command = "ems train switcher --episodes 100";
  WriteProvenance(dir, first);
  EXPECT_EQ(CommandsSoFar(dir, "ems train switcher --resume"),
            (std::vector<std::string>{"ems train switcher --episodes 100", "ems train switcher --resume"}));
  std::ofstream(dir + "/provenance.json") << "{ not json";
  EXPECT_EQ(CommandsSoFar(dir, "x"), std::vector<std::string>{"x"});
}

TEST(Provenance, RevisionAndCommandLine) {
  setenv("EMS_REVISION", "feedbeef", 1);
  EXPECT_EQ(SourceRevision(), "feedbeef");
  unsetenv("EMS_REVISION");
  EXPECT_EQ(SourceRevision(), "unknown");
  char a[] = "ems", b[] = "train", c[] = "--x=1";
  char* argv[] = {a, b, c};
  EXPECT_EQ(CommandLine(3, argv), "ems train --x=1");
}

}  // namespace
}  // namespace ems::learning
