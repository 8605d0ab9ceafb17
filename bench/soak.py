#!/usr/bin/env python3
"""Soak (issue 17): one long lockstep run of expert episodes without camera frames in the log.

Launches EXPERIMENT (default experiments/expert/fixed_switching.yaml) with
--set trials=T (10 tasks x T episodes; default T = 100, 1000 episodes) as one process
set and samples every rig process's resident set (VmRSS from /proc, the processes found
by the run's own LCM port on their command lines) when the runner's progress file first
shows >= 10, >= 500 and the last-but-one episode finished. Prints, per process, the RSS
at each point and the growth from 500 to the end (warm-up excluded), then the run's
episodes per second (wall, start-up included), faults and respawns.

  bench/soak.py [--experiment E] [--trials T] [--order trials|tasks] [--out DIR]

Every LCM packet stays on this machine (ttl=0, the launcher's own free port).
"""
import argparse
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NAMES = {"ems_sim": "sim", "ems_renderer": "renderer", "ems_state_estimator": "state_estimator",
         "ems_fuser": "fuser", "ems_switcher": "switcher", "ems_arm_driver": "arm_driver", "ems_runner": "runner",
         "lcm-logger": "lcm-logger"}


def processes(port):
    """{name: pid} of the rig processes whose command line carries the run's LCM port."""
    found = {}
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                argv = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
        except OSError:
            continue
        if not argv or not any(f":{port}" in a for a in argv):
            continue
        base = os.path.basename(argv[0])
        if base == "ems_policy":
            name = argv[argv.index("--name") + 1] if "--name" in argv else "policy"
        elif base in NAMES:
            name = NAMES[base]
        else:
            continue
        found[name] = int(pid)
    return found


def rss_kb(pid):
    """(VmRSS, RssAnon) in KB: the whole resident set, and its anonymous part (heap and
    stacks; the rest is file-backed pages of the binary and its libraries)."""
    values = {}
    try:
        with open(f"/proc/{pid}/status") as f:
            for line in f:
                key = line.split(":")[0]
                if key in ("VmRSS", "RssAnon"):
                    values[key] = int(line.split()[1])
    except OSError:
        pass
    return (values["VmRSS"], values["RssAnon"]) if len(values) == 2 else None


def finished(progress_path):
    """(finished episodes, planned episodes) from runner_progress.jsonl: a plan line, then a
    line per finished episode (a last line without its newline is still being written)."""
    try:
        with open(progress_path) as f:
            lines = f.read().split("\n")[:-1]
        return len(lines) - 1, len(json.loads(lines[0])["plan"])
    except (OSError, ValueError, KeyError, IndexError):
        return 0, 0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--experiment", default="experiments/expert/fixed_switching.yaml")
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--out", default="runs/soak")
    parser.add_argument("--order", default="trials", choices=["trials", "tasks"],
                        help="trials (default): trial k of every task, then k + 1, so every scene is loaded in "
                             "the first 10 episodes and the warm-up is over by the first sample; tasks: all "
                             "trials of a task, then the next")
    args = parser.parse_args()
    os.chdir(ROOT)
    bin_dir = os.path.join(ROOT, "build", "bin")
    probe = subprocess.run([sys.executable, "-c", "import socket; s=socket.socket(socket.AF_INET, socket.SOCK_DGRAM); "
                            "s.bind(('', 0)); print(s.getsockname()[1])"], capture_output=True, text=True, check=True)
    port = int(probe.stdout)
    url = f"udpm://239.255.76.67:{port}?ttl=0&recv_buf_size=8388608"
    subprocess.run(["rm", "-rf", args.out], check=True)
    command = [os.path.join(bin_dir, "ems_launch"), args.experiment, "--out", args.out, "--quiet",
               "--set", f"trials={args.trials}", "--set", "log.cameras=false", "--set", f"lcm_url={url}", "--set", f"order={args.order}"]
    start = time.monotonic()
    launch = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    progress_path = os.path.join(args.out, "runner_progress.jsonl")
    marks, samples = [10, 500, None], {}
    while launch.poll() is None:
        done, planned = finished(progress_path)
        if planned:
            marks[2] = planned - 1
            for mark in marks:
                if mark not in samples and done >= mark:
                    samples[mark] = ({name: rss_kb(pid) for name, pid in processes(port).items()}, done)
        time.sleep(0.2)
    wall = time.monotonic() - start
    if launch.returncode != 0:
        print(f"soak: the launcher exited {launch.returncode} (see {args.out})", file=sys.stderr)
        return 1
    with open(os.path.join(args.out, "results.json")) as f:
        episodes = json.load(f)["episodes"]
    with open(os.path.join(args.out, "events.txt")) as f:
        respawns = f.read().count("respawned")
    faults = sum(1 for e in episodes if e["reason"] == "fault")
    points = [m for m in marks if m in samples]
    names = sorted(set().union(*(samples[m][0] for m in points)))
    print("| process | " + " | ".join(f"RSS at episode {samples[m][1]} (MB)" for m in points) +
          " | growth 500 -> end | anonymous (heap) at 500 -> end (MB) |")
    print("|---|" + "---|" * (len(points) + 2))
    for name in names:
        values = [samples[m][0].get(name) for m in points]
        cells = [f"{v[0] / 1024:.1f}" if v else "-" for v in values]
        growth = anon = "-"
        if len(points) == 3 and values[1] and values[2]:
            growth = f"{100.0 * (values[2][0] - values[1][0]) / values[1][0]:+.1f} %"
            anon = f"{values[1][1] / 1024:.2f} -> {values[2][1] / 1024:.2f}"
        print(f"| {name} | " + " | ".join(cells) + f" | {growth} | {anon} |")
    print(f"\n{len(episodes)} episodes in {wall:.1f} s wall ({len(episodes) / wall:.2f} episodes/s, start-up included); "
          f"{faults} faults; {respawns} respawns; success {sum(e['success'] for e in episodes)}/{len(episodes)}")
    return 0 if faults == 0 and respawns == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
