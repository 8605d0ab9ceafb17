#!/usr/bin/env python3
"""Choose an online DQN switcher's model on validation seeds: every snapshot in
DIR/snapshots (snapshot_every in its train_config.json) and the final model in DIR are
evaluated with experiments/pipeline/evaluate.sh on training seeds from --seed-base
(40000: neither the DQN's 30000+, the behaviour data's 20000+ nor the held-out
100000+), and the one with the highest success rate among those whose rho_sw is at
most --max-rho wins (ties: the lower rho_sw, then the later snapshot; when none is
within the cap, the one with the lowest rho_sw, and selection.json says cap_met
false). Its folder is
copied to DIR/selected (a dqn model folder) and every figure goes to
DIR/selection.json. Resumable: an evaluation with a report is not run again (the final
model's again when training went on since: its episode count is kept beside it).

  experiments/pipeline/select_switcher.py DIR [--trials 20] [--sets 2] [--max-rho 0.15]
      [--experiment experiments/ems.yaml]
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from stage3_table import episodes_of  # noqa: E402


def measure(out_dir):
    """Successes, episodes and rho_sw (slow over fast executed actions) over the sets' results.json."""
    episodes = episodes_of(out_dir)[1]
    successes = sum(1 for e in episodes if e["success"])
    slow = sum(e["n_slow_actions"] for e in episodes)
    fast = sum(e["n_fast_actions"] for e in episodes)
    return {"episodes": len(episodes), "successes": successes, "success_rate": successes / max(1, len(episodes)),
            "rho_sw": slow / fast if fast else None}  # None: no fast action (JSON null)


def rho_text(rho):
    return "none" if rho is None else "%.3f" % rho


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dir")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--sets", type=int, default=2)
    parser.add_argument("--max-rho", type=float, default=0.15)
    parser.add_argument("--seed-base", type=int, default=40000)
    parser.add_argument("--experiment", default="experiments/ems.yaml")
    args = parser.parse_args()
    train_dir = os.path.abspath(args.dir)
    candidates = []
    snapshots = os.path.join(train_dir, "snapshots")
    if os.path.isdir(snapshots):
        candidates += [os.path.join(snapshots, s) for s in sorted(os.listdir(snapshots))]
    candidates.append(train_dir)
    rows = []
    for model in candidates:
        if not os.path.exists(os.path.join(model, "manifest.json")):
            continue
        name = "final" if model == train_dir else os.path.basename(model)
        out = os.path.join(train_dir, "validation", name)
        trained = ""
        if name == "final":
            with open(os.path.join(train_dir, "checkpoint", "trainer.json")) as f:
                trained = str(json.load(f)["episodes"])
        stamp = os.path.join(out, "model_episodes.txt")
        stale = name == "final" and (not os.path.exists(stamp) or open(stamp).read() != trained)
        if stale or not os.path.exists(os.path.join(out, "report", "summary.json")):
            shutil.rmtree(out, ignore_errors=True)
            env = dict(os.environ, SEED_BASE=str(args.seed_base))
            subprocess.run([os.path.join(ROOT, "experiments/pipeline/evaluate.sh"), args.experiment, out,
                            str(args.trials), str(args.sets), "--", "--set", "switcher.kind=dqn", "--set",
                            "switcher.model=" + model, "--set", "system=EMS-DQN-validation"],
                           cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL)
            with open(stamp, "w") as f:
                f.write(trained)
        row = dict(measure(out), model=os.path.relpath(model, ROOT), name=name)
        rows.append(row)
        print("%-14s S.R. %5.1f %%  rho_sw %s  (%d episodes)" % (name, 100 * row["success_rate"], rho_text(row["rho_sw"]),
                                                               row["episodes"]), flush=True)
    if not rows:
        sys.exit("select_switcher: no model folder (manifest.json) in %s or its snapshots" % train_dir)
    rho = lambda r: float("inf") if r["rho_sw"] is None else r["rho_sw"]
    within = [(i, r) for i, r in enumerate(rows) if rho(r) <= args.max_rho]
    cap_met = bool(within)
    if cap_met:
        best = max(within, key=lambda ir: (ir[1]["success_rate"], -rho(ir[1]), ir[0]))[1]
    else:
        best = min(enumerate(rows), key=lambda ir: (rho(ir[1]), -ir[1]["success_rate"], -ir[0]))[1]
    selected = os.path.join(train_dir, "selected")
    shutil.rmtree(selected, ignore_errors=True)
    os.makedirs(selected)
    source = os.path.join(ROOT, best["model"])
    for f in ("manifest.json", "weights.json"):
        shutil.copy(os.path.join(source, f), selected)
    with open(os.path.join(train_dir, "selection.json"), "w") as f:
        json.dump({"seed_base": args.seed_base, "trials_per_task": args.trials, "max_rho_sw": args.max_rho,
                   "cap_met": cap_met, "candidates": rows, "selected": best["name"]}, f, indent=1)
    print("selected %s%s: S.R. %.1f %% at rho_sw %s on validation seeds from %d -> %s" %
          (best["name"], "" if cap_met else " (none within the rho_sw cap: the lowest)", 100 * best["success_rate"],
           rho_text(best["rho_sw"]), args.seed_base, selected))


if __name__ == "__main__":
    sys.exit(main())
