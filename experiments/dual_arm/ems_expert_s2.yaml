# Stack Bowls Two with a learned two-arm switcher: the bimanual expert as System 2 (the
# learned dual-arm System 2 is not competent yet), the ACT-style learned System 1, and
# EMS-DQN deciding on both arms' states (state groups arm1 and held, RM75 ranges).
# Trained and evaluated by experiments/pipeline/dual_arm_switcher.sh.
experiment: dual_arm_ems_expert_s2
system: EMS-DQN
clock: lockstep
robot: rm75
suite: dual_arm
trials: 2
fusion: true
render: {cameras: [agentview, left_eye_in_hand, right_eye_in_hand]}
slow_policy: {kind: expert, executable: 5, redundant: 1}
fast_policy: {kind: ems-model, model: data/dual_arm/models/s1, executable: 1, redundant: 0}
switcher: {kind: dqn, model: data/dual_arm_switcher/switcher_dqn}
