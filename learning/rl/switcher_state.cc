#include "learning/rl/switcher_state.h"

#include <algorithm>
#include <stdexcept>

#include "robot/arm_kinematics.h"

namespace ems::learning::rl {

const std::vector<std::string>& SwitcherStateNames() {
  static const std::vector<std::string> names = {
      "ee_x",         "ee_y",           "ee_z",      "rot_c0_x", "rot_c0_y", "rot_c0_z", "rot_c1_x", "rot_c1_y",
      "rot_c1_z",     "vel_x",          "vel_y",     "vel_z",    "angvel_x", "angvel_y", "angvel_z", "finger_left",
      "finger_right", "gripper_closed", "q1",        "q2",       "q3",       "q4",       "q5",       "q6",
      "q7",           "progress",       "prev_fast", "prev_slow"};
  return names;
}

StateNormalization DefaultStateNormalization(const std::string& robot) {
  const robot::ArmModel& arm = robot::ArmByName(robot);
  StateNormalization n;
  // Workspace: table centre at x = y = 0, table top z = 0.8 m, home TCP 0.2 m above it.
  n.offset.segment<3>(0) << 0.0, 0.0, 0.95;
  n.scale.segment<3>(0) << 0.3, 0.3, 0.15;
  // Rotation columns are unit vectors: as they are.
  n.scale.segment<3>(9).setConstant(0.5);     // m/s (a full action is 1 m/s)
  n.scale.segment<3>(12).setConstant(2.0);    // rad/s
  n.offset.segment<2>(15).setConstant(0.02);  // finger slide 0..0.04 m -> -1..1
  n.scale.segment<2>(15).setConstant(0.02);
  n.offset[17] = 0.5;
  n.scale[17] = 0.5;
  const robot::JointVector lower = arm.lower_rad, upper = arm.upper_rad;
  n.offset.segment<7>(18) = 0.5 * (lower + upper);
  n.scale.segment<7>(18) = 0.5 * (upper - lower);
  n.offset[25] = 0.5;  // progress 0..1 -> -1..1
  n.scale[25] = 0.5;
  n.offset.segment<2>(26).setConstant(0.5);
  n.scale.segment<2>(26).setConstant(0.5);
  return n;
}

std::string RobotOfNormalization(const StateNormalization& n) {
  if (n.offset.size() < kSwitcherStateDim || n.scale.size() < kSwitcherStateDim) return "";
  for (const std::string& robot : robot::ArmNames()) {
    const StateNormalization d = DefaultStateNormalization(robot);
    if (n.offset.segment<7>(18).isApprox(d.offset.segment<7>(18), 1e-9) &&
        n.scale.segment<7>(18).isApprox(d.scale.segment<7>(18), 1e-9)) {
      return robot;
    }
  }
  return "";
}

nlohmann::json ToJson(const StateNormalization& n) {
  return {{"offset", std::vector<double>(n.offset.data(), n.offset.data() + n.offset.size())},
          {"scale", std::vector<double>(n.scale.data(), n.scale.data() + n.scale.size())}};
}

StateNormalization StateNormalizationFromJson(const nlohmann::json& j, int dim) {
  const auto offset = j.at("offset").get<std::vector<double>>();
  const auto scale = j.at("scale").get<std::vector<double>>();
  if (static_cast<int>(offset.size()) != dim || static_cast<int>(scale.size()) != dim) {
    throw std::invalid_argument("state normalisation: expected " + std::to_string(dim) + " offsets and scales, got " +
                                std::to_string(offset.size()) + " and " + std::to_string(scale.size()));
  }
  StateNormalization n;
  n.offset.resize(dim);
  n.scale.resize(dim);
  for (int i = 0; i < dim; ++i) {
    if (!(scale[i] > 0))
      throw std::invalid_argument("state normalisation: scale of feature " + std::to_string(i) + " is not positive");
    n.offset[i] = offset[i];
    n.scale[i] = scale[i];
  }
  return n;
}

Vector RawSwitcherState(const robot::ArmState& s, int tick, int max_steps, int previous_system) {
  Vector x(kSwitcherStateDim);
  const Eigen::Matrix3d rotation = s.ee_orientation.normalized().toRotationMatrix();
  x.segment<3>(0) = s.ee_position_m;
  x.segment<3>(3) = rotation.col(0);
  x.segment<3>(6) = rotation.col(1);
  x.segment<3>(9) = s.ee_linear_velocity_m_s;
  x.segment<3>(12) = s.ee_angular_velocity_rad_s;
  x[15] = s.finger_left_m;
  x[16] = s.finger_right_m;
  x[17] = s.gripper_closed ? 1.0 : 0.0;
  x.segment<7>(18) = s.joints_rad;
  x[25] = max_steps > 0 ? static_cast<double>(tick) / max_steps : 0.0;
  x[26] = previous_system == 0 ? 1.0 : 0.0;
  x[27] = previous_system == 1 ? 1.0 : 0.0;
  return x;
}

Vector NormalizedSwitcherState(const robot::ArmState& state, int tick, int max_steps, int previous_system,
                               const StateNormalization& n) {
  return (RawSwitcherState(state, tick, max_steps, previous_system) - n.offset).cwiseQuotient(n.scale);
}

SwitcherContext SwitcherHistory::Context(int tick, int max_steps, int previous_system, int task_index) const {
  SwitcherContext c;
  c.tick = tick;
  c.max_steps = max_steps;
  c.previous_system = previous_system;
  c.ticks_since_slow = last_slow_tick_ < 0 ? tick : tick - last_slow_tick_;
  c.slow_calls = slow_calls_;
  c.task_index = task_index;
  return c;
}

void SwitcherHistory::Record(int system, int tick) {
  if (tick <= last_tick_) return;
  last_tick_ = tick;
  if (system != 1) return;
  last_slow_tick_ = tick;
  ++slow_calls_;
}

namespace {

// Names of a group's features (`two_arms`: the layout has the group arm1).
std::vector<std::string> GroupNames(const std::string& group, bool two_arms) {
  std::vector<std::string> names;
  if (group == "arm1") {
    for (int i = 0; i < kArmFeatures; ++i) names.push_back("arm1_" + SwitcherStateNames()[i]);
  } else if (group == "held") {
    names = {"held"};
    if (two_arms) names.push_back("arm1_held");
  } else if (group == "task") {
    for (int i = 0; i < kTaskSlots; ++i) names.push_back("task_" + std::to_string(i));
  } else {
    names = {group};
  }
  return names;
}

double Held(const robot::ArmState& s) {
  return s.gripper_closed && s.finger_left_m + s.finger_right_m > kHeldOpeningM ? 1.0 : 0.0;
}

}  // namespace

const std::vector<std::string>& SwitcherStateLayout::Groups() {
  static const std::vector<std::string> groups = {"arm1", "held", "since_slow", "slow_calls", "task"};
  return groups;
}

SwitcherStateLayout::SwitcherStateLayout(const std::vector<std::string>& extras, const std::string& robot)
    : robot_(robot) {
  robot::ArmByName(robot);  // names the known ones
  const bool two_arms = std::count(extras.begin(), extras.end(), "arm1") > 0;
  for (const std::string& group : Groups()) {
    const long count = std::count(extras.begin(), extras.end(), group);
    if (count > 1) throw std::invalid_argument("switcher state: feature group '" + group + "' named twice");
    if (count == 0) continue;
    extras_.push_back(group);
    for (const std::string& name : GroupNames(group, two_arms)) names_.push_back(name);
  }
  for (const std::string& group : extras) {
    if (std::find(Groups().begin(), Groups().end(), group) == Groups().end()) {
      throw std::invalid_argument("switcher state: unknown feature group '" + group +
                                  "' (known: arm1, held, since_slow, slow_calls, task)");
    }
  }
}

SwitcherStateLayout SwitcherStateLayout::FromFeatureNames(const std::vector<std::string>& names) {
  const std::vector<std::string>& base = SwitcherStateNames();
  if (names.size() < base.size() || !std::equal(base.begin(), base.end(), names.begin())) {
    throw std::invalid_argument("switcher state: the features do not start with this build's " +
                                std::to_string(base.size()) + " base features");
  }
  std::vector<std::string> extras;
  size_t at = base.size();
  for (const std::string& group : Groups()) {
    const bool two_arms = std::find(extras.begin(), extras.end(), "arm1") != extras.end();
    const std::vector<std::string> group_names = GroupNames(group, two_arms);
    if (at < names.size() && names[at] == group_names.front()) {
      if (names.size() - at < group_names.size() ||
          !std::equal(group_names.begin(), group_names.end(), names.begin() + static_cast<long>(at))) {
        throw std::invalid_argument("switcher state: feature group '" + group + "' is incomplete");
      }
      extras.push_back(group);
      at += group_names.size();
    }
  }
  if (at != names.size()) throw std::invalid_argument("switcher state: unknown feature '" + names[at] + "'");
  return SwitcherStateLayout(extras);
}

bool SwitcherStateLayout::has(const std::string& group) const {
  return std::find(extras_.begin(), extras_.end(), group) != extras_.end();
}

StateNormalization SwitcherStateLayout::DefaultNormalization() const {
  StateNormalization n = DefaultStateNormalization(robot_);
  n.offset.conservativeResize(dim());
  n.scale.conservativeResize(dim());
  // Every derived feature lies in [0, 1]: -> [-1, 1].
  n.offset.tail(dim() - kSwitcherStateDim).setConstant(0.5);
  n.scale.tail(dim() - kSwitcherStateDim).setConstant(0.5);
  if (has("arm1")) {  // the second arm's features as the first arm's
    n.offset.segment<kArmFeatures>(kSwitcherStateDim) = n.offset.head<kArmFeatures>();
    n.scale.segment<kArmFeatures>(kSwitcherStateDim) = n.scale.head<kArmFeatures>();
  }
  return n;
}

Vector SwitcherStateLayout::Raw(const std::vector<robot::ArmState>& arms, const SwitcherContext& c) const {
  if (static_cast<int>(arms.size()) != num_arms()) {
    throw std::invalid_argument("switcher state: a layout of " + std::to_string(num_arms()) +
                                " arm(s) given a robot state of " + std::to_string(arms.size()));
  }
  Vector x(dim());
  x.head(kSwitcherStateDim) = RawSwitcherState(arms[0], c.tick, c.max_steps, c.previous_system);
  int at = kSwitcherStateDim;
  for (const std::string& group : extras_) {
    if (group == "arm1") {
      x.segment<kArmFeatures>(at) = RawSwitcherState(arms[1], 0, 0, -1).head<kArmFeatures>();
      at += kArmFeatures;
    } else if (group == "held") {
      for (const robot::ArmState& arm : arms) x[at++] = Held(arm);
    } else if (group == "since_slow") {
      x[at++] = std::clamp(static_cast<double>(c.ticks_since_slow) / kSinceSlowTicks, 0.0, 1.0);
    } else if (group == "slow_calls") {
      x[at++] = std::min(1.0, static_cast<double>(c.slow_calls) / kSlowCallsScale);
    } else {  // task
      for (int i = 0; i < kTaskSlots; ++i) x[at++] = c.task_index == i ? 1.0 : 0.0;
    }
  }
  return x;
}

Vector SwitcherStateLayout::Normalized(const std::vector<robot::ArmState>& arms, const SwitcherContext& context,
                                       const StateNormalization& n) const {
  if (n.offset.size() != dim() || n.scale.size() != dim()) {
    throw std::invalid_argument("switcher state: a normalisation of " + std::to_string(n.offset.size()) +
                                " features for a layout of " + std::to_string(dim()));
  }
  return (Raw(arms, context) - n.offset).cwiseQuotient(n.scale);
}

Vector SwitcherStateLayout::Raw(const robot::ArmState& state, const SwitcherContext& context) const {
  return Raw(std::vector<robot::ArmState>{state}, context);
}

Vector SwitcherStateLayout::Normalized(const robot::ArmState& state, const SwitcherContext& context,
                                       const StateNormalization& n) const {
  return Normalized(std::vector<robot::ArmState>{state}, context, n);
}

}  // namespace ems::learning::rl
