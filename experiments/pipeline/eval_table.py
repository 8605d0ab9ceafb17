#!/usr/bin/env python3
"""Print the per-task table of an evaluation (experiments/pipeline/evaluate.sh OUT):
successes, mean steps and failure classes per task, then the totals with the Wilson
interval, from OUT/report/summary.json.

  experiments/pipeline/eval_table.py OUT_DIR
"""
import json
import os
import sys

CLASSES = ["never_grasped", "wrong_object", "dropped_in_transport", "released_off_target", "still_trying_at_timeout",
           "fault"]


def wilson(successes, n, z=1.959963984540054):
    if n == 0:
        return 0.0, 0.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * ((p * (1 - p) / n + z * z / (4 * n * n)) ** 0.5) / (1 + z * z / n)
    return centre - half, centre + half


def combined(summary):
    """Per task and overall successes, trials, step sums and failure classes over every run of summary.json
    (evaluate.sh's process sets are runs of one evaluation)."""
    tasks, overall = {}, {"successes": 0, "trials": 0, "steps": 0.0, "failure_classes": {}}
    for run in summary["runs"]:
        for task, t in run["by_task"].items():
            into = tasks.setdefault(task, {"successes": 0, "trials": 0, "steps": 0.0, "failure_classes": {}})
            for target in (into, overall):
                target["successes"] += t["successes"]
                target["trials"] += t["trials"]
                target["steps"] += t["mean_steps"] * t["trials"]
                for name, count in t["failure_classes"].items():
                    target["failure_classes"][name] = target["failure_classes"].get(name, 0) + count
    for t in list(tasks.values()) + [overall]:
        t["mean_steps"] = t["steps"] / max(1, t["trials"])
        t["wilson95"] = wilson(t["successes"], t["trials"])
    return tasks, overall


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    with open(os.path.join(sys.argv[1], "report", "summary.json")) as f:
        tasks, o = combined(json.load(f))
    print("| task | successes | mean steps | " + " | ".join(c.replace("_", " ") for c in CLASSES) + " |")
    print("|---|---|---|" + "---|" * len(CLASSES))
    for task, t in tasks.items():
        classes = t["failure_classes"]
        print(f"| {task} | {t['successes']}/{t['trials']} | {t['mean_steps']:.1f} | " +
              " | ".join(str(classes.get(c, 0)) for c in CLASSES) + " |")
    low, high = o["wilson95"]
    print(f"\n{o['successes']}/{o['trials']} = {100 * o['successes'] / o['trials']:.1f} % [{100 * low:.1f}, {100 * high:.1f}], "
          f"mean steps {o['mean_steps']:.1f}; failures: " +
          ", ".join(f"{c.replace('_', ' ')} {o['failure_classes'].get(c, 0)}" for c in CLASSES if o['failure_classes'].get(c, 0)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
