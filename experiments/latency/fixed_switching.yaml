# fixed_switching with the paper's systems' inference latency modelled (issue 13), lockstep, the
# arm holding while a chunk is computed (while_waiting: hold, LIBERO's synchronous loop).
# System 2 as PI0: ~10 Hz inference, one 5-action chunk per ~100 ms (the source work;
# openpi executes 5 actions of each chunk); normal(100, 10) ms, at least 60 ms.
# System 1 as BC-ViLT: ~100 Hz, normal(10, 2) ms, at least 5 ms: within one 50 ms tick,
# so it never holds the arm. A slow call holds it 2 ticks up to 100 ms, 3 beyond
# (learning::LatencyTicks).
#   ./ems launch experiments/latency/fixed_switching.yaml --set trials=50
experiment: fixed_switching_latency
system: fixed-every-4-latency
clock: lockstep
suite: spatial
trials: 2
fusion: true
slow_policy: {kind: ems-model, model: models/s2, executable: 5, redundant: 1,
              latency: {kind: normal, mean_ms: 100, std_ms: 10, min_ms: 60}}
fast_policy: {kind: ems-model, model: models/s1, executable: 4, redundant: 0,
              latency: {kind: normal, mean_ms: 10, std_ms: 2, min_ms: 5}}
switcher: {kind: every-k, every_k: 4}
latency_seed: 1
while_waiting: hold
