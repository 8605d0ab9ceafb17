# Fixed switching, slow once every k decisions, k = 2, 4, 6, 8 (issue 16's acceptance
# sweep): 2 trials per task each, one shard per setting.
#   ./ems sweep experiments/sweeps/fixed_k.yaml --out runs/sweep_fixed_k                 (here)
#   ./ems sweep experiments/sweeps/fixed_k.yaml --out runs/sweep_fixed_k --backend slurm  (cluster)
#   ./ems analyze runs/sweep_fixed_k
sweep: fixed_k
experiment: experiments/fixed_switching.yaml
trials: 2
shards: 1
set: [log.cameras=false]
grid:
  switcher.every_k: [2, 4, 6, 8]
local: {parallel: 2}
slurm: {cpus_per_task: 1, mem: 512M, time: "00:30:00"}   # 2 shards at a time on a 2-CPU node
