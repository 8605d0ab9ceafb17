#!/usr/bin/env python3
"""Bundle a trained model into models/: copy model.pt and manifest.json, and write its
provenance.json (the trainer's) with the held-out evaluation added from the
evaluation's report (experiments/pipeline/evaluate.sh OUT: OUT/report/summary.json,
OUT/wall_s.txt).

  experiments/pipeline/bundle.py MODEL_DIR EVAL_DIR DEST_DIR --command "EVALUATION COMMAND" [--execution TEXT]
                                 [--executable N]

--executable N writes N as the manifest's default of actions executed per inference
(what `ems serve` and a slot without `executable` use) and records the change in the
provenance: the trainer writes 1 for the keypoint-CNN family, whose single-step use
ensembles its predictions, which a model run on its chunks must not do.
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
    parser.add_argument("--executable", type=int, default=0, help="the manifest's default executable actions")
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
    shutil.copyfile(os.path.join(args.model_dir, "model.pt"), os.path.join(args.dest_dir, "model.pt"))
    with open(os.path.join(args.model_dir, "manifest.json")) as f:
        manifest = json.load(f)
    if args.executable:
        if not 1 <= args.executable <= manifest["chunk"]:
            print(f"bundle: --executable must be 1..{manifest['chunk']}", file=sys.stderr)
            return 2
        provenance["manifest_executable"] = (f"set to {args.executable} at bundling (the trainer wrote "
                                             f"{manifest['executable']}): the model runs on its chunks")
        manifest["executable"] = args.executable
    with open(os.path.join(args.dest_dir, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
        f.write("\n")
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
