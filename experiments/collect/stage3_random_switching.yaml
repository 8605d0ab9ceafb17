# Stage III behaviour data for offline IQL: the bundled learned System 2 and System 1
# with a seeded random switcher (slow with probability 0.25 at each boundary, so both
# systems are tried in every phase), fusion at every handoff, training seeds. Pair it
# with S1-only, S2-only and every-4 runs on training seeds:
#   ./ems collect experiments/collect/stage3_random_switching.yaml --per-task 20 --keep all --out data/stage3_random
#   ./ems dataset transitions data/stage3_random/round0_set* ... --out data/stage3.h5
experiment: stage3_random_switching
system: random-0.25
clock: lockstep
suite: spatial
trials: 1
fusion: true
slow_policy: {kind: ems-model, model: models/s2, executable: 5, redundant: 1}
fast_policy: {kind: ems-model, model: models/s1, executable: 4, redundant: 0}
switcher: {kind: random, slow_probability: 0.25, seed: 3}
