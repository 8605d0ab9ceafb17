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

--biases B,... evaluates every model at each switcher.slow_bias (added to the model's
own manifest slow_bias); DIR/selected's manifest.json carries the chosen one, and
selection.json names it. --final-only skips the
snapshots. --objective completion chooses for time instead (issue 13): among the
candidates whose success rate is at most --within points under the --baseline
evaluation's (run on the same validation seeds), the lowest mean completion time.

  experiments/pipeline/select_switcher.py DIR [--trials 20] [--sets 2] [--max-rho 0.15]
      [--experiment experiments/ems.yaml] [--biases 0] [--final-only]
      [--objective success|completion --baseline VALIDATION_DIR --within 2]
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
            "rho_sw": slow / fast if fast else None,  # None: no fast action (JSON null)
            "mean_completion_s": sum(e["completion_s"] for e in episodes) / max(1, len(episodes))}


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
    parser.add_argument("--biases", default="0", help="comma-separated switcher.slow_bias values")
    parser.add_argument("--final-only", action="store_true")
    parser.add_argument("--objective", choices=("success", "completion"), default="success")
    parser.add_argument("--baseline", help="completion: a validation evaluation folder of the reference system")
    parser.add_argument("--within", type=float, default=2.0, help="completion: points of S.R. below the baseline")
    args = parser.parse_args()
    biases = [float(b) for b in args.biases.split(",")]
    if args.objective == "completion" and not args.baseline:
        sys.exit("select_switcher: --objective completion needs --baseline VALIDATION_DIR")
    train_dir = os.path.abspath(args.dir)
    candidates = []
    snapshots = os.path.join(train_dir, "snapshots")
    if os.path.isdir(snapshots) and not args.final_only:
        candidates += [os.path.join(snapshots, s) for s in sorted(os.listdir(snapshots))]
    candidates.append(train_dir)
    rows = []
    for model, bias in [(m, b) for m in candidates for b in biases]:
        if not os.path.exists(os.path.join(model, "manifest.json")):
            continue
        name = ("final" if model == train_dir else os.path.basename(model)) + ("" if bias == 0 else "_bias%g" % bias)
        out = os.path.join(train_dir, "validation", name)
        trained = ""
        checkpoint = os.path.join(train_dir, "checkpoint", "trainer.json")
        if model == train_dir and os.path.exists(checkpoint):  # a model folder without one does not change
            with open(checkpoint) as f:
                trained = str(json.load(f)["episodes"])
        stamp = os.path.join(out, "model_episodes.txt")
        stale = model == train_dir and (not os.path.exists(stamp) or open(stamp).read() != trained)
        if stale or not os.path.exists(os.path.join(out, "report", "summary.json")):
            shutil.rmtree(out, ignore_errors=True)
            env = dict(os.environ, SEED_BASE=str(args.seed_base))
            subprocess.run([os.path.join(ROOT, "experiments/pipeline/evaluate.sh"), args.experiment, out,
                            str(args.trials), str(args.sets), "--", "--set", "switcher.kind=dqn", "--set",
                            "switcher.model=" + model, "--set", "switcher.slow_bias=%g" % bias, "--set",
                            "system=EMS-DQN-validation"],
                           cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL)
            with open(stamp, "w") as f:
                f.write(trained)
        row = dict(measure(out), model=os.path.relpath(model, ROOT), name=name, slow_bias=bias)
        rows.append(row)
        print("%-22s S.R. %5.1f %%  rho_sw %s  completion %.2f s  (%d episodes)" % (
            name, 100 * row["success_rate"], rho_text(row["rho_sw"]), row["mean_completion_s"], row["episodes"]),
            flush=True)
    if not rows:
        sys.exit("select_switcher: no model folder (manifest.json) in %s or its snapshots" % train_dir)
    rho = lambda r: float("inf") if r["rho_sw"] is None else r["rho_sw"]
    baseline = None
    if args.objective == "completion":
        baseline = measure(os.path.abspath(args.baseline))
        floor = baseline["success_rate"] - args.within / 100
        within = [(i, r) for i, r in enumerate(rows) if r["success_rate"] >= floor - 1e-12]
    else:
        within = [(i, r) for i, r in enumerate(rows) if rho(r) <= args.max_rho]
    cap_met = bool(within)
    if cap_met and args.objective == "completion":
        best = min(within, key=lambda ir: (ir[1]["mean_completion_s"], -ir[1]["success_rate"], ir[0]))[1]
    elif args.objective == "completion":
        best = max(enumerate(rows), key=lambda ir: (ir[1]["success_rate"], -ir[0]))[1]
    elif cap_met:
        best = max(within, key=lambda ir: (ir[1]["success_rate"], -rho(ir[1]), ir[0]))[1]
    else:
        best = min(enumerate(rows), key=lambda ir: (rho(ir[1]), -ir[1]["success_rate"], -ir[0]))[1]
    selected = os.path.join(train_dir, "selected")
    shutil.rmtree(selected, ignore_errors=True)
    os.makedirs(selected)
    source = os.path.join(ROOT, best["model"])
    shutil.copy(os.path.join(source, "weights.json"), selected)
    with open(os.path.join(source, "manifest.json")) as f:
        manifest = json.load(f)
    # the chosen bias adds to the model's own, as the evaluations' switcher.slow_bias did
    bias = manifest.get("slow_bias", 0) + best["slow_bias"]
    manifest.pop("slow_bias", None)
    if bias != 0:
        manifest["slow_bias"] = bias
    with open(os.path.join(selected, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
    with open(os.path.join(train_dir, "selection.json"), "w") as f:
        json.dump({"seed_base": args.seed_base, "trials_per_task": args.trials, "max_rho_sw": args.max_rho,
                   "objective": args.objective, "baseline": baseline, "within_points": args.within,
                   "cap_met": cap_met, "candidates": rows, "selected": best["name"],
                   "selected_slow_bias": best["slow_bias"]}, f, indent=1)
    missed = " (none within the rho_sw cap: the lowest)" if args.objective == "success" else \
        " (none within the success floor: the most successful)"
    print("selected %s%s: S.R. %.1f %% at rho_sw %s, completion %.2f s, on validation seeds from %d -> %s "
          "(slow_bias %g)" % (best["name"], "" if cap_met else missed, 100 * best["success_rate"],
                              rho_text(best["rho_sw"]), best["mean_completion_s"], args.seed_base, selected,
                              best["slow_bias"]))


if __name__ == "__main__":
    sys.exit(main())
