#pragma once

#include <algorithm>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "logger/episode_log.h"

namespace ems::logger {

struct DatasetStats {
  int demos = 0;
  long long samples = 0;
};

// Writes episodes in the robomimic / LIBERO layout:
//   data/demo_<i>/obs/{agentview_rgb, eye_in_hand_rgb}   (T, H, W, 3) uint8
//   data/demo_<i>/obs/{ee_pos (T,3), ee_ori (T,3 axis-angle), gripper_states (T,2),
//                      joint_states (T,7)}                float64
//   data/demo_<i>/{actions (T,7) float64, rewards (T), dones (T)}
// For two arms the second arm's state is obs/robot1_{ee_pos, ...} and actions are
// (T, 14), the first arm's 7 entries then the second's; the views are the task's
// cameras (agentview, left_eye_in_hand, right_eye_in_hand).
// With attributes task, instruction, seed, success, source_policy, episode_id,
// run, num_samples and num_arms per demo, and total / env_name on `data`. Rewards are 1 at
// the last step of a successful demo, 0 elsewhere (LIBERO's sparse convention).
// Throws std::runtime_error naming the file on I/O errors.
DatasetStats WriteRobomimicHdf5(const std::string& path, const std::vector<const EpisodeRecordLog*>& episodes,
                                const std::vector<std::string>& run_names);

// The same file written one episode at a time, so a dataset can be built from many logs
// while only one of them is in memory. It is written as path + ".partial"; Finish()
// writes the totals, closes it and renames it to path, so an existing file at path
// survives a build that fails. A writer destroyed without Finish() deletes the partial
// file. Add after Finish is a std::logic_error.
class RobomimicWriter {
 public:
  explicit RobomimicWriter(const std::string& path);  // truncates path
  ~RobomimicWriter();
  RobomimicWriter(const RobomimicWriter&) = delete;
  RobomimicWriter& operator=(const RobomimicWriter&) = delete;
  // `extra` series are written as obs/<name>; each must have one row per tick.
  void Add(const EpisodeRecordLog& episode, const std::string& run_name, const std::vector<ObsSeries>& extra = {});
  DatasetStats Finish();

 private:
  struct Impl;
  std::string path_, partial_;
  std::unique_ptr<Impl> impl_;
  DatasetStats stats_;
};

}  // namespace ems::logger

namespace ems::logger {

// A robomimic-layout file read back for training: every sample of every demo, views
// resized to image_size (area interpolation), proprio = ee_pos, ee_ori, gripper_states
// of each arm (arm k > 0: obs/robot<k>_*), actions 7 per arm. Every demo must have the
// first one's arms.
struct TrainingDemos {
  int image_size = 0;
  int num_arms = 1;
  std::vector<std::string> view_names;  // agentview_rgb first, then the others: eye_in_hand_rgb
  std::vector<uint8_t> images;          // N x V x S x S x 3
  std::vector<float> proprio;           // N x num_arms x 8
  std::vector<float> actions;           // N x num_arms x 7
  std::vector<int> demo_start;          // first sample of each demo
  std::vector<int> demo_length;
  std::vector<std::string> instructions;  // per demo
  std::vector<std::string> tasks;         // per demo
  // N x 6: the goal object's and the goal destination's world positions (obs/goal_object_pos,
  // obs/goal_destination_pos), when every demo has them; empty otherwise.
  std::vector<float> goal_positions;
  size_t samples() const { return actions.size() / (7 * std::max(1, num_arms)); }
};

// Throws std::runtime_error naming the file and the missing or mis-shaped dataset.
TrainingDemos ReadRobomimicHdf5(const std::string& path, int image_size, int max_demos = -1);

// Several files as one dataset: their demos in file order (max_demos counts over all
// of them); goal positions only when every demo of every file has them. DAgger trains
// on the demonstrations and the relabelled rollouts together this way.
TrainingDemos ReadRobomimicHdf5Files(const std::vector<std::string>& paths, int image_size, int max_demos = -1);

// Number of demos per `task` attribute in a robomimic-layout file (images are not read).
// Throws std::runtime_error naming the file when it cannot be read.
std::map<std::string, int> DemoCountsPerTask(const std::string& path);

// Indices (in input order) of the episodes that give a dataset the counts of another:
// each task keeps at most caps[task] of its episodes, the first ones; when some task has
// fewer than its cap, the shortfall is filled one episode per task in turn (tasks in
// name order) from the other tasks' remaining episodes, so the total is the caps' sum
// whenever there are enough episodes. Tasks missing from caps are never kept. Used to
// give Stage II the demo count of Stage I.
std::vector<size_t> MatchCounts(const std::vector<std::string>& tasks, const std::map<std::string, int>& caps);

// Picked indices into a list of episodes that came from several inputs (input_of[k] is
// episode k's input, non-decreasing) -> for each input, the picked episodes' positions
// among that input's own episodes.
std::vector<std::vector<size_t>> SplitByInput(const std::vector<size_t>& picked, const std::vector<size_t>& input_of,
                                              size_t inputs);

}  // namespace ems::logger
