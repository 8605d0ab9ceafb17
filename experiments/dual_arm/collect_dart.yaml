# Stage I demonstrations for the dual-arm task: the bimanual expert (one planner per
# arm, ExpertTeam) acting every step in the fast slot, with the DART disturbance on both
# arms' executed motion (the log keeps the commanded 14-D action), agentview and both
# wrist views logged.
#   ./ems collect experiments/dual_arm/collect_dart.yaml --per-task 200 --out data/dual_arm/stage1
experiment: dual_arm_stage1_dart
system: S1
clock: lockstep
robot: rm75
suite: dual_arm
trials: 1
render: {cameras: [agentview, left_eye_in_hand, right_eye_in_hand]}
slow_policy: {kind: expert, executable: 5, redundant: 1}
fast_policy: {kind: expert, executable: 1, redundant: 0}
switcher: {kind: always-fast}
arm_driver: {perturbation: {translation_std: 0.08, rotation_std: 0.03, seed: 1}}
