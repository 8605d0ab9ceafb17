# System 1 only: the learned fast, single-step policy (models/s1, distilled from System 2
# rollouts) at every step. The expert-trained ablation: s1_expert_only.yaml.
experiment: s1_only
system: S1
clock: lockstep
suite: spatial
trials: 2
fast_policy: {kind: ems-model, model: models/s1, executable: 1, redundant: 0}
switcher: {kind: always-fast}
