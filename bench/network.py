#!/usr/bin/env python3
"""Impaired remote slow policy (issue 17): the slow policy on a port of its own behind
ems_relay, at each one-way delay and loss rate of a grid, in realtime.

For every cell the experiment (default experiments/expert/s2_only.yaml: the expert in
the slow slot, chunk 5 + 1) runs with
  processes.slow_policy.network = {delay_ms: D, jitter_ms: D / 5, loss: P, seed: 1}
and --set trials=T (10 tasks x T episodes), rendering off unless --render, and one
row without the relay first ("direct"). Prints per cell: success, mean completion,
idle ticks per episode (ticks the arm held with nothing to execute: realtime ticks
without a command, plus lockstep WAITs), the datagrams the relay lost (all channels,
and the decisions and chunks among them), the fuser's re-requests and late chunks
(duplicates and answers that came after a re-request was answered), HOLDs and faults.

  bench/network.py [--experiment E] [--trials T] [--clock realtime|lockstep]
                   [--delays 0,20,50] [--losses 0,0.01,0.05] [--render] [--out DIR] [-- --set k=v ...]

Every LCM packet stays on this machine (ttl=0, a free port per run).
"""
import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def free_port():
    import socket
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("", 0))
        return s.getsockname()[1]


def counter(detail, key):
    for item in (detail or "").split():
        if item.startswith(key + "="):
            try:
                return int(item.split("=", 1)[1])
            except ValueError:
                return None
    return None


def run_cell(args, extra, out, network):
    url = f"udpm://239.255.76.67:{free_port()}?ttl=0&recv_buf_size=8388608"
    command = [os.path.join(ROOT, "build", "bin", "ems_launch"), args.experiment, "--out", out, "--quiet",
               "--set", f"trials={args.trials}", "--set", f"clock={args.clock}", "--set", "log.cameras=false",
               "--set", f"lcm_url={url}"]
    if not args.render:
        command += ["--set", "render.enabled=false"]
    if network is not None:
        command += ["--set", "processes.slow_policy.network=" + network]
    command += extra
    subprocess.run(["rm", "-rf", out], check=True)
    start = time.monotonic()
    launch = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    wall = time.monotonic() - start
    if launch.returncode != 0:
        raise RuntimeError(f"the launcher exited {launch.returncode} (see {out})")
    with open(os.path.join(out, "results.json")) as f:
        results = json.load(f)
    episodes = results["episodes"]
    stats = {}
    stats_path = os.path.join(out, "slow_policy_link.json")
    if os.path.exists(stats_path):
        with open(stats_path) as f:
            stats = json.load(f)
    lost = sum(c["lost"] for link in stats.values() for c in link.values())
    decisions_lost = stats.get("to_remote", {}).get("SWITCH_DECISION", {}).get("lost", 0) + \
        stats.get("from_remote", {}).get("ACTION_SLOW", {}).get("lost", 0)
    fuser = results.get("processes", {}).get("fuser", {}).get("detail", "")
    n = max(1, len(episodes))
    idle = sum(e.get("idle_ticks", 0) + round(e.get("wait_s", 0) / 0.05) for e in episodes) / n
    return {
        "episodes": len(episodes),
        "success": sum(e["success"] for e in episodes),
        "completion_s": sum(e["completion_s"] for e in episodes) / n,
        "idle_per_episode": idle,
        "lost": lost,
        "decisions_lost": decisions_lost,
        "rerequests": counter(fuser, "rerequests"),
        "late_chunks": counter(fuser, "late_chunks"),
        "holds": counter(fuser, "holds"),
        "faults": sum(1 for e in episodes if e["reason"] == "fault"),
        "wall_s": wall,
    }


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        extra = argv[argv.index("--") + 1:]
        argv = argv[:argv.index("--")]
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--experiment", default="experiments/expert/s2_only.yaml")
    parser.add_argument("--trials", type=int, default=1)
    parser.add_argument("--clock", default="realtime", choices=["realtime", "lockstep"])
    parser.add_argument("--delays", default="0,20,50")
    parser.add_argument("--losses", default="0,0.01,0.05")
    parser.add_argument("--render", action="store_true")
    parser.add_argument("--out", default="runs/network")
    args = parser.parse_args(argv)
    os.chdir(ROOT)
    cells = [("direct", None)]
    for delay in [float(d) for d in args.delays.split(",")]:
        for loss in [float(p) for p in args.losses.split(",")]:
            network = f"{{delay_ms: {delay:g}, jitter_ms: {delay / 5:g}, loss: {loss:g}, seed: 1}}"
            cells.append((f"{delay:g} ms, {100 * loss:g} % loss", network))
    print(f"{args.experiment}, {args.clock}, {args.trials} trial(s) per task, jitter = delay / 5, "
          f"{'rendering' if args.render else 'no rendering'}\n")
    print("| link | S.R. | completion (s) | idle ticks / episode | datagrams lost (decisions, chunks) "
          "| re-requests | late chunks | holds | faults | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    failed = False
    for k, (label, network) in enumerate(cells):
        try:
            r = run_cell(args, extra, os.path.join(args.out, f"cell{k}"), network)
        except RuntimeError as error:
            print(f"| {label} | {error} |")
            failed = True
            continue
        print(f"| {label} | {r['success']}/{r['episodes']} | {r['completion_s']:.2f} | {r['idle_per_episode']:.1f} | "
              f"{r['lost']} ({r['decisions_lost']}) | {r['rerequests']} | {r['late_chunks']} | {r['holds']} | "
              f"{r['faults']} | {r['wall_s']:.1f} |", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
