# System 1 only: the learned fast policy (models/s1, distilled from System 2's rollouts)
# at every decision, executing its 4 predicted actions per inference (with the temporal
# ensemble of one action per tick, executable: 1, these keypoint CNNs hover at the
# grasp: docs/results.md). The expert-trained ablation: s1_expert_only.yaml.
experiment: s1_only
system: S1
clock: lockstep
suite: spatial
trials: 2
fast_policy: {kind: ems-model, model: models/s1, executable: 4, redundant: 0}
switcher: {kind: always-fast}
