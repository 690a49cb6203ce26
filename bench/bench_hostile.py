#!/usr/bin/env python3
"""What hostile clients cost the server (make bench; docs/SECURITY.md): each row runs a probe of
issue 22 against a server seeded with the demo data and prints what it did to health checks,
memory and CPU, beside the same server without the probe (the baseline, same run). With
--compare OTHER_BINARY the rows run against another build too (e.g. an older commit's).
Asserts nothing; the reliability suite (tests/reliability) asserts the behaviour.

  bench_hostile.py --server BUILD/bin/asr-server --manifest data/demo-data.txt [--compare BIN]
"""
import argparse
import http.client
import json
import os
import resource
import socket
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import serve  # noqa: E402

ap = argparse.ArgumentParser()
ap.add_argument("--server", required=True)
ap.add_argument("--manifest", required=True)
ap.add_argument("--compare", help="another asr-server binary to run the same rows against")
ap.add_argument("--streams", type=int, default=1000)
ap.add_argument("--rounds", type=int, default=10)
args = ap.parse_args()

SESSION = {"environment": "story_1", "rater": "simple", "seed": 3, "limits": {"max_views": 400},
           "robot": {"adapter": "sim", "start": {"x": -1.1, "y": -0.34, "theta": 1.92, "pan": 0, "tilt": -0.61}}}


def call(port, method, path, body=None, timeout=60, headers=None):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=timeout)
    h = dict(headers or {})
    if body is not None:
        h["Content-Type"] = "application/json"
    c.request(method, path, body=json.dumps(body) if body is not None else None, headers=h)
    r = c.getresponse()
    data = r.read()
    c.close()
    return r.status, data


def timed_get(port, path, timeout=10):
    t0 = time.perf_counter()
    try:
        status, _ = call(port, "GET", path, timeout=timeout)
    except Exception:
        status = 0
    return status, (time.perf_counter() - t0) * 1e3


def proc_status(pid, field):
    with open("/proc/%d/status" % pid) as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1])
    return -1


def cpu_seconds(pid):
    with open("/proc/%d/stat" % pid) as f:
        rest = f.read().rsplit(")", 1)[1].split()
    return (int(rest[11]) + int(rest[12])) / os.sysconf("SC_CLK_TCK")


def pct(values, p):
    v = sorted(values)
    return v[min(len(v) - 1, int(p * len(v)))] if v else float("nan")


def started(binary, tmp, extra=(), launcher=()):
    return serve.start_server(binary, args.manifest, tmp, extra, launcher)


def streams_row(binary, tmp):
    proc, port = started(binary, tmp, ("--max-event-streams", "5000"))
    try:
        baseline = [timed_get(port, "/livez")[1] for _ in range(200)]
        _, body = call(port, "POST", "/v1/sessions", SESSION)
        sid = json.loads(body)["id"]
        call(port, "POST", "/v1/sessions/%s/run" % sid, {})
        stop = [False]

        def load():
            while not stop[0]:
                try:
                    call(port, "GET", "/v1/sessions/" + sid, timeout=10)
                    call(port, "GET", "/v1/scene-categories", timeout=10)
                except Exception:
                    pass
        workers = [threading.Thread(target=load, daemon=True) for _ in range(2)]
        for w in workers:
            w.start()
        health, misses, survived = [], 0, True
        request = ("GET /v1/sessions/%s/events HTTP/1.1\r\nHost: x\r\nAccept: text/event-stream\r\n\r\n" % sid).encode()
        for _ in range(args.rounds):
            socks = []
            for _ in range(args.streams):
                try:
                    s = socket.create_connection(("127.0.0.1", port), timeout=5)
                    s.sendall(request)
                    socks.append(s)
                except OSError:
                    misses += 1
            for _ in range(5):
                for path in ("/livez", "/metrics"):
                    status, ms = timed_get(port, path)
                    health.append(ms)
                    misses += status != 200
            for s in socks:
                s.close()
            if proc.poll() is not None:
                survived = False
                break
        stop[0] = True
        for w in workers:
            w.join(timeout=30)
        return [("/livez, nothing else open (baseline)", "%.2f" % pct(baseline, 0.5), "%.2f" % pct(baseline, 0.99),
                 "%.2f" % max(baseline), "—"),
                ("%d streams × %d rounds + 2 load threads" % (args.streams, args.rounds),
                 "%.2f" % pct(health, 0.5), "%.2f" % pct(health, 0.99), "%.2f" % max(health) if health else "—",
                 "survived" if survived else "crashed")], misses
    finally:
        proc.kill()
        proc.wait()


