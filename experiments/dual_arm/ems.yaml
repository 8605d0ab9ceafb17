# Table II's dual-arm row, EMS: the learned two-arm System 2 and the ACT-style System 1
# of experiments/pipeline/dual_arm.sh, and EMS-DQN trained on them (its steps dqn and
# eval_ems), deciding on both arms' states (state groups arm1 and held, RM75 ranges).
experiment: dual_arm_ems
system: EMS-DQN
clock: lockstep
robot: rm75
suite: dual_arm
trials: 2
fusion: true
render: {cameras: [agentview, left_eye_in_hand, right_eye_in_hand]}
slow_policy: {kind: ems-model, model: data/dual_arm/models/s2, executable: 10, redundant: 1}
fast_policy: {kind: ems-model, model: data/dual_arm/models/s1, executable: 1, redundant: 0}
switcher: {kind: dqn, model: data/dual_arm/switcher_dqn}
