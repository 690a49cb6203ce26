#!/usr/bin/env python3
"""Load on loopback with wrk (make bench): recognize, predict, next-best-view and session creation
at 16, 64 and 200 connections, a few seconds each, while a second client measures /livez. Prints
one table: requests/s, p50/p99 latency, errors (non-2xx and socket errors), /livez p99. Asserts
nothing. Needs wrk (Debian package `wrk`, installed by scripts/install-deps.sh).

  bench_load.py --server BUILD/bin/asr-server --manifest data/demo-data.txt [--seconds 5]
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import serve  # noqa: E402
import http.client
import json
import os
import re
import subprocess
import tempfile
import threading
import time

ap = argparse.ArgumentParser()
ap.add_argument("--server", required=True)
ap.add_argument("--manifest", required=True)
ap.add_argument("--seconds", type=int, default=5)
ap.add_argument("--connections", default="16,64,200")
args = ap.parse_args()

START = {"x": -1.1, "y": -0.34, "theta": 1.92, "pan": 0, "tilt": -0.61}


def start_server(tmp):
    return serve.start_server(args.server, args.manifest, tmp, ("--max-queued", "100000", "--max-sessions", "10000000"))


def get_json(port, path):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    c.request("GET", path)
    data = json.loads(c.getresponse().read())
    c.close()
    return data


def bodies(port):
    """Request bodies from the bundled cupboard world (real placements)."""
    env = get_json(port, "/v1/environments/story_1_all_in_schrank?cells=false")
    objects = [{"type": o["type"], "id": o["id"], "pose": o["pose"]} for o in env["objects"]]
    cats = ["Gedeck_Schrank_2"]
    pred = [{"type": o["type"], "pose": o["pose"]} for o in objects[3:]]
    return {
        "recognize": {"objects": objects[:4], "categories": cats},
        "predict": {"objects": objects[:3], "categories": cats, "sample_size": 10, "seed": 1},
        "next-best-view": {"predictions": pred, "robot": {k: START[k] for k in ("x", "y", "theta", "pan", "tilt")},
                           "environment": "story_1_all_in_schrank"},
        "sessions": {"environment": "story_1_all_in_schrank", "categories": cats,
                     "robot": {"adapter": "sim", "start": START}, "seed": 1},
    }


PATHS = {"recognize": "/v1/recognize", "predict": "/v1/predict", "next-best-view": "/v1/next-best-view",
         "sessions": "/v1/sessions"}

LUA = """
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
wrk.body = io.open("%s"):read("*a")
done = function(summary, latency, requests)
  io.write(string.format("RESULT %%d %%d %%d %%d %%f %%f\\n", summary.requests,
    summary.errors.status, summary.errors.connect + summary.errors.read + summary.errors.write,
    summary.errors.timeout, latency:percentile(50) / 1000, latency:percentile(99) / 1000))
end
"""


def livez_probe(port, stop, out):
    while not stop.is_set():
        t0 = time.perf_counter()
        try:
            c = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
            c.request("GET", "/livez")
            c.getresponse().read()
            c.close()
            out.append((time.perf_counter() - t0) * 1e3)
        except OSError:
            out.append(float("inf"))
        time.sleep(0.02)


def run(port, tmp, name, body, conns):
    path = os.path.join(tmp, name + ".json")
    with open(path, "w") as f:
        json.dump(body, f)
    script = os.path.join(tmp, name + ".lua")
    with open(script, "w") as f:
        f.write(LUA % path)
    stop, lat = threading.Event(), []
    probe = threading.Thread(target=livez_probe, args=(port, stop, lat), daemon=True)
    probe.start()
    out = subprocess.run(["wrk", "-t", "2", "-c", str(conns), "-d", "%ds" % args.seconds, "--timeout", "30s",
                          "-s", script, "http://127.0.0.1:%d%s" % (port, PATHS[name])],
                         capture_output=True, text=True).stdout
    stop.set()
    probe.join()
    m = re.search(r"RESULT (\d+) (\d+) (\d+) (\d+) ([\d.]+) ([\d.]+)", out)
    n, status_err, sock_err, timeouts, p50, p99 = m.groups()
    lat.sort()
    live99 = lat[min(len(lat) - 1, int(0.99 * len(lat)))] if lat else float("nan")
    print("| %-15s | %5d | %8.1f | %8.1f | %9.1f | %6s | %6s | %9.1f |" % (
        name, conns, int(n) / args.seconds, float(p50), float(p99), status_err,
        int(sock_err) + int(timeouts), live99))


def main():
    tmp = tempfile.mkdtemp(prefix="asr-bench-load-")
    proc, port = start_server(tmp)
    try:
        b = bodies(port)
        print("\n## Load on loopback (wrk, %d s per row, 2 wrk threads; the server's defaults)\n" % args.seconds)
        print("| route | conns | req/s | p50 ms | p99 ms | non-2xx | socket errors | /livez p99 ms |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|")
        for name in ("recognize", "predict", "next-best-view", "sessions"):
            for conns in [int(c) for c in args.connections.split(",")]:
                run(port, tmp, name, b[name], conns)
    finally:
        proc.terminate()
        proc.wait(timeout=60)


main()
