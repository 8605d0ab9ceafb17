# EMS with the bundled learned models: System 2 (models/s2), System 1 (models/s1) and
# the online enhanced-DQN switcher (models/switcher_dqn, Stage III: 1500 episodes on
# training seeds with these two systems, the slow call priced by dual ascent towards
# 0.13 of the ticks), with action fusion at every handoff.
# EMS-IQL: experiments/ems_iql.yaml (the same with models/switcher_iql).
experiment: ems
system: EMS-DQN
clock: lockstep
suite: spatial
trials: 2
fusion: true
slow_policy: {kind: ems-model, model: models/s2, executable: 5, redundant: 1}
fast_policy: {kind: ems-model, model: models/s1, executable: 4, redundant: 0}
switcher: {kind: dqn, model: models/switcher_dqn}