def metrics_row(binary, tmp):
    env_backup = os.environ.get("ASR_TOKENS")
    os.environ["ASR_TOKENS"] = "read:reader-token"
    proc, port = started(binary, tmp)
    if env_backup is None:
        del os.environ["ASR_TOKENS"]
    try:
        before = len(call(port, "GET", "/metrics")[1])
        rss0 = proc_status(proc.pid, "VmRSS")
        for i in range(5000):
            method = ("M%d" % i).ljust(6000, "X")
            try:  # a server that resets the connection (or has died: see the next call) is fine here
                s = socket.create_connection(("127.0.0.1", port))
                s.sendall(("%s /v1/sessions HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n" % method).encode())
                while s.recv(65536):
                    pass
                s.close()
            except OSError:
                pass
        label = "/metrics bytes before/after 5,000 unique 6,000-char methods"
        try:
            after = "%d" % len(call(port, "GET", "/metrics")[1])
            memory = "RSS +%d MB" % ((proc_status(proc.pid, "VmRSS") - rss0) // 1024)
        except OSError:
            after, memory = "no answer", "server gone (exit %s)" % proc.poll()
        return (label, "%d" % before, after, memory)
    finally:
        proc.kill()
        proc.wait()


def recognition_rows(binary, tmp):
    proc, port = started(binary, tmp)
    try:
        env = json.loads(call(port, "GET", "/v1/environments/story_1?cells=false")[1])
        objects = []
        for k in range(300):
            o = env["objects"][k % len(env["objects"])]
            pose = json.loads(json.dumps(o["pose"]))
            pose["position"][0] += 0.013 * (k // len(env["objects"]))
            pose["position"][1] += 0.007 * (k // len(env["objects"]))
            objects.append({"type": o["type"], "id": o["id"], "pose": pose})
        rows = []
        for label, body in (("recognize 300 objects, default bins (baseline)", {"objects": objects}),
                            ("recognize 300 objects, bin_size 0.01", {"objects": objects, "bin_size": 0.01}),
                            ("recognize 11 objects, bin_size 1e-12", {"objects": objects[:11], "bin_size": 1e-12})):
            t0 = time.perf_counter()
            try:
                status, data = call(port, "POST", "/v1/recognize", body, timeout=600)
            except Exception:
                status, data = 0, b""
            rows.append((label, "%d" % status, "%.2f" % (time.perf_counter() - t0), "%.1f" % (len(data) / 1e6),
                         "%d" % (proc_status(proc.pid, "VmHWM") // 1024)))
        return rows
    finally:
        proc.kill()
        proc.wait()


def crafted_uploads_rows(binary, tmp):
    huge, slow = os.path.join(tmp, "huge.sqlite"), os.path.join(tmp, "slow.sqlite")
    tables = ("CREATE TABLE recorded_sets(id INTEGER PRIMARY KEY, patternId INTEGER);"
              "CREATE TABLE recorded_objects(id INTEGER PRIMARY KEY, type TEXT, observedId TEXT, setId INTEGER,"
              " px REAL, py REAL, pz REAL, qw REAL, qx REAL, qy REAL, qz REAL);")
    for path, expr, rows in ((huge, "hex(zeroblob(100000000)) || n", 1),
                             (slow, "substr(hex(zeroblob(400000 + n % 2)), 1, 8) || n", 400000)):
        if os.path.exists(path):
            os.remove(path)
        # A virtual generated column added after the rows: computed on every read, not on insert.
        sql = ("CREATE TABLE recorded_patterns(id INTEGER PRIMARY KEY, n INTEGER);"
               "WITH RECURSIVE k(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM k WHERE i < %d) "
               "INSERT INTO recorded_patterns(id, n) SELECT i, i FROM k;"
               "ALTER TABLE recorded_patterns ADD COLUMN name TEXT GENERATED ALWAYS AS (%s) VIRTUAL;"
               % (rows, expr)) + tables
        subprocess.run(["sqlite3", path], input=sql.encode(), check=True)
    proc, port = started(binary, tmp, ("--import-deadline", "5"))
    try:
        out = []
        for label, path in (("20 KB file, a generated column of 200 MB", huge),
                            ("CPU-heavy generated column, --import-deadline 5", slow)):
            t0 = time.perf_counter()
            c = http.client.HTTPConnection("127.0.0.1", port, timeout=600)
            c.request("POST", "/v1/imports", body=open(path, "rb").read(),
                      headers={"Content-Type": "application/vnd.sqlite3"})
            r = c.getresponse()
            data = r.read()
            out.append((label, "%d" % r.status, "%.2f" % (time.perf_counter() - t0), "%d" % len(data),
                        "%d" % (proc_status(proc.pid, "VmHWM") // 1024)))
        return out
    finally:
        proc.kill()
        proc.wait()


def descriptors_row(binary, tmp):
    proc, port = started(binary, tmp, (), ("/usr/bin/prlimit", "--nofile=128:128"))
    try:
        cpu0 = cpu_seconds(proc.pid)
        socks = []
        for _ in range(200):
            try:
                socks.append(socket.create_connection(("127.0.0.1", port), timeout=2))
            except OSError:
                pass
        time.sleep(2)
        cpu = cpu_seconds(proc.pid) - cpu0
        lat = [timed_get(port, "/livez", timeout=3) for _ in range(10)]
        for s in socks:
            s.close()
        return ("200 idle connections, nofile 128", "%.2f" % cpu, "%d/10" % sum(1 for st, _ in lat if st == 200),
                "%.1f" % max(ms for _, ms in lat))
    finally:
        proc.kill()
        proc.wait()


def table(title, head, rows):
    print("\n### %s\n" % title)
    print("| " + " | ".join(head) + " |")
    print("|" + "|".join("---" if i == 0 else "---:" for i in range(len(head))) + "|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


def run_all(binary, name):
    print("\n## %s (%s)" % (name, binary))
    with tempfile.TemporaryDirectory(prefix="asr-bench-hostile-") as tmp:
        for sub in "abcde":
            os.makedirs(os.path.join(tmp, sub))
        rows, misses = streams_row(binary, os.path.join(tmp, "a"))
        table("Event streams opened and closed under load: health latency", ["condition", "p50 ms", "p99 ms", "max ms", "server"], rows)
        print("\nhealth checks not answered 200 within 10 s: %d" % misses)
        table("Metric labels", ["probe", "before", "after", "memory"], [metrics_row(binary, os.path.join(tmp, "b"))])
        table("Recognition work", ["request", "status", "s", "answer MB", "peak RSS MB"], recognition_rows(binary, os.path.join(tmp, "c")))
        table("Crafted SQLite uploads", ["upload", "status", "s", "answer bytes", "peak RSS MB"], crafted_uploads_rows(binary, os.path.join(tmp, "d")))
        table("Descriptor exhaustion", ["probe", "server CPU s over 2 s", "/livez answered", "max ms"], [descriptors_row(binary, os.path.join(tmp, "e"))])


soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
resource.setrlimit(resource.RLIMIT_NOFILE, (min(hard, 8192), hard))
run_all(args.server, "this build")
if args.compare:
    run_all(args.compare, "compared build")
