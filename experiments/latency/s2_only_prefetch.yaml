# s2_only with PI0's modelled latency (as experiments/latency/s2_only.yaml: normal(100,
# 10) ms, at least 60 ms, so 2 or 3 ticks per slow call), hidden by prefetching (issue
# 13): the arm keeps executing the queue while a chunk is computed (while_waiting:
# continue); the next decision opens when 3 actions are left, and its chunk's first 2-3
# actions, for ticks already past when it is delivered, are dropped. The chunk therefore
# carries 8 executable actions (the model predicts 10), so 5-6 run per slow call, as in
# the synchronous baseline.
#   ./ems launch experiments/latency/s2_only_prefetch.yaml --set trials=50
experiment: s2_only_prefetch
system: S2-prefetch
clock: lockstep
suite: spatial
trials: 2
slow_policy: {kind: ems-model, model: models/s2, executable: 8, redundant: 1,
              latency: {kind: normal, mean_ms: 100, std_ms: 10, min_ms: 60}}
switcher: {kind: always-slow}
latency_seed: 1
while_waiting: continue
prefetch_ticks: 3
overlap: incoming
