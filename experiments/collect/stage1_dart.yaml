# Stage I demonstrations: the rule-based expert (the stand-in for teleoperation) acting
# every step, with DART disturbances: the arm driver executes the commanded action plus
# Gaussian noise while the log keeps the commanded action, so the demonstrations show
# how to recover from the drift a learned policy will cause.
#   ./ems collect experiments/collect/stage1_dart.yaml --per-task 50 --out data/stage1
experiment: stage1_dart
system: S1
clock: lockstep
suite: spatial
trials: 1
fast_policy: {kind: expert, executable: 1, redundant: 0}
switcher: {kind: always-fast}
arm_driver: {perturbation: {translation_std: 0.08, rotation_std: 0.03, seed: 1}}
