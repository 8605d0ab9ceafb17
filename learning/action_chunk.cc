#include "learning/action_chunk.h"

#include <cmath>

namespace ems::learning {

std::string ValidateChunk(const ActionChunk& chunk, int expected_action_dim) {
  if (chunk.action_dim != expected_action_dim) {
    return "action_dim " + std::to_string(chunk.action_dim) + ", expected " + std::to_string(expected_action_dim);
  }
  if (chunk.values.empty() || chunk.values.size() % static_cast<size_t>(chunk.action_dim) != 0) {
    return std::to_string(chunk.values.size()) + " values is not a whole number of " +
           std::to_string(chunk.action_dim) + "-D actions";
  }
  if (chunk.num_executable < 1 || chunk.num_executable > chunk.num_actions()) {
    return "num_executable " + std::to_string(chunk.num_executable) + " outside 1.." +
           std::to_string(chunk.num_actions());
  }
  for (size_t i = 0; i < chunk.values.size(); ++i) {
    const float value = chunk.values[i];
    if (!std::isfinite(value) || value < -1.0f || value > 1.0f) {
      return "action " + std::to_string(i / chunk.action_dim) + " entry " + std::to_string(i % chunk.action_dim) +
             " is " + std::to_string(value) + ", expected a finite value in [-1, 1]";
    }
  }
  return "";
}

}  // namespace ems::learning
