# The published fixed baseline (FiS-VLA's best setting) with the learned models: the slow
# system once every 4 chunk-slots of 5 ticks, i.e. one slow chunk of 5 then fast chunks
# until the cycle's 20 ticks are over (with System 1's chunks of 4: 16 fast steps, so
# rho_sw = 5/16 = 0.31; the published 5/15 = 0.33 has one fast action per chunk), with
# action fusion at every handoff.
experiment: fixed_switching
system: fixed-every-4
clock: lockstep
suite: spatial
trials: 2
fusion: true
slow_policy: {kind: ems-model, model: models/s2, executable: 5, redundant: 1}
fast_policy: {kind: ems-model, model: models/s1, executable: 4, redundant: 0}
switcher: {kind: every-k, every_k: 4}
