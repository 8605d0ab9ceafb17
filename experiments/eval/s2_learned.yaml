# Evaluation of a learned System 2 alone (chunk 5 + 1 redundant) on held-out seeds.
#   ./ems launch experiments/eval/s2_learned.yaml --set trials=50 --set slow_policy.model=DIR
experiment: s2_learned
system: S2
clock: lockstep
suite: spatial
trials: 50
seed_base: 100000
slow_policy: {kind: ems-model, model: models/s2, executable: 5, redundant: 1}
switcher: {kind: always-slow}
