# EMS with the bundled learned models: System 2 (models/s2) and System 1 (models/s1).
# The trained RL switcher lands with the Stage III results; until then this file runs
# the fixed every-4 schedule so the process set is the one EMS uses.
experiment: ems
system: EMS (placeholder schedule every-4 until a trained switcher ships)
clock: lockstep
suite: spatial
trials: 2
fusion: true
slow_policy: {kind: ems-model, model: models/s2, executable: 5, redundant: 1}
fast_policy: {kind: ems-model, model: models/s1, executable: 1, redundant: 0}
switcher: {kind: every-k, every_k: 4}
