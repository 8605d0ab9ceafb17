# The rule-based expert in both slots: checks the rig itself (tests, benchmarks, data
# collection for Stage I) without any learned model.
# System 2 only: the slow, chunked policy at every decision (chunk 5 + 1 redundant).
experiment: expert_s2_only
system: S2
clock: lockstep
suite: spatial
trials: 2
slow_policy: {kind: expert, executable: 5, redundant: 1}
switcher: {kind: always-slow}
