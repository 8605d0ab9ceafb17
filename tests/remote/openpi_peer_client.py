#!/usr/bin/python3
"""An openpi-protocol client checking `ems serve` (tests/remote/openpi_peer.py's codec,
independent of the rig's C++ code). Starts `ems_serve MODEL --port 0` and
`ems_serve expert --port 0` itself on 127.0.0.1, checks them, stops them.
Exit code 0 when every check passed.

Usage: openpi_peer_client.py --ems-serve PATH --model MODEL_DIR
"""
import argparse
import asyncio
import http.client
import json
import math
import os
import re
import subprocess
import sys

import websockets

import openpi_peer

FAILURES = []


def check(condition, what):
    print(("ok   " if condition else "FAIL ") + what, flush=True)
    if not condition:
        FAILURES.append(what)


def start_server(binary, source):
    process = subprocess.Popen([binary, source, "--port", "0"], stdout=subprocess.PIPE, text=True)
    line = process.stdout.readline()
    match = re.search(r"listening on 127\.0\.0\.1:(\d+)", line)
    if not match:
        process.kill()
        raise SystemExit("ems serve did not report its port: %r" % line)
    return process, int(match.group(1))


def observation(state_dtype="<f8", drop=None):
    pixels = [(i * 31 + 7) % 251 for i in range(128 * 128 * 3)]
    obs = {
        "observation/image": openpi_peer.Array("|u1", [128, 128, 3], pixels),
        "observation/wrist_image": openpi_peer.Array("|u1", [128, 128, 3], pixels[::-1]),
        # eef position (m), axis-angle (rad), gripper qpos (left, -right), as openpi's LIBERO client.
        "observation/state": openpi_peer.Array(state_dtype, [8], [-0.2, 0.0, 1.0, 3.1, 0.05, 0.0, 0.039, -0.039]),
        "prompt": "put the red cube on the plate",
    }
    if drop:
        del obs[drop]
    return obs


async def expect_error_frame(websocket, message, expected, what):
    await websocket.send(message)
    text = await websocket.recv()
    check(isinstance(text, str) and expected in text, "%s: a text frame with %r (got %r)" % (what, expected, text))
    try:
        await websocket.recv()
        check(False, what + ": then a close")
    except websockets.ConnectionClosed as closed:
        check(closed.code == 1011, "%s: then close code 1011 (got %s)" % (what, closed.code))


async def check_model_server(port, manifest):
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    connection.request("GET", "/healthz")
    response = connection.getresponse()
    check(response.status == 200 and response.read() == b"OK\n", "GET /healthz answers 200 OK")

    uri = "ws://127.0.0.1:%d" % port
    async with websockets.connect(uri, compression=None, max_size=None) as websocket:
        metadata = openpi_peer.unpack(await websocket.recv())
        check(metadata.get("kind") == manifest["kind"] and metadata.get("chunk") == manifest["chunk"],
              "metadata is the manifest (kind %s, chunk %s)" % (metadata.get("kind"), metadata.get("chunk")))
        layout = metadata.get("ems/serve", {}).get("observation", {})
        check(layout.get("state_layout") == ["ee_pos", "ee_axis_angle", "fingers_signed"],
              "metadata names the state layout")
        replies = []
        for call in range(3):
            await websocket.send(openpi_peer.pack(observation()))
            replies.append(openpi_peer.unpack(await websocket.recv()))
        actions = replies[0]["actions"]
        check(actions.dtype == "<f4" and actions.shape == [manifest["chunk"], 7],
              "actions are float32 [%d, 7] (got %s %s)" % (manifest["chunk"], actions.dtype, actions.shape))
        check(all(math.isfinite(v) and -1.0 <= v <= 1.0 for v in actions.values), "actions are finite, in [-1, 1]")
        check(all(reply["actions"] == actions for reply in replies), "the same observation gives the same actions")
        timing = [reply["server_timing"] for reply in replies]
        check("infer_ms" in timing[0] and "prev_total_ms" not in timing[0], "first call: infer_ms, no prev_total_ms")
        # The previous call's whole handling includes that call's inference (not this one's:
        # two calls' times compared would be a race).
        check(all("prev_total_ms" in t and t["prev_total_ms"] >= before["infer_ms"]
                  for before, t in zip(timing, timing[1:])),
              "later calls: prev_total_ms (the previous call's whole handling)")
        await websocket.send(openpi_peer.pack(observation(state_dtype="<f4")))
        check(openpi_peer.unpack(await websocket.recv())["actions"].shape == [manifest["chunk"], 7],
              "a float32 state is accepted")

    async with websockets.connect(uri, compression=None, max_size=None) as websocket:
        await websocket.recv()
        await expect_error_frame(websocket, openpi_peer.pack(observation(drop="observation/state")),
                                 "has no 'observation/state'", "missing state")
    async with websockets.connect(uri, compression=None, max_size=None) as websocket:
        await websocket.recv()
        await expect_error_frame(websocket, b"\xc1 not msgpack", "is not valid msgpack", "garbage request")
    async with websockets.connect(uri, compression=None, max_size=None) as websocket:
        await websocket.recv()
        wrong = observation()
        wrong["observation/state"] = openpi_peer.Array("<f8", [3], [0.0, 0.0, 1.0])
        await expect_error_frame(websocket, openpi_peer.pack(wrong), "must be a vector of 8 values", "short state")
    async with websockets.connect(uri, compression=None, max_size=None) as websocket:
        await websocket.recv()
        await websocket.send(openpi_peer.pack(observation()))
        check(openpi_peer.unpack(await websocket.recv())["actions"] == actions, "the server serves on after errors")


async def check_expert_server(port):
    async with websockets.connect("ws://127.0.0.1:%d" % port, compression=None, max_size=None) as websocket:
        metadata = openpi_peer.unpack(await websocket.recv())
        check(metadata.get("kind") == "expert", "expert metadata")
        await expect_error_frame(websocket, openpi_peer.pack(observation()), "needs the rig's privileged sim state",
                                 "expert without the rig's sim state")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--ems-serve", required=True)
    parser.add_argument("--model", required=True)
    args = parser.parse_args()
    with open(os.path.join(args.model, "manifest.json")) as file:
        manifest = json.load(file)
    for source, check_server in ((args.model, lambda port: check_model_server(port, manifest)),
                                 ("expert", check_expert_server)):
        process, port = start_server(args.ems_serve, source)
        try:
            asyncio.run(check_server(port))
        finally:
            process.terminate()
            process.wait(timeout=10)
    if FAILURES:
        print("%d check(s) failed" % len(FAILURES))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
