# Ablation: a System 1 trained on the expert demonstrations (models/s1_expert, the
# paper's teleoperation-trained System 1) instead of distilled from System 2.
experiment: s1_expert_only
system: S1 (expert-trained)
clock: lockstep
suite: spatial
trials: 2
fast_policy: {kind: ems-model, model: models/s1_expert, executable: 1, redundant: 0}
switcher: {kind: always-fast}
