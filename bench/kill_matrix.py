#!/usr/bin/env python3
"""Kill matrix (issue 17): kill -9 of each rig process in the middle of an episode.

For every process of the set (the ten: sim, renderer, state_estimator, fuser, switcher,
slow_policy, fast_policy, arm_driver, runner and the lcm-logger) one run of
EXPERIMENT (default experiments/ems.yaml, realtime, 2 trials of one task, no camera
frames in the log) is launched; once episode 1 has run for --after-s seconds its pid
(from PROCESS_STATUS in the run's log; the logger's from /proc) gets SIGKILL. The table
says whether the run completed with results.json, how many episodes it holds, whether
`ems analyze --strict` agrees with it, how many SIM_STATE ticks of the episodes are
missing from the log (from every part of it, and the mirror logger's, log.mirror, on
by default), and the time from the kill to the respawned process's first
heartbeat (for the logger: to the first event of log.part1.lcm).

Under --set lcm_buses=split SIM_STATE is in log.SIM_STATE.lcm, and --only takes the bus
loggers too (lcm-logger-SIM_STATE, lcm-logger-ARM_JOINTS, lcm-logger-JOINT_COMMAND; the
heartbeat is then log.<CHANNEL>.part1.lcm's first event), and the mirrors
(lcm-logger-mirror[-<CHANNEL>], mirror/log[.<CHANNEL>].lcm).

  bench/kill_matrix.py [--experiment E] [--out DIR] [--only a,b] [--after-s S] [--set K=V ...]

The policies run with a hot standby in the realtime clock (restart.standby: auto), so
their respawn is a promotion; --set restart.standby=false measures the cold start.

Every LCM packet stays on this machine (ttl=0, the launcher's default URL).
"""
import argparse
import json
import os
import signal
import struct
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PROCESSES = ["sim", "renderer", "state_estimator", "fuser", "switcher", "slow_policy", "fast_policy",
             "arm_driver", "runner", "lcm-logger"]
SYNC = 0xEDA1DA01


def events(path):
    """(timestamp_us, channel, payload) of every well-formed event of an lcm-logger file."""
    if not os.path.exists(path):
        return
    with open(path, "rb") as f:
        data = f.read()
    i = 0
    while i + 28 <= len(data):
        sync, _, stamp, channel_len, data_len = struct.unpack(">IqqII", data[i:i + 28])
        if sync != SYNC or i + 28 + channel_len + data_len > len(data):
            i += 1
            continue
        channel = data[i + 28:i + 28 + channel_len].decode(errors="replace")
        yield stamp, channel, data[i + 28 + channel_len:i + 28 + channel_len + data_len]
        i += 28 + channel_len + data_len


def log_files(run):
    """The run's log files, with the mirror logger's (log.mirror: true) after them."""
    files = [os.path.join(run, f) for f in sorted(os.listdir(run)) if f.startswith("log.") and f.endswith(".lcm")]
    mirror = os.path.join(run, "mirror")
    if os.path.isdir(mirror):
        files += [os.path.join(mirror, f) for f in sorted(os.listdir(mirror)) if f.endswith(".lcm")]
    return files


def status(payload):
    """(name, pid) of a process_status_t."""
    o = 8 + 8  # fingerprint, utime
    (n,) = struct.unpack(">i", payload[o:o + 4])
    name = payload[o + 4:o + 4 + n - 1].decode()
    (pid,) = struct.unpack(">i", payload[o + 4 + n:o + 8 + n])
    return name, pid


def sim_state_tick(payload):
    """(episode_id, tick) of a sim_state_t."""
    _, episode, tick = struct.unpack(">qqi", payload[8:28])
    return episode, tick


def logger_file(run, name):
    """The file an lcm-logger of the run writes: log.lcm, or log.<CHANNEL>.lcm of a bus's;
    a mirror's (lcm-logger-mirror[-<CHANNEL>]) the same name under mirror/."""
    rest = name[len("lcm-logger"):]
    folder = run
    if rest.startswith("-mirror"):
        folder, rest = os.path.join(run, "mirror"), rest[len("-mirror"):]
    channel = rest[1:] if rest.startswith("-") else ""
    return os.path.join(folder, f"log.{channel}.lcm" if channel else "log.lcm")


def sim_state_log(run):
    """The file SIM_STATE is logged in: its own bus's under lcm_buses: split, else log.lcm."""
    own = os.path.join(run, "log.SIM_STATE.lcm")
    return own if os.path.exists(own) else os.path.join(run, "log.lcm")


