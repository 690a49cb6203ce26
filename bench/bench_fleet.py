#!/usr/bin/env python3
"""Servers sharing one database (make bench; docs/FLEET.md): sessions completed per minute and
recognize / next-best-view throughput with SQLite and one server, and PostgreSQL with 1, 2 and 3
servers; then the time a run takes to move to another server after its server is SIGKILLed or
SIGTERMed; then how long a client-driven robot's result takes when sent to a server that does not
run its session (relayed through the database) against the server that does. A throw-away
PostgreSQL cluster on loopback (scripts/postgres-cluster.sh), the demo
data seeded. Asserts nothing. All servers share this machine's cores: with 2 cores, more servers
add no CPU, only the cost of sharing.

  bench_fleet.py --server BUILD/bin/asr-server --manifest data/demo-data.txt [--sessions 12]
                 [--only-takeover | --only-relay]
"""
import argparse
import http.client
import json
import os
import re
import signal
import subprocess
import tempfile
import time

ap = argparse.ArgumentParser()
ap.add_argument("--server", required=True)
ap.add_argument("--manifest", required=True)
ap.add_argument("--sessions", type=int, default=12)
ap.add_argument("--seconds", type=int, default=5)
ap.add_argument("--only-takeover", action="store_true", help="only the takeover tables")
ap.add_argument("--only-relay", action="store_true", help="only the relayed robot results' table")
ap.add_argument("--results", type=int, default=60, help="robot results per row of the relay table")
args = ap.parse_args()

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLUSTER = os.path.join(ROOT, "scripts", "postgres-cluster.sh")
WORLD = "story_1_all_in_schrank"
START = {"x": -1.1, "y": -0.34, "theta": 1.92, "pan": 0, "tilt": -0.61}


def call(port, method, path, body=None):
    c = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
    c.request(method, path, body=json.dumps(body) if body is not None else None,
              headers={"Content-Type": "application/json"} if body is not None else {})
    r = c.getresponse()
    data = r.read()
    c.close()
    return r.status, (json.loads(data) if data else None)


def start(db, name, tmp, lease="2"):
    log = open(os.path.join(tmp, name + ".log"), "w+")
    proc = subprocess.Popen([args.server, "serve", "--db", db, "--port", "0", "--access-log", "off",
                             "--instance-id", name, "--session-lease-seconds", lease,
                             "--max-sessions", "100000", "--max-queued", "100000"],
                            stdout=log, stderr=subprocess.STDOUT)
    for _ in range(400):
        log.seek(0)
        for line in log:
            if line.startswith("listening on ") and line.endswith("\n"):
                return proc, int(line.strip().rsplit(":", 1)[1])
        time.sleep(0.05)
    raise SystemExit("a server did not start")


def stop(servers):
    for proc, _ in servers:
        if proc.poll() is None:
            proc.terminate()
    for proc, _ in servers:
        proc.wait(timeout=60)


def session_body(seed, max_views=200):
    return {"environment": WORLD, "robot": {"adapter": "sim", "start": START}, "seed": seed,
            "limits": {"max_views": max_views}}


def sessions_per_minute(ports):
    ids = []
    t0 = time.perf_counter()
    for k in range(args.sessions):
        port = ports[k % len(ports)]
        status, s = call(port, "POST", "/v1/sessions", session_body(k + 1))
        assert status == 201, (status, s)
        call(port, "POST", "/v1/sessions/%s/run" % s["id"])
        ids.append(s["id"])
    left = set(ids)
    while left:
        for i in list(left):
            _, s = call(ports[0], "GET", "/v1/sessions/" + i)
            if s["state"] == "FINISHED" and not s["running"]:
                left.discard(i)
        time.sleep(0.2)
    return args.sessions / (time.perf_counter() - t0) * 60


LUA = """
wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
wrk.body = io.open("%s"):read("*a")
done = function(summary, latency, requests)
  io.write(string.format("RESULT %%d %%d\\n", summary.requests, summary.errors.status))
end
"""


