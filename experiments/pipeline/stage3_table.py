#!/usr/bin/env python3
"""The Stage III table from evaluations' results.json (the runner's own counts, which
do not depend on the logger having received every datagram): one row per evaluation
folder (its set*/results.json together) with successes, S.R. and its 95 % Wilson
interval, rho_sw = slow / fast executed actions, mean steps, slow calls per episode
and mean completion (sim s in lockstep), in markdown.

  experiments/pipeline/stage3_table.py EVAL_DIR... [--tasks] [--latency]
--tasks adds one line per evaluation with its successes per task; --latency adds the
modelled-latency columns (issue 13): idle ticks (the arm held waiting for a chunk) and
stale actions dropped per episode, each row's completion over the first row's, and the
completion of the successful episodes alone (a failure's timeout left out) with its ratio.
"""
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from eval_table import wilson  # noqa: E402


def episodes_of(folder):
    """The episodes and system label of an evaluation folder (its sets) or of one run folder."""
    runs = [folder] if os.path.exists(os.path.join(folder, "results.json")) else [
        os.path.join(folder, d) for d in sorted(os.listdir(folder)) if d.startswith("set")]
    episodes, system = [], ""
    for run in runs:
        path = os.path.join(run, "results.json")
        if os.path.exists(path):
            with open(path) as f:
                results = json.load(f)
            episodes += results["episodes"]
            system = results.get("system", system)
    return system, episodes


def main(argv):
    show_tasks = "--tasks" in argv
    latency = "--latency" in argv
    folders = [a for a in argv if a not in ("--tasks", "--latency")]
    if not folders:
        sys.exit(__doc__)
    extra = (" idle ticks / episode | dropped / episode | completion / first row | completion of successes (s) |"
             " ÷ first row |") if latency else ""
    print("| system | folder | successes | S.R. | 95 % Wilson | rho_sw | mean steps | slow calls / episode | completion (s) |"
          + extra)
    print("|---|---|---|---|---|---|---|---|---|" + ("---|---|---|---|---|" if latency else ""))
    first_completion = first_success_completion = None
    task_lines = []
    for folder in folders:
        system, episodes = episodes_of(folder)
        n = len(episodes)
        if n == 0:
            continue
        successes = sum(1 for e in episodes if e["success"])
        slow = sum(e["n_slow_actions"] for e in episodes)
        fast = sum(e["n_fast_actions"] for e in episodes)
        low, high = wilson(successes, n)
        rho = "%.3f" % (slow / fast) if fast else "inf"
        completion = sum(e["completion_s"] for e in episodes) / n
        first_completion = first_completion or completion
        success_completion = sum(e["completion_s"] for e in episodes if e["success"]) / max(successes, 1)
        first_success_completion = first_success_completion or success_completion
        row = "| %s | `%s` | %d/%d | %.1f %% | [%.1f, %.1f] | %s | %.1f | %.2f | %.2f |" % (
            system, os.path.normpath(folder), successes, n, 100 * successes / n, 100 * low, 100 * high, rho,
            sum(e["steps"] for e in episodes) / n, sum(e["slow_calls"] for e in episodes) / n, completion)
        if latency:
            row += " %.1f | %.1f | %.2f | %.2f | %.2f |" % (
                sum(e.get("idle_ticks", 0) for e in episodes) / n, sum(e.get("dropped_actions", 0) for e in episodes) / n,
                completion / first_completion, success_completion, success_completion / first_success_completion)
        print(row)
        by_task = {}
        for e in episodes:
            s, t = by_task.get(e["task"], (0, 0))
            by_task[e["task"]] = (s + (1 if e["success"] else 0), t + 1)
        task_lines.append("%s: " % system + ", ".join("%s %d/%d" % (k, s, t) for k, (s, t) in sorted(by_task.items())))
    if show_tasks:
        print()
        for line in task_lines:
            print("- " + line)


if __name__ == "__main__":
    main(sys.argv[1:])