def pid_of(run, name):
    if name.startswith("lcm-logger"):
        target = logger_file(run, name)
        for pid in os.listdir("/proc"):
            if not pid.isdigit():
                continue
            try:
                cmd = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")
            except OSError:
                continue
            if cmd and cmd[0].endswith(b"lcm-logger") and any(arg.endswith(target.encode()) for arg in cmd):
                return int(pid)
        return -1
    pid = -1
    for _, channel, payload in events(os.path.join(run, "log.lcm")):
        if channel == "PROCESS_STATUS":
            n, p = status(payload)
            if n == name:
                pid = p
    return pid


def episode_running_since(run):
    """Wall seconds (log clock) of episode 1's first SIM_STATE, or None."""
    for stamp, channel, payload in events(sim_state_log(run)):
        if channel == "SIM_STATE" and sim_state_tick(payload)[0] == 1:
            return stamp * 1e-6
    return None


def measure(run, name, killed_pid, kill_s):
    all_events = [e for f in log_files(run) for e in events(f)]
    heartbeat = None
    if name.startswith("lcm-logger"):
        part = [e for e in events(logger_file(run, name)[:-len(".lcm")] + ".part1.lcm")]
        heartbeat = min((s for s, _, _ in part), default=None)
    else:
        for stamp, channel, payload in all_events:
            if channel == "PROCESS_STATUS":
                n, p = status(payload)
                if n == name and p != killed_pid and stamp * 1e-6 > kill_s:
                    heartbeat = stamp if heartbeat is None else min(heartbeat, stamp)
    ticks = {}
    for _, channel, payload in all_events:
        if channel == "SIM_STATE":
            episode, tick = sim_state_tick(payload)
            ticks.setdefault(episode, set()).add(tick)
    missing = sum(max(t) + 1 - len(t) for t in ticks.values())
    return (heartbeat * 1e-6 - kill_s) if heartbeat else None, missing


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--experiment", default="experiments/ems.yaml")
    parser.add_argument("--out", default="data/kill_matrix")
    parser.add_argument("--only", default="")
    parser.add_argument("--after-s", type=float, default=1.5)
    parser.add_argument("--set", action="append", default=[], help="an override passed to every launch")
    args = parser.parse_args()
    os.chdir(ROOT)
    names = args.only.split(",") if args.only else PROCESSES
    os.makedirs(args.out, exist_ok=True)
    rows = []
    for name in names:
        run = os.path.abspath(os.path.join(args.out, "kill_" + name))
        subprocess.run(["rm", "-rf", run])
        launch = subprocess.Popen(
            ["./ems", "launch", args.experiment, "--set", "trials=2", "--set", "tasks=[red_cube_on_plate]",
             "--set", "clock=realtime", "--set", "log.cameras=false", "--out", run]
            + [arg for override in args.set for arg in ("--set", override)],
            stdout=open(run + ".launch.txt", "w"), stderr=subprocess.STDOUT)
        killed, kill_s = -1, None
        deadline = time.time() + 120
        while time.time() < deadline and launch.poll() is None:
            time.sleep(0.1)
            since = episode_running_since(run) if os.path.isdir(run) else None
            if since is None or time.time() - since < args.after_s:
                continue
            killed = pid_of(run, name)
            if killed > 0:
                kill_s = time.time()
                os.kill(killed, signal.SIGKILL)
                break
        code = launch.wait(timeout=300)
        results = os.path.join(run, "results.json")
        episodes = len(json.load(open(results))["episodes"]) if os.path.exists(results) else 0
        strict = subprocess.run(["./build/bin/ems_analyze", run, "--strict", "--out", run + "/report"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode == 0
        heartbeat_s, missing = measure(run, name, killed, kill_s) if kill_s else (None, None)
        rows.append((name, killed, code, episodes, strict, missing, heartbeat_s))
        print(f"{name}: killed pid {killed}, launch exit {code}, {episodes} episodes", file=sys.stderr)
    print("| process | killed pid | launch exit | episodes in results.json | analyze --strict | "
          "SIM_STATE ticks missing | kill -> first heartbeat (s) |")
    print("|---|---|---|---|---|---|---|")
    for name, killed, code, episodes, strict, missing, heartbeat_s in rows:
        hb = f"{heartbeat_s:.3f}" if heartbeat_s is not None else "-"
        print(f"| {name} | {killed} | {code} | {episodes} | {'pass' if strict else 'FAIL'} | "
              f"{missing if missing is not None else '-'} | {hb} |")


if __name__ == "__main__":
    main()
