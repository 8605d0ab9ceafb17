# EMS with the offline IQL switcher (models/switcher_iql, Stage III: 20000 steps on the
# transitions of 595 episodes on training seeds: random switching with one slow chance
# per episode from [0, 0.1, 0.25, 0.5, 1], and fixed every-4; normalised advantages, AWR).
experiment: ems_iql
system: EMS-IQL
clock: lockstep
suite: spatial
trials: 2
fusion: true
slow_policy: {kind: ems-model, model: models/s2, executable: 5, redundant: 1}
fast_policy: {kind: ems-model, model: models/s1, executable: 4, redundant: 0}
switcher: {kind: iql, model: models/switcher_iql}
