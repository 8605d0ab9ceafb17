# The published fixed baseline (FiS-VLA's best setting) with the learned models: the slow
# system once every 4 chunk-slots, i.e. one slow chunk of 5 then 15 fast steps
# (rho_sw = 5/15 = 0.33), with action fusion at every handoff.
experiment: fixed_switching
system: fixed-every-4
clock: lockstep
suite: spatial
trials: 2
fusion: true
slow_policy: {kind: ems-model, model: models/s2, executable: 5, redundant: 1}
fast_policy: {kind: ems-model, model: models/s1, executable: 4, redundant: 0}
switcher: {kind: every-k, every_k: 4}
