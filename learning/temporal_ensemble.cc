#include "learning/temporal_ensemble.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ems::learning {

std::vector<float> TemporalEnsemble::Add(int tick, const std::vector<float>& rows,
                                         const std::vector<Eigen::Isometry3d>& poses) {
  const size_t arms = poses.size();
  const size_t width = robot::kSingleArmActionDim * arms;
  if (arms == 0 || rows.empty() || rows.size() % width != 0) {
    throw std::invalid_argument("TemporalEnsemble: " + std::to_string(rows.size()) +
                                " values is not a whole number of actions for " + std::to_string(arms) + " arm(s)");
  }
  if (!predictions_.empty() && tick < predictions_.back().tick) {
    throw std::invalid_argument("TemporalEnsemble: tick " + std::to_string(tick) + " after tick " +
                                std::to_string(predictions_.back().tick));
  }
  if (!predictions_.empty() && predictions_.back().targets.size() / predictions_.back().num_rows != arms) {
    throw std::invalid_argument("TemporalEnsemble: a prediction for " + std::to_string(arms) +
                                " arm(s) after one for another number within the episode");
  }
  Prediction prediction;
  prediction.tick = tick;
  prediction.num_rows = static_cast<int>(rows.size() / width);
  std::vector<Eigen::Isometry3d> reached = poses;
  for (int r = 0; r < prediction.num_rows; ++r) {
    for (size_t a = 0; a < arms; ++a) {
      const robot::ArmAction action =
          Eigen::Map<const Eigen::Matrix<float, robot::kSingleArmActionDim, 1>>(
              rows.data() + r * width + a * robot::kSingleArmActionDim)
              .cast<double>();
      // Row r is applied where rows 0..r-1 took the arm.
      reached[a] = robot::ActionToTargetPose(reached[a], action, osc_);
      prediction.targets.push_back(reached[a]);
      // The gripper is a decision, close or open, as the arm driver executes it: a model unsure
      // at the grasp (every prediction near +0.1) would average to a command that never closes.
      prediction.grippers.push_back(action[6] > 0.0 ? 1.0 : action[6] < 0.0 ? -1.0 : 0.0);
    }
  }
  predictions_.push_back(std::move(prediction));
  // Forget what no longer covers this tick (nor any later one).
  while (predictions_.front().tick + predictions_.front().num_rows <= tick) predictions_.pop_front();

  std::vector<float> out(width);
  for (size_t a = 0; a < arms; ++a) {
    Eigen::Vector3d translation = Eigen::Vector3d::Zero(), rotation = Eigen::Vector3d::Zero();
    double gripper = 0.0, weight_sum = 0.0;
    int i = 0;  // 0 = the oldest prediction that covers this tick
    for (const Prediction& p : predictions_) {
      const size_t at = static_cast<size_t>(tick - p.tick) * arms + a;
      const double w = std::exp(-decay_ * i++);
      translation += w * (p.targets[at].translation() - poses[a].translation());
      rotation += w * robot::OrientationError(p.targets[at].linear(), poses[a].linear());
      gripper += w * p.grippers[at];
      weight_sum += w;
    }
    const Eigen::Vector3d step_translation = translation / (weight_sum * osc_.max_translation_m);
    const Eigen::Vector3d step_rotation = rotation / (weight_sum * osc_.max_rotation_rad);
    float* action = out.data() + a * robot::kSingleArmActionDim;
    for (int k = 0; k < 3; ++k) {
      action[k] = static_cast<float>(std::clamp(step_translation[k], -1.0, 1.0));
      action[3 + k] = static_cast<float>(std::clamp(step_rotation[k], -1.0, 1.0));
    }
    action[6] = static_cast<float>(gripper / weight_sum);
  }
  return out;
}

}  // namespace ems::learning
