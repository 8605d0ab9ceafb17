# Stage II data: rollouts of the trained System 2 (chunk 5 + 1 redundant), the teacher
# System 1 is distilled from. The arm driver adds the same DART disturbance as in
# Stage I, so the log pairs off-course states with System 2's commanded actions.
#   ./ems collect experiments/collect/stage2_s2_rollouts.yaml --per-task 50 --out data/stage2
experiment: stage2_s2_rollouts
system: S2
clock: lockstep
suite: spatial
trials: 1
slow_policy: {kind: ems-model, model: models/s2, executable: 5, redundant: 1}
switcher: {kind: always-slow}
arm_driver: {perturbation: {translation_std: 0.08, rotation_std: 0.03, seed: 2}}
