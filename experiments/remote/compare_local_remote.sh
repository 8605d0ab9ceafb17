#!/usr/bin/env bash
# System 2 only, in-process against served (ems serve + kind websocket), on the same
# seeds, lockstep: compares every episode's outcome and every ARM_COMMAND bit for bit
# (docs/remote_policies.md). Run it inside a private network namespace, as ./ems test
# runs the rig tests:
#   unshare -rn bash -c 'ip link set lo up; ip link set lo multicast on;
#     ip route add 224.0.0.0/4 dev lo; experiments/remote/compare_local_remote.sh [TRIALS [OUT]]'
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
TRIALS=${1:-5} OUT=${2:-/tmp/ems_remote_compare} PORT=${PORT:-8000}
rm -rf "$OUT/local" "$OUT/remote"
mkdir -p "$OUT"
common=(--set trials="$TRIALS" --set seed_base=100000 --set log.cameras=false)
./ems launch experiments/s2_only.yaml "${common[@]}" --out "$OUT/local" > "$OUT/local.out" 2>&1
./ems serve models/s2 --port "$PORT" > "$OUT/serve.out" 2>&1 &
serve=$!
trap 'kill $serve 2>/dev/null || true' EXIT
for _ in $(seq 100); do grep -q "listening" "$OUT/serve.out" && break; sleep 0.1; done
./ems launch experiments/remote/s2_remote.yaml "${common[@]}" --set switcher.kind=always-slow --set system=S2-remote \
  --set slow_policy.websocket.url="ws://127.0.0.1:$PORT" --out "$OUT/remote" > "$OUT/remote.out" 2>&1
python3 - "$OUT" <<'PY'
import glob, json, struct, sys
out = sys.argv[1]
a = json.load(open(f"{out}/local/results.json"))["episodes"]
b = json.load(open(f"{out}/remote/results.json"))["episodes"]
keys = ["task", "seed", "success", "steps", "n_slow_actions", "slow_calls"]
same = sum(all(x[k] == y[k] for k in keys) for x, y in zip(a, b))
print(f"episodes: local {len(a)}, remote {len(b)}; identical ({', '.join(keys)}): {same}")
print(f"S.R.: local {sum(e['success'] for e in a) / len(a):.3f}, remote {sum(e['success'] for e in b) / len(b):.3f}")
def commands(run):  # (episode, tick) -> the action's bytes, from the stock lcm-logger files
    found = {}
    for path in sorted(glob.glob(f"{run}/log*.lcm")):
        data, o = open(path, "rb").read(), 0
        while o + 28 <= len(data):
            _, _, _, channel_len, data_len = struct.unpack_from(">IqqII", data, o)
            start = o + 28
            channel, payload = data[start:start + channel_len].decode(), data[start + channel_len:start + channel_len + data_len]
            o = start + channel_len + data_len
            if channel == "ARM_COMMAND":
                episode, tick = struct.unpack_from(">qi", payload, 16)
                found[(episode, tick)] = payload[41:]  # after utime, episode, tick, decision, source, dim
    return found
ca, cb = commands(f"{out}/local"), commands(f"{out}/remote")
print(f"ARM_COMMANDs: local {len(ca)}, remote {len(cb)}; bit-identical: {sum(cb.get(k) == v for k, v in ca.items())}")
PY
