#!/usr/bin/python3
"""A policy server speaking openpi's websocket protocol, for the rig's tests.

Usage: openpi_peer_server.py [--port P] [--chunk N]
Binds 127.0.0.1 only (port 0: a free one) and prints "listening on 127.0.0.1:PORT".
On connect it sends its metadata; each request's reply is the observation map as
received (every array unpacked and packed again here, so the client can check them
byte for byte) plus `actions` (float32 [N, 7], ACTION_TABLE) and `server_timing`.
The prompt selects a failure instead:
  "error"        a text frame (a traceback) and a close with code 1011, as openpi
  "sleep:S"      waits S seconds before answering (a client timeout)
  "garbage"      a binary frame that is not msgpack
  "bad_shape"    actions of shape [N, 3]
  "nan"          a NaN among the actions
  "close"        closes (code 1000) without an answer
GET /healthz answers 200 "OK".
"""
import argparse
import asyncio
import http
import sys
import time
import traceback

import websockets

import openpi_peer


def action_table(rows, columns=7):
    """Values exactly representable in float32, distinct per entry: (k % 17) / 16 - 0.5."""
    return [((k % 17) / 16.0) - 0.5 for k in range(rows * columns)]


async def health(path, request_headers):
    if path == "/healthz":
        return http.HTTPStatus.OK, [], b"OK\n"
    return None


def make_handler(chunk):
    async def handler(websocket, path=None):
        await websocket.send(openpi_peer.pack({"server": "openpi_peer", "chunk": chunk, "action_dim": 7}))
        previous_total_ms = None
        async for message in websocket:
            start = time.monotonic()
            try:
                observation = openpi_peer.unpack(message)
                prompt = observation.get("prompt", "")
                if prompt == "error":
                    raise RuntimeError("the test server was asked to fail")
                if prompt.startswith("sleep:"):
                    await asyncio.sleep(float(prompt.split(":", 1)[1]))
                if prompt == "garbage":
                    await websocket.send(b"\xc1\xc1 not msgpack")
                    continue
                if prompt == "close":
                    await websocket.close(code=1000)
                    return
                columns = 3 if prompt == "bad_shape" else 7
                values = action_table(chunk, columns)
                if prompt == "nan":
                    values[9] = float("nan")
                reply = dict(observation)
                reply["actions"] = openpi_peer.Array("<f4", [chunk, columns], values)
                timing = {"infer_ms": 1.5}
                if previous_total_ms is not None:
                    timing["prev_total_ms"] = previous_total_ms
                reply["server_timing"] = timing
                await websocket.send(openpi_peer.pack(reply))
            except websockets.ConnectionClosed:
                return
            except Exception:
                await websocket.send(traceback.format_exc())
                await websocket.close(code=1011, reason="Internal server error")
                return
            previous_total_ms = (time.monotonic() - start) * 1000.0

    return handler


async def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--port", type=int, default=0)
    parser.add_argument("--chunk", type=int, default=6)
    args = parser.parse_args()
    server = await websockets.serve(make_handler(args.chunk), "127.0.0.1", args.port, compression=None,
                                    max_size=None, process_request=health)
    port = server.sockets[0].getsockname()[1]
    print("listening on 127.0.0.1:%d" % port, flush=True)
    await server.wait_closed()


if __name__ == "__main__":
    try:
        asyncio.run(main())
    except KeyboardInterrupt:
        sys.exit(0)
