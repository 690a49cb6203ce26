#!/usr/bin/env python3
"""Held-open event streams against health checks (make bench): /livez latency with no stream
open (the baseline, same run) and with 200 server-sent event streams held open while a simulated
session runs and every stream follows it. Prints a table; asserts nothing.

  bench_streams.py --server BUILD/bin/asr-server --manifest data/demo-data.txt [--streams 200]
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import serve  # noqa: E402
import http.client
import json
import os
import socket
import subprocess
import tempfile
import threading
import time

ap = argparse.ArgumentParser()
ap.add_argument("--server", required=True)
ap.add_argument("--manifest", required=True)
ap.add_argument("--streams", type=int, default=200)
ap.add_argument("--samples", type=int, default=400)
args = ap.parse_args()

SESSION = {"environment": "story_1_all_in_schrank", "categories": ["Gedeck_Schrank_2", "Spuelkorb_3"],
           "robot": {"adapter": "sim", "start": {"x": -1.1, "y": -0.34, "theta": 1.92, "pan": 0, "tilt": -0.61}},
           "required_scenes": [{"categories": ["Gedeck_Schrank_2"], "min_confidence": 0.85}], "seed": 1}


def start_server(tmp):
    return serve.start_server(args.server, args.manifest, tmp, ("--workers", "2"))


def call(port, method, path, body=None):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    c.request(method, path, body=json.dumps(body) if body is not None else None,
              headers={"Content-Type": "application/json"} if body is not None else {})
    r = c.getresponse()
    data = r.read()
    c.close()
    return r.status, data


def livez_latencies(port, n):
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        status, _ = call(port, "GET", "/livez")
        out.append((time.perf_counter() - t0) * 1e3)
        assert status == 200
    return sorted(out)


def follow(port, sid, done):
    s = socket.create_connection(("127.0.0.1", port))
    s.sendall(("GET /v1/sessions/%s/events HTTP/1.1\r\nHost: x\r\nAccept: text/event-stream\r\n\r\n" % sid).encode())
    seen = b""
    s.settimeout(120)
    while b"event: end" not in seen:
        chunk = s.recv(65536)
        if not chunk:
            break
        seen = seen[-64:] + chunk
    done.append(b"event: end" in seen)
    s.close()


def row(label, lat):
    pct = lambda p: lat[min(len(lat) - 1, int(p * len(lat)))]
    print("| %-44s | %6d | %7.2f | %7.2f | %7.2f |" % (label, len(lat), pct(0.5), pct(0.99), lat[-1]))


def main():
    tmp = tempfile.mkdtemp(prefix="asr-bench-streams-")
    proc, port = start_server(tmp)
    try:
        baseline = livez_latencies(port, args.samples)
        status, body = call(port, "POST", "/v1/sessions", SESSION)
        sid = json.loads(body)["id"]
        done = []
        threads = [threading.Thread(target=follow, args=(port, sid, done), daemon=True) for _ in range(args.streams)]
        for t in threads:
            t.start()
        time.sleep(1.0)
        call(port, "POST", "/v1/sessions/%s/run" % sid, {})
        loaded = livez_latencies(port, args.samples)
        for t in threads:
            t.join(timeout=180)
        print("\n## /livez with held-open event streams (2 workers, a sim session running)\n")
        print("| condition | samples | p50 ms | p99 ms | max ms |")
        print("|---|---:|---:|---:|---:|")
        row("no stream open (baseline)", baseline)
        row("%d streams following a running session" % args.streams, loaded)
        print("\n%d of %d streams received the session's `end` event" % (sum(done), args.streams))
    finally:
        proc.terminate()
        proc.wait(timeout=30)


main()
