#include "procs/runtime/node/impairment.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace ems::procs {
namespace {

// FNV-1a over the link, the channel and the index, mixed with the seed (splitmix64).
uint64_t DatagramSeed(uint64_t seed, const std::string& link, const std::string& channel, uint64_t index) {
  uint64_t h = 1469598103934665603ULL;
  const auto mix = [&h](const std::string& text) {
    for (const unsigned char c : text) h = (h ^ c) * 1099511628211ULL;
    h = (h ^ 0xff) * 1099511628211ULL;  // a separator, so ("ab", "c") differs from ("a", "bc")
  };
  mix(link);
  mix(channel);
  uint64_t z = h ^ (seed * 0x9E3779B97F4A7C15ULL) ^ (index + 0x632BE59BD9B4E019ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace

void ValidateImpairment(const ImpairmentConfig& c) {
  const auto check = [](double value, bool ok, const char* field, const char* range) {
    if (!ok) throw std::invalid_argument(std::string(field) + " must be " + range + ", got " + std::to_string(value));
  };
  check(c.delay_ms, std::isfinite(c.delay_ms) && c.delay_ms >= 0, "delay_ms", ">= 0");
  check(c.jitter_ms, std::isfinite(c.jitter_ms) && c.jitter_ms >= 0, "jitter_ms", ">= 0");
  check(c.reorder_extra_ms, std::isfinite(c.reorder_extra_ms) && c.reorder_extra_ms >= 0, "reorder_extra_ms", ">= 0");
  for (const auto& [value, field] :
       {std::pair{c.loss, "loss"}, std::pair{c.duplicate, "duplicate"}, std::pair{c.reorder, "reorder"}}) {
    check(value, value >= 0 && value <= 1, field, "in [0, 1]");
  }
}

ImpairmentFate FateOf(const ImpairmentConfig& config, const std::string& link, const std::string& channel,
                      uint64_t index) {
  std::mt19937_64 random(DatagramSeed(config.seed, link, channel, index));
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  // Every draw is made whatever the outcome, so one probability's value does not shift
  // the others' draws.
  const double lost = uniform(random), duplicated = uniform(random);
  ImpairmentFate fate;
  fate.lost = config.loss > 0 && lost < config.loss;
  fate.duplicated = !fate.lost && config.duplicate > 0 && duplicated < config.duplicate;
  for (int copy = 0; copy < 2; ++copy) {
    const double jitter = normal(random), held = uniform(random);
    if (fate.lost || (copy == 1 && !fate.duplicated)) continue;
    double delay = std::max(0.0, config.delay_ms + config.jitter_ms * jitter);
    if (config.reorder > 0 && held < config.reorder) {
      delay += config.reorder_extra_ms;
      ++fate.reordered;
    }
    fate.delays_ms.push_back(delay);
  }
  return fate;
}

}  // namespace ems::procs
