# System 2 only: the learned slow, chunked policy (models/s2, chunk 5 + 1 redundant) at
# every decision. The rule-based expert in the same slot: experiments/expert/s2_only.yaml.
experiment: s2_only
system: S2
clock: lockstep
suite: spatial
trials: 2
slow_policy: {kind: ems-model, model: models/s2, executable: 5, redundant: 1}
switcher: {kind: always-slow}
