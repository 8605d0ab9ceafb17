# EMS with the offline IQL switcher (models/switcher_iql, Stage III: 20000 steps on the
# transitions of 300 random-switching and every-4 episodes on training seeds).
experiment: ems_iql
system: EMS-IQL
clock: lockstep
suite: spatial
trials: 2
fusion: true
slow_policy: {kind: ems-model, model: models/s2, executable: 5, redundant: 1}
fast_policy: {kind: ems-model, model: models/s1, executable: 4, redundant: 0}
switcher: {kind: iql, model: models/switcher_iql}
