#!/usr/bin/env python3
"""Whether two evaluations ran the same episodes: the runner's results.json of every
set*/ folder of A and of B, episode by episode, in every field that is not a wall-clock
timing (task, seed, success, reason, steps, action counts, calls, idle and dropped
actions). Prints the first differing episodes and a count; exit 1 when any differ.

  experiments/pipeline/same_episodes.py EVAL_A EVAL_B
e.g. experiments/pipeline/same_episodes.py data/stage3_v7/eval_fixed data/eq_check/fixed
"""
import glob
import json
import os
import sys

FIELDS = ["task", "seed", "success", "reason", "steps", "n_slow_actions", "n_fast_actions", "n_fused_actions",
          "slow_calls", "fast_calls", "idle_ticks", "dropped_actions"]


def episodes(folder):
    sets = sorted(glob.glob(os.path.join(folder, "set*", "results.json")))
    if not sets and os.path.exists(os.path.join(folder, "results.json")):
        sets = [os.path.join(folder, "results.json")]
    if not sets:
        sys.exit(f"same_episodes: no results.json under {folder}")
    found = []
    for path in sets:
        with open(path) as f:
            found += json.load(f)["episodes"]
    return found


def main(argv):
    if len(argv) != 2:
        sys.exit(__doc__)
    a, b = episodes(argv[0]), episodes(argv[1])
    differ = 0
    for x, y in zip(a, b):
        fields = [f for f in FIELDS if x.get(f) != y.get(f)]
        if fields:
            differ += 1
            if differ <= 10:
                print(x["task"], x["seed"], [(f, x.get(f), y.get(f)) for f in fields])
    differ += abs(len(a) - len(b))
    print(f"{len(a)} vs {len(b)} episodes; {differ} differ in {', '.join(FIELDS)}")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
