# The rule-based expert in both slots: checks the rig itself (tests, benchmarks, data
# collection for Stage I) without any learned model.
# System 1 only: the fast, single-step policy at every decision.
experiment: expert_s1_only
system: S1
clock: lockstep
suite: spatial
trials: 2
fast_policy: {kind: expert, executable: 1, redundant: 0}
switcher: {kind: always-fast}
