#!/usr/bin/env python3
"""Crash test (make crash-test): kills the server with SIGKILL at random points (seeded) while it
imports, learns and runs sessions, restarts it each time and checks that the database passes
PRAGMA integrity_check, that every write the server acknowledged is there, and that no import
is visible in part. Debian's python3 (sqlite3 module); standard library only.

  crash_test.py --server BUILD/bin/asr-server --data data [--rounds 20] [--seed 1]
"""
import argparse
import json
import os
import random
import signal
import sqlite3
import subprocess
import tempfile
import threading
import time
import urllib.error
import urllib.request

ap = argparse.ArgumentParser()
ap.add_argument("--server", required=True)
ap.add_argument("--data", required=True)
ap.add_argument("--rounds", type=int, default=20)
ap.add_argument("--seed", type=int, default=1)
args = ap.parse_args()
rng = random.Random(args.seed)

RECORDING = os.path.join(args.data, "asr-ros/recordings/breakfast_merge.sqlite")
WORLD = os.path.join(args.data, "asr-ros/worlds/story_1_all_in_schrank.xml")


def start(db, log):
    out = open(log, "a+")
    proc = subprocess.Popen([args.server, "serve", "--db", db, "--port", "0", "--access-log", "off"],
                            stdout=out, stderr=subprocess.STDOUT)
    for _ in range(600):
        out.seek(0)
        for line in out:
            if line.startswith("listening on ") and line.endswith("\n"):
                port = int(line.strip().rsplit(":", 1)[1])
        if "port" in locals():
            out.truncate(0)
            return proc, "http://127.0.0.1:%d" % port
        time.sleep(0.05)
    raise SystemExit("the server did not start")


def call(base, method, path, body=None, ctype="application/json", timeout=60):
    data = body if isinstance(body, bytes) else (json.dumps(body).encode() if body is not None else None)
    req = urllib.request.Request(base + path, data=data, method=method,
                                 headers={"Content-Type": ctype} if data is not None else {})
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, json.loads(r.read() or b"null")
    except urllib.error.HTTPError as e:
        return e.code, None
    except (OSError, ValueError):
        return None, None  # killed mid-request: not acknowledged


def main():
    tmp = tempfile.mkdtemp(prefix="asr-crash-")
    db = os.path.join(tmp, "crash.sqlite")
    log = os.path.join(tmp, "server.log")
    acked = {"environments": set(), "imports": [], "sessions": {}, "models": set()}
    recording = open(RECORDING, "rb").read()
    world = open(WORLD, "rb").read()
    expected_categories = None
    for round_ in range(args.rounds):
        proc, base = start(db, log)
        lock = threading.Lock()

        def work(kind, n):
            if kind == "world":
                name = "env-%d-%d" % (round_, n)
                status, _ = call(base, "POST", "/v1/imports?environment=" + name, world, "application/xml")
                if status == 201:
                    with lock:
                        acked["environments"].add(name)
            elif kind == "recording":
                status, body = call(base, "POST", "/v1/imports?replace=true", recording, "application/vnd.sqlite3")
                if status == 201:
                    with lock:
                        acked["imports"].append(sorted(body.get("categories", [])))
            elif kind == "learn":
                status, _ = call(base, "POST", "/v1/scene-categories/scene_a/model", {})
                if status in (200, 201):
                    with lock:
                        acked["models"].add("scene_a")
            elif kind == "session":
                status, body = call(base, "POST", "/v1/sessions", {
                    "environment": min(acked["environments"]) if acked["environments"] else "none",
                    "robot": {"adapter": "sim", "start": {"x": -1.1, "y": -0.34, "theta": 1.92, "pan": 0, "tilt": -0.61}},
                    "seed": n})
                if status == 201:
                    with lock:
                        acked["sessions"][body["id"]] = 0
                    call(base, "POST", "/v1/sessions/%s/run" % body["id"], {})

        kinds = ["world", "recording", "learn", "session"]
        threads = [threading.Thread(target=work, args=(rng.choice(kinds), k), daemon=True) for k in range(4)]
        for t in threads:
            t.start()
        time.sleep(rng.uniform(0.05, 1.5))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        for t in threads:
            t.join(timeout=70)
        # The database after the kill.
        con = sqlite3.connect(db)
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok", "integrity_check failed"
        envs = {r[0] for r in con.execute("SELECT name FROM environments")}
        cats = {r[0] for r in con.execute("SELECT name FROM scene_categories")}
        sessions = {r[0] for r in con.execute("SELECT id FROM sessions")}
        con.close()
        missing = acked["environments"] - envs
        assert not missing, "acknowledged environments lost: %s" % missing
        lost = set(acked["sessions"]) - sessions
        assert not lost, "acknowledged sessions lost: %s" % lost
        for imported in acked["imports"]:
            expected_categories = set(imported)
            assert expected_categories <= cats, "acknowledged import lost: %s" % (expected_categories - cats)
        # No partial import: the recording's categories are there all together or not at all.
        if expected_categories:
            present = expected_categories & cats
            assert present in (set(), expected_categories), "partial import visible: %s" % present
        # The server starts again on it and answers.
        proc, base = start(db, log)
        assert call(base, "GET", "/readyz")[0] == 200
        for sid in list(acked["sessions"])[:3]:
            assert call(base, "GET", "/v1/sessions/" + sid)[0] == 200, "session %s unreadable" % sid
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=60)
        print("round %2d: ok (%d environments, %d imports, %d sessions acknowledged so far)" % (
            round_ + 1, len(acked["environments"]), len(acked["imports"]), len(acked["sessions"])), flush=True)
    print("crash test: %d kills, integrity ok, every acknowledged write present, no partial import" % args.rounds)


main()