def throughput(ports, tmp, path, body, connections=16):
    """Requests/s with `connections` spread over the servers (one wrk each, at once)."""
    f = os.path.join(tmp, "body.json")
    with open(f, "w") as out:
        json.dump(body, out)
    script = os.path.join(tmp, "post.lua")
    with open(script, "w") as out:
        out.write(LUA % f)
    per = max(1, connections // len(ports))
    runs = [subprocess.Popen(["wrk", "-t", "1", "-c", str(per), "-d", "%ds" % args.seconds, "--timeout", "30s",
                              "-s", script, "http://127.0.0.1:%d%s" % (p, path)],
                             stdout=subprocess.PIPE, text=True) for p in ports]
    total = errors = 0
    for r in runs:
        m = re.search(r"RESULT (\d+) (\d+)", r.communicate()[0])
        total += int(m.group(1))
        errors += int(m.group(2))
    return total / args.seconds, errors


def bodies(port):
    _, env = call(port, "GET", "/v1/environments/%s?cells=false" % WORLD)
    objects = [{"type": o["type"], "id": o["id"], "pose": o["pose"]} for o in env["objects"]]
    pred = [{"type": o["type"], "pose": o["pose"]} for o in objects[3:]]
    return ({"objects": objects[:4], "categories": ["Gedeck_Schrank_2"]},
            {"predictions": pred, "robot": START, "environment": WORLD})


def takeover(url, tmp, how):
    """Seconds from the signal to the first step another server writes."""
    servers = [start(url, "t%d-%s" % (i, how), tmp) for i in range(3)]
    try:
        ports = [p for _, p in servers]
        _, s = call(ports[0], "POST", "/v1/sessions", session_body(7, max_views=60))
        call(ports[0], "POST", "/v1/sessions/%s/run" % s["id"])
        while call(ports[1], "GET", "/v1/sessions/" + s["id"])[1]["steps"] < 3:
            time.sleep(0.02)
        steps = call(ports[1], "GET", "/v1/sessions/" + s["id"])[1]["steps"]
        t0 = time.perf_counter()
        servers[0][0].send_signal(signal.SIGKILL if how == "SIGKILL" else signal.SIGTERM)
        servers[0][0].wait(timeout=60)
        after = steps
        while after <= steps and time.perf_counter() - t0 < 120:
            after = call(ports[1], "GET", "/v1/sessions/" + s["id"])[1]["steps"]
            if after <= steps:
                time.sleep(0.02)
        seconds = time.perf_counter() - t0
        call(ports[1], "POST", "/v1/sessions/%s/cancel" % s["id"])
        return seconds
    finally:
        stop(servers)


def job_takeover(url, tmp, how):
    """Seconds from the signal to another server running the job again."""
    servers = [start(url, "j%d-%s" % (i, how), tmp) for i in range(3)]
    try:
        ports = [p for _, p in servers]
        categories = call(ports[0], "GET", "/v1/scene-categories")[1]["scene_categories"]
        name = categories[0]["name"]
        slow = {"trainer": "combinatorial", "test_sets": 2000, "evaluation_snapshots": 200, "held_out": 100}
        _, job = call(ports[0], "POST", "/v1/scene-categories/%s/model" % name, slow)
        path = "/v1/jobs/" + job["id"]
        while call(ports[1], "GET", path)[1]["state"] != "running":
            time.sleep(0.02)
        t0 = time.perf_counter()
        servers[0][0].send_signal(signal.SIGKILL if how == "SIGKILL" else signal.SIGTERM)
        servers[0][0].wait(timeout=60)
        while time.perf_counter() - t0 < 120:
            j = call(ports[1], "GET", path)[1]
            if j["attempts"] >= 2 and j["state"] == "running":
                break
            time.sleep(0.02)
        seconds = time.perf_counter() - t0
        call(ports[1], "POST", path + "/cancel", {})
        return seconds
    finally:
        stop(servers)


def takeovers(url, tmp):
    print("\n| the server running the work is stopped by | session: s until another server writes its next step | job: s until another server runs it again |")
    print("|---|---:|---:|")
    for how in ("SIGKILL", "SIGTERM"):
        print("| %s (lease 2 s) | %.2f | %.2f |" % (how, takeover(url, tmp, how), job_takeover(url, tmp, how)))


def sim_robot(db, tmp):
    """A simulated MILD behind the robot bridge protocol (asr-server sim-robot), instant."""
    log = open(os.path.join(tmp, "sim-robot.log"), "w+")
    start_pose = "%g,%g,%g,%g,%g" % (START["x"], START["y"], START["theta"], START["pan"], START["tilt"])
    proc = subprocess.Popen([args.server, "sim-robot", "--db", db, "--environment", WORLD, "--port", "0",
                             "--start", start_pose, "--seed", "1", "--time-scale", "0"],
                            stdout=log, stderr=subprocess.STDOUT)
    for _ in range(400):
        log.seek(0)
        for line in log:
            m = re.search(r"listening on .*:(\d+)", line)
            if m:
                return proc, int(m.group(1))
        time.sleep(0.05)
    raise SystemExit("the simulated robot did not start")


def perform(robot, command):
    """What a client-driven robot answers to one pending command."""
    if command["kind"] == "state":
        return {"state": {"configuration": call(robot, "GET", "/state")[1]["configuration"]}}
    if command["kind"] == "move":
        _, m = call(robot, "POST", "/move", {"goal": command["goal"]})
        return {"move": {k: v for k, v in m.items() if k not in ("type", "title", "status", "detail")}}
    return {"detect": call(robot, "POST", "/detect", {"types": command["types"]})[1]}


def relay_latency(url, tmp):
    """A client-driven robot's results sent to the server running its session and to another one,
    which relays them through the database and answers when the owner has: ms per result."""
    servers = [start(url, "relay-%d" % i, tmp) for i in range(2)]
    robot = sim_robot(url, tmp)
    try:
        owner, other = servers[0][1], servers[1][1]
        _, caps = call(robot[1], "GET", "/capabilities")
        body = session_body(3, max_views=200)
        body["robot"] = {"adapter": "external", "capabilities": caps}
        _, s = call(owner, "POST", "/v1/sessions", body)
        call(owner, "POST", "/v1/sessions/%s/run" % s["id"])
        times = {owner: [], other: []}
        last = None
        while min(len(v) for v in times.values()) < args.results:
            g = call(owner, "GET", "/v1/sessions/" + s["id"])[1]
            if g["outcome"] is not None and not g["running"]:
                break
            p = g.get("pending")
            if not p or p["id"] == last:
                time.sleep(0.001)
                continue
            result = perform(robot[1], p)
            to = owner if len(times[owner]) <= len(times[other]) else other
            t0 = time.perf_counter()
            status, answer = call(to, "POST", "/v1/sessions/%s/robot-results" % s["id"],
                                  {"command_id": p["id"], "result": result})
            times[to].append(1000 * (time.perf_counter() - t0))
            assert status == 200, (status, answer)
            last = p["id"]
        call(owner, "POST", "/v1/sessions/%s/cancel" % s["id"])
    finally:
        robot[0].kill()
        robot[0].wait()
        stop(servers)
    print("\n| a robot result sent to | results | median ms | 90th percentile ms |")
    print("|---|---:|---:|---:|")
    for name, port in (("the server running the session (the baseline)", owner),
                       ("another server (relayed through the database)", other)):
        v = sorted(times[port])
        print("| %s | %d | %.1f | %.1f |" % (name, len(v), v[len(v) // 2], v[int(0.9 * (len(v) - 1))]))


def main():
    tmp = tempfile.mkdtemp(prefix="asr-bench-fleet-")
    cluster = "/tmp/asr-bench-pg-%d" % os.getpid()  # outside tmp: the cluster's user must reach it
    base = subprocess.run([CLUSTER, "start", cluster], check=True, capture_output=True, text=True).stdout.strip()
    try:
        def fresh(name):
            subprocess.run(["psql", base, "-qc", "CREATE DATABASE " + name], check=True)
            url = base.rsplit("/", 1)[0] + "/" + name
            subprocess.run([args.server, "seed", "--db", url, args.manifest], check=True, stdout=subprocess.DEVNULL)
            return url

        if args.only_takeover:
            return takeovers(fresh("takeover"), tmp)
        if args.only_relay:
            return relay_latency(fresh("relay"), tmp)
        lite = os.path.join(tmp, "fleet.sqlite")
        subprocess.run([args.server, "seed", "--db", lite, args.manifest], check=True, stdout=subprocess.DEVNULL)
        configs = [("SQLite", lite, 1), ("PostgreSQL", fresh("one"), 1), ("PostgreSQL", fresh("two"), 2),
                   ("PostgreSQL", fresh("three"), 3)]
        print("\n## Servers sharing one database (%d sessions in %s, %d s of load per row; %d cores)\n"
              % (args.sessions, WORLD, args.seconds, os.cpu_count()))
        print("| database | servers | sessions completed / min | recognize req/s | next-best-view req/s |")
        print("|---|---:|---:|---:|---:|")
        for kind, db, n in configs:
            servers = [start(db, "%s-%d-%d" % (kind, n, i), tmp) for i in range(n)]
            try:
                ports = [p for _, p in servers]
                recognize, nbv = bodies(ports[0])
                spm = sessions_per_minute(ports)
                rec, _ = throughput(ports, tmp, "/v1/recognize", recognize)
                nb, _ = throughput(ports, tmp, "/v1/next-best-view", nbv)
                print("| %s | %d | %.1f | %.0f | %.1f |" % (kind, n, spm, rec, nb))
            finally:
                stop(servers)
        takeovers(fresh("takeover"), tmp)
        relay_latency(fresh("relay"), tmp)
    finally:
        subprocess.run([CLUSTER, "stop", cluster])


main()
