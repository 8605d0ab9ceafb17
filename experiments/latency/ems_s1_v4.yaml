# ems.yaml with the bundled models/s1_v4 as System 1 (issue 13): System 1 trained on the
# expert's Stage I demonstrations (64 px, 90.2 % alone, docs/results.md "System 1 at
# 90.2 %"), not distilled from System 2 like models/s1 (84 %). Its real inference is
# about 10 ms (./ems bench policies), the profile's BC-ViLT latency. The switcher,
# models/switcher_dqn_latency, was trained with this pair under this latency, its reward
# priced on time (tick_cost 0.002), and its slow_bias (-0.04, in its manifest) chosen on
# validation seeds for completion time (experiments/pipeline/latency_switcher.sh with
# EXPERIMENT=experiments/latency/ems_s1_v4.yaml; its provenance.json).
#   experiments/pipeline/evaluate.sh experiments/latency/ems_s1_v4.yaml OUT 50 2
# ems with the paper's systems' inference latency modelled (issue 13), lockstep, the
# arm holding while a chunk is computed (while_waiting: hold, LIBERO's synchronous loop).
# System 2 as PI0: ~10 Hz inference, one 5-action chunk per ~100 ms (the source work;
# openpi executes 5 actions of each chunk); normal(100, 10) ms, at least 60 ms.
# System 1 as BC-ViLT: ~100 Hz, normal(10, 2) ms, at least 5 ms: within one 50 ms tick,
# so it never holds the arm. A slow call holds it 2 ticks up to 100 ms, 3 beyond
# (learning::LatencyTicks).
#   ./ems launch experiments/latency/ems.yaml --set trials=50
experiment: ems_latency_s1_v4
system: EMS-DQN-latency-s1_v4
clock: lockstep
suite: spatial
trials: 2
fusion: true
slow_policy: {kind: ems-model, model: models/s2, executable: 5, redundant: 1,
              latency: {kind: normal, mean_ms: 100, std_ms: 10, min_ms: 60}}
fast_policy: {kind: ems-model, model: models/s1_v4, executable: 4, redundant: 0,
              latency: {kind: normal, mean_ms: 10, std_ms: 2, min_ms: 5}}
switcher: {kind: dqn, model: models/switcher_dqn_latency}
latency_seed: 1
while_waiting: hold
