#include "procs/runtime/flags.h"

#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

namespace ems::procs {
namespace {

Flags Parse(std::vector<std::string> args) {
  std::vector<char*> argv;
  static std::string program = "prog";
  argv.push_back(program.data());
  for (std::string& arg : args) argv.push_back(arg.data());
  return Flags(static_cast<int>(argv.size()), argv.data(), "usage", {"trials", "suite"}, {"verbose"});
}

TEST(Flags, ParsesBothValueForms) {
  const Flags flags = Parse({"--trials", "7", "--suite=spatial", "--verbose", "extra"});
  EXPECT_EQ(flags.GetInt("trials", 0), 7);
  EXPECT_EQ(flags.Get("suite", ""), "spatial");
  EXPECT_TRUE(flags.Has("verbose"));
  EXPECT_EQ(flags.positional(), std::vector<std::string>{"extra"});
}

TEST(Flags, RepeatedFlagKeepsEveryValueInOrder) {
  const Flags flags = Parse({"--suite", "a=1", "--trials", "2", "--suite=b=2", "--suite", "c"});
  EXPECT_EQ(flags.GetAll("suite"), (std::vector<std::string>{"a=1", "b=2", "c"}));
  EXPECT_EQ(flags.Get("suite", ""), "c");
  EXPECT_TRUE(flags.GetAll("verbose").empty());
}

TEST(Flags, ErrorsNameTheFlag) {
  try {
    Parse({"--trails", "3"});
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(), "unknown flag --trails (see --help)");
  }
  const Flags flags = Parse({"--trials", "3x"});
  try {
    flags.GetInt("trials", 0);
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(), "flag --trials expects an integer, got '3x'");
  }
  EXPECT_THROW(Parse({"--suite"}), std::invalid_argument);
  // A valued flag followed by another flag is missing its value; it must not swallow it.
  try {
    Parse({"--suite", "--verbose"});
    FAIL();
  } catch (const std::invalid_argument& error) {
    EXPECT_STREQ(error.what(), "flag --suite needs a value, got the flag --verbose");
  }
  EXPECT_EQ(Parse({"--trials", "-3"}).GetInt("trials", 0), -3);  // a negative number is a value
}

}  // namespace
}  // namespace ems::procs
