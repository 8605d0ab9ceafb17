# Table II's dual-arm row, System 2 alone: the learned two-arm System 2 (a keypoint CNN
# on agentview and both wrists, 22 proprio features, 14-D actions, a 20-action chunk of
# which the slot executes 10), from experiments/pipeline/dual_arm.sh.
experiment: dual_arm_s2_only
system: S2
clock: lockstep
robot: rm75
suite: dual_arm
trials: 2
render: {cameras: [agentview, left_eye_in_hand, right_eye_in_hand]}
slow_policy: {kind: ems-model, model: data/dual_arm/models/s2, executable: 10, redundant: 1}
fast_policy: {kind: expert, executable: 1, redundant: 0}
switcher: {kind: always-slow}
