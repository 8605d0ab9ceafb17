#!/usr/bin/env python3
"""Bundle a trained model into models/: copy model.pt and manifest.json, and write its
provenance.json (the trainer's) with the held-out evaluation added from the
evaluation's report (experiments/pipeline/evaluate.sh OUT: OUT/report/summary.json,
OUT/wall_s.txt).

  experiments/pipeline/bundle.py MODEL_DIR EVAL_DIR DEST_DIR --command "EVALUATION COMMAND" [--execution TEXT]
"""
import argparse
import json
import os
import shutil
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from eval_table import combined  # noqa: E402


def fnv1a64(path):
    h = 0xcbf29ce484222325
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            for byte in block:
                h = ((h ^ byte) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("model_dir")
    parser.add_argument("eval_dir")
    parser.add_argument("dest_dir")
    parser.add_argument("--command", required=True, help="the evaluation's command line, recorded as is")
    parser.add_argument("--execution", default="", help="how the model was run in the evaluation")
    args = parser.parse_args()
    with open(os.path.join(args.model_dir, "provenance.json")) as f:
        provenance = json.load(f)
    with open(os.path.join(args.eval_dir, "report", "summary.json")) as f:
        summary = json.load(f)
    tasks, totals = combined(summary)
    per_task = {task: f"{t['successes']}/{t['trials']}" for task, t in tasks.items()}
    classes = {name: count for name, count in totals["failure_classes"].items() if count}
    evaluation = {
        "command": args.command,
        "episodes": totals["trials"],
        "successes": totals["successes"],
        "success_rate": round(totals["successes"] / totals["trials"], 4),
        "wilson_95": [round(x, 3) for x in totals["wilson95"]],
        "mean_steps": round(totals["mean_steps"], 1),
        "seeds": "100000-100049 per task, spatial suite, lockstep",
        "failure_classes": classes,
        "per_task_successes": per_task,
    }
    if args.execution:
        evaluation["execution"] = args.execution
    wall = os.path.join(args.eval_dir, "wall_s.txt")
    if os.path.exists(wall):
        with open(wall) as f:
            evaluation["wall_s"] = float(f.read())
    os.makedirs(args.dest_dir, exist_ok=True)
    for name in ("model.pt", "manifest.json"):
        shutil.copyfile(os.path.join(args.model_dir, name), os.path.join(args.dest_dir, name))
    provenance["evaluation"] = evaluation
    provenance["bundled"] = f"manifest.json and model.pt copied from {os.path.normpath(args.model_dir)}"
    provenance["weights_fnv1a64"] = fnv1a64(os.path.join(args.dest_dir, "model.pt"))
    with open(os.path.join(args.dest_dir, "provenance.json"), "w") as f:
        json.dump(provenance, f, indent=1)
        f.write("\n")
    print(f"bundled {args.model_dir} -> {args.dest_dir}: {evaluation['successes']}/{evaluation['episodes']} "
          f"({100 * evaluation['success_rate']:.1f} %)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
