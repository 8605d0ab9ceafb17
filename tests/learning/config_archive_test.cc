#include "learning/config_archive.h"

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace ems::learning {
namespace {

struct Inner {
  double gain = 0.5;
  std::vector<int> widths = {64, 64};

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("gain", &gain);
    archive->Visit("widths", &widths);
  }
};

struct Outer {
  std::string name = "probe";
  bool enabled = true;
  int count = 3;
  uint64_t seed = 7;
  std::map<std::string, std::string> keys = {{"a", "x"}};
  Inner inner;
  std::vector<Inner> stages;

  template <typename Archive>
  void Serialize(Archive* archive) {
    archive->Visit("name", &name);
    archive->Visit("enabled", &enabled);
    archive->Visit("count", &count);
    archive->Visit("seed", &seed);
    archive->Visit("keys", &keys);
    archive->Visit("inner", &inner);
    archive->Visit("stages", &stages);
  }
};

std::string Refusal(const nlohmann::json& json) {
  try {
    ConfigFromJson<Outer>(json, "outer config");
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "accepted";
}

TEST(ConfigArchive, WritesEveryFieldWithItsDefaultNestedStructsAsObjects) {
  const nlohmann::json expected = {{"name", "probe"},
                                   {"enabled", true},
                                   {"count", 3},
                                   {"seed", 7},
                                   {"keys", {{"a", "x"}}},
                                   {"inner", {{"gain", 0.5}, {"widths", {64, 64}}}},
                                   {"stages", nlohmann::json::array()}};
  EXPECT_EQ(ConfigToJson(Outer()), expected);
  EXPECT_EQ(ConfigKeys<Outer>(),
            std::vector<std::string>({"name", "enabled", "count", "seed", "keys", "inner", "stages"}));
}

TEST(ConfigArchive, MissingKeysKeepTheirDefaultsAtEveryDepth) {
  const Outer c =
      ConfigFromJson<Outer>({{"count", 9}, {"inner", {{"gain", 2}}}, {"stages", {{{"gain", 1.5}}}}}, "outer");
  EXPECT_EQ(c.count, 9);
  EXPECT_EQ(c.name, "probe");
  EXPECT_EQ(c.inner.gain, 2.0);  // an integer is a number
  EXPECT_EQ(c.inner.widths, std::vector<int>({64, 64}));
  ASSERT_EQ(c.stages.size(), 1u);
  EXPECT_EQ(c.stages[0].gain, 1.5);
  EXPECT_EQ(c.stages[0].widths, std::vector<int>({64, 64}));
  EXPECT_EQ(ConfigFromJson<Outer>(nlohmann::json::object(), "outer").seed, 7u);
}

TEST(ConfigArchive, RoundTripsEveryField) {
  Outer c;
  c.name = "other";
  c.enabled = false;
  c.count = -4;
  c.seed = 18446744073709551615ull;
  c.keys = {{"b", "y"}, {"c", "z"}};
  c.inner.widths = {8};
  c.stages = {Inner{0.1, {1, 2}}, Inner{}};
  const Outer back = ConfigFromJson<Outer>(ConfigToJson(c), "outer");
  EXPECT_EQ(ConfigToJson(back), ConfigToJson(c));
  EXPECT_EQ(back.seed, c.seed);
  EXPECT_EQ(back.stages[0].widths, std::vector<int>({1, 2}));
}

TEST(ConfigArchive, UnknownKeysAndWrongTypesAreErrorsNamingTheirPath) {
  EXPECT_EQ(Refusal({{"cuont", 1}}), "outer config: unknown key 'cuont'");
  EXPECT_EQ(Refusal({{"inner", {{"gian", 1}}}}), "outer config: unknown key 'inner.gian'");
  EXPECT_EQ(Refusal({{"stages", {{{"gain", 1}}, {{"x", 1}}}}}), "outer config: unknown key 'stages[1].x'");
  EXPECT_EQ(Refusal({{"count", "3"}}), "outer config: count: expected an integer, got \"3\"");
  EXPECT_EQ(Refusal({{"count", 2.5}}), "outer config: count: expected an integer, got 2.5");
  EXPECT_EQ(Refusal({{"count", 3000000000LL}}), "outer config: count: expected an integer in range, got 3000000000");
  EXPECT_EQ(Refusal({{"seed", -1}}), "outer config: seed: expected an integer >= 0, got -1");
  EXPECT_EQ(Refusal({{"enabled", 1}}), "outer config: enabled: expected true or false, got 1");
  EXPECT_EQ(Refusal({{"name", 5}}), "outer config: name: expected a string, got 5");
  EXPECT_EQ(Refusal({{"inner", {{"widths", {64, "wide"}}}}}),
            "outer config: inner.widths[1]: expected an integer, got \"wide\"");
  EXPECT_EQ(Refusal({{"inner", 3}}), "outer config: inner: expected an object, got 3");
  EXPECT_EQ(Refusal({{"keys", {{"a", 1}}}}), "outer config: keys.a: expected a string, got 1");
  EXPECT_EQ(Refusal(nlohmann::json::array()), "outer config: expected an object, got []");
  // A float with an integral value is an integer (1e3 written by a script).
  EXPECT_EQ(ConfigFromJson<Outer>({{"count", 1e3}}, "outer").count, 1000);
}

}  // namespace
}  // namespace ems::learning
