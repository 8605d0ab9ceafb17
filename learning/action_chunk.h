#pragma once

#include <string>
#include <vector>

namespace ems::learning {

// The output of one policy inference (DESIGN.md §5): `num_actions` rows of
// `action_dim` values in [-1, 1] (OSC_POSE deltas + gripper, 7 per arm). The first
// `num_executable` rows are executed; the rest are redundant, kept for fusion.
struct ActionChunk {
  int action_dim = 7;
  int num_executable = 1;
  std::vector<float> values;  // row-major, num_actions() * action_dim

  int num_actions() const { return action_dim > 0 ? static_cast<int>(values.size()) / action_dim : 0; }
  const float* Row(int index) const { return values.data() + static_cast<size_t>(index) * action_dim; }
};

// Empty when `chunk` is a usable chunk of `expected_action_dim`; otherwise what is wrong
// with it (wrong dimension, ragged size, no executable row, a non-finite or out-of-range
// value with its row and column). Bad chunks are counted and refused, never executed.
std::string ValidateChunk(const ActionChunk& chunk, int expected_action_dim);

}  // namespace ems::learning
