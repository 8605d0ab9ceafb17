#include "learning/action_chunk.h"

#include <cmath>

#include <gtest/gtest.h>

namespace ems::learning {
namespace {

ActionChunk Chunk(int rows, int executable) {
  ActionChunk chunk;
  chunk.action_dim = 7;
  chunk.num_executable = executable;
  chunk.values.assign(static_cast<size_t>(rows) * 7, 0.25f);
  return chunk;
}

TEST(ValidateChunk, AcceptsAChunkWithARedundantAction) {
  const ActionChunk chunk = Chunk(6, 5);
  EXPECT_EQ(ValidateChunk(chunk, 7), "");
  EXPECT_EQ(chunk.num_actions(), 6);
  EXPECT_FLOAT_EQ(chunk.Row(5)[6], 0.25f);
}

TEST(ValidateChunk, NamesWhatIsWrong) {
  ActionChunk nan = Chunk(2, 2);
  nan.values[9] = std::nanf("");
  EXPECT_EQ(ValidateChunk(nan, 7), "action 1 entry 2 is nan, expected a finite value in [-1, 1]");
  ActionChunk big = Chunk(1, 1);
  big.values[0] = 1.5f;
  EXPECT_EQ(ValidateChunk(big, 7), "action 0 entry 0 is 1.500000, expected a finite value in [-1, 1]");
  EXPECT_EQ(ValidateChunk(Chunk(2, 2), 14), "action_dim 7, expected 14");
  EXPECT_EQ(ValidateChunk(Chunk(2, 3), 7), "num_executable 3 outside 1..2");
  ActionChunk ragged = Chunk(1, 1);
  ragged.values.pop_back();
  EXPECT_EQ(ValidateChunk(ragged, 7), "6 values is not a whole number of 7-D actions");
}

}  // namespace
}  // namespace ems::learning
