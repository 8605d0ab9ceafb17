# Evaluation of a learned System 1 alone (one action per step) on held-out seeds.
#   ./ems launch experiments/eval/s1_learned.yaml --set trials=50 --set fast_policy.model=DIR
experiment: s1_learned
system: S1
clock: lockstep
suite: spatial
trials: 50
seed_base: 100000
fast_policy: {kind: ems-model, model: models/s1, executable: 1, redundant: 0}
switcher: {kind: always-fast}
