# DAgger for System 2 (issue 11): rollouts of a trained System 2 on training seeds with
# the Stage I disturbance, every episode kept (failures are the states the learner most
# needs labelled), then relabelled with the expert re-synced to each logged SIM_STATE:
#   ./ems collect experiments/collect/dagger_s2.yaml --per-task 50 --keep all \
#       --seed-base 50000 --set slow_policy.model=models/s2_v2 --out data/dagger_s2_r1
#   ./ems dataset relabel data/stage1_v2/round* data/dagger_s2_r1/round* --teacher expert \
#       --out data/dagger_s2_r1.h5
experiment: dagger_s2
system: S2
clock: lockstep
suite: spatial
trials: 1
slow_policy: {kind: ems-model, model: models/s2_v2, executable: 5, redundant: 1}
switcher: {kind: always-slow}
arm_driver: {perturbation: {translation_std: 0.08, rotation_std: 0.03, seed: 3}}
