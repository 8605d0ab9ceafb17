# Table II's dual-arm row, System 1 alone: the learned ACT-style System 1 (a small
# transformer predicting 20-action chunks, one action per tick as their temporal
# ensemble, ACT's exp(-0.01 i)), from experiments/pipeline/dual_arm.sh.
experiment: dual_arm_s1_only
system: S1
clock: lockstep
robot: rm75
suite: dual_arm
trials: 2
render: {cameras: [agentview, left_eye_in_hand, right_eye_in_hand]}
slow_policy: {kind: expert, executable: 5, redundant: 1}
fast_policy: {kind: ems-model, model: data/dual_arm/models/s1, executable: 1, redundant: 0}
switcher: {kind: always-fast}
