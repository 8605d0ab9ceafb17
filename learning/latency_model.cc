#include "learning/latency_model.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "sim/random.h"

namespace ems::learning {

namespace {

[[noreturn]] void Bad(const std::string& field, const std::string& problem) {
  throw std::invalid_argument("latency." + field + ": " + problem);
}

std::vector<double> ReadTrace(const std::string& path) {
  std::ifstream in(path);
  if (!in) Bad("file", "cannot read '" + path + "'");
  std::vector<double> values;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const size_t comment = line.find('#');
    if (comment != std::string::npos) line.resize(comment);
    std::istringstream fields(line);
    double value = 0.0;
    if (!(fields >> value)) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;  // blank
      Bad("file", path + " line " + std::to_string(number) + ": '" + line + "' is not a number of ms");
    }
    if (!std::isfinite(value) || value < 0) {
      Bad("file", path + " line " + std::to_string(number) + ": latency must be finite and >= 0");
    }
    values.push_back(value);
  }
  if (values.empty()) Bad("file", path + " holds no latency");
  return values;
}

}  // namespace

LatencyModel::LatencyModel(LatencyConfig config) : config_(std::move(config)) {
  const std::string& kind = config_.kind;
  if (kind != "none" && kind != "fixed" && kind != "normal" && kind != "lognormal" && kind != "trace") {
    Bad("kind", "expected none, fixed, normal, lognormal or trace, got '" + kind + "'");
  }
  for (const auto& [name, value] : {std::pair<const char*, double>{"mean_ms", config_.mean_ms},
                                    {"std_ms", config_.std_ms},
                                    {"min_ms", config_.min_ms}}) {
    if (!std::isfinite(value) || value < 0) Bad(name, "must be finite and >= 0, got " + std::to_string(value));
  }
  if ((kind == "fixed" || kind == "normal" || kind == "lognormal") && config_.mean_ms <= 0) {
    Bad("mean_ms", "must be > 0 for kind " + kind);
  }
  if (kind == "lognormal") {
    const double ratio = config_.std_ms / config_.mean_ms;
    log_sigma_ = std::sqrt(std::log1p(ratio * ratio));
    log_mu_ = std::log(config_.mean_ms) - 0.5 * log_sigma_ * log_sigma_;
  }
  if (kind == "trace") {
    if (config_.order != "sequential" && config_.order != "random") {
      Bad("order", "expected sequential or random, got '" + config_.order + "'");
    }
    trace_ms_ = ReadTrace(config_.file);
  }
}

double LatencyModel::SampleMs(int64_t episode_id, int64_t decision_id) {
  const std::string& kind = config_.kind;
  if (kind == "none") return 0.0;
  sim::SplitMix64 draw(config_.seed * 0x9e3779b97f4a7c15ULL ^
                       static_cast<uint64_t>(episode_id) * 0xbf58476d1ce4e5b9ULL ^
                       static_cast<uint64_t>(decision_id) * 0x94d049bb133111ebULL);
  draw.Next();
  double value = config_.mean_ms;
  if (kind == "normal") {
    value = config_.mean_ms + config_.std_ms * draw.Normal();
  } else if (kind == "lognormal") {
    value = std::exp(log_mu_ + log_sigma_ * draw.Normal());
  } else if (kind == "trace") {
    const size_t index = config_.order == "sequential" ? next_++ % trace_ms_.size()
                                                       : static_cast<size_t>(draw.Next() % trace_ms_.size());
    value = trace_ms_[index];
  }
  return std::max(config_.min_ms, std::max(0.0, value));
}

int LatencyTicks(double latency_ms, double control_period_ms) {
  if (control_period_ms <= 0) throw std::invalid_argument("LatencyTicks: control period must be > 0");
  if (!(latency_ms > control_period_ms)) return 0;
  // A hair of floating-point error must not add a tick (150 ms is exactly 3 periods).
  return static_cast<int>(std::ceil(latency_ms / control_period_ms - 1e-9));
}

}  // namespace ems::learning
