# Table II's dual-arm row, fixed switching: the learned System 2 every 4th decision,
# the ACT-style System 1 otherwise, with fusion at handoffs.
experiment: dual_arm_fixed_switching
system: fixed-every-4
clock: lockstep
robot: rm75
suite: dual_arm
trials: 2
fusion: true
render: {cameras: [agentview, left_eye_in_hand, right_eye_in_hand]}
slow_policy: {kind: ems-model, model: data/dual_arm/models/s2, executable: 10, redundant: 1}
fast_policy: {kind: ems-model, model: data/dual_arm/models/s1, executable: 1, redundant: 0}
switcher: {kind: every-k, every_k: 4}
