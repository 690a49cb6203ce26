#!/usr/bin/python3
"""A short ASR session through server -> http adapter -> ROS 1 bridge -> ROS: roscore on
loopback, the asr_ros package built in a fresh workspace, its sim_mild node (move_base, the PTU
and the detector, acting on an `asr-server sim-robot` of the story_1 world), its robot_bridge
with the parameters of config/bridge.yaml, and the real server. Exits 0 on success; prints what
failed otherwise.

  test_ros1_bridge.py --server BUILD/bin/asr-server --data DATA_DIR --source SOURCE_DIR
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ros_support import Processes, build_workspace, check, free_port, started  # noqa: E402

START = [-1.1, -0.34, 1.9199, 0.0, -0.6109]
def http(method, url, body=None):
    req = urllib.request.Request(url, method=method, data=None if body is None else json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"{}")


def finished_operation(bridge, op):
    for _ in range(200):
        _, op = http("GET", bridge + "/operations/" + op["id"])
        if op.get("status") != "running":
            return op
        time.sleep(0.05)
    return op


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--source", required=True)
    args = ap.parse_args()
    args.server, args.source = os.path.abspath(args.server), os.path.abspath(args.source)
    tmp = tempfile.mkdtemp(prefix="asr-ros1-")
    ws, env = build_workspace(args.source, tmp)
    master = free_port()
    env.update(ROS_MASTER_URI="http://127.0.0.1:%d" % master, ROS_HOSTNAME="127.0.0.1",
               ROS_HOME=tmp, ROS_LOG_DIR=os.path.join(tmp, "log"), PYTHONUNBUFFERED="1")
    node = lambda name: os.path.join(ws, "devel/lib/asr_ros", name)
    db = os.path.join(tmp, "story.sqlite")
    d = lambda rel: os.path.join(args.data, rel)
    subprocess.run([args.server, "import", "--db", db, d("asr-ros/recordings/story_1.sqlite"),
                    d("asr-ros/worlds/bounding_box_corners.xml"), d("asr-ros-objects")], check=True,
                   stdout=subprocess.DEVNULL)
    subprocess.run([args.server, "import", "--db", db, "--environment", "story_1", d("asr-ros/worlds/story_1.xml"),
                    d("asr-ros/environment/map_labor_manual_rearranged_anteroom.yaml")], check=True,
                   stdout=subprocess.DEVNULL)
    processes = Processes(tmp, env)
    spawn = processes.spawn

    try:
        started(spawn(["roscore", "-p", str(master)]), "started core service", 60)
        sim_port = started(spawn([args.server, "sim-robot", "--db", db, "--environment", "story_1", "--port", "0",
                                  "--start", ",".join(map(str, START)), "--seed", "3",
                                  # exact detections: this test follows poses through ROS and back
                                  "--detector", "perfect"]), "listening on")
        sim = "http://127.0.0.1:%d" % sim_port
        # A goal takes 1.2 s: longer than the bridge waits before it answers 202.
        started(spawn([node("sim_mild"), "_sim_url:=" + sim, "_seconds_per_goal:=1.2"]), "ready")
        subprocess.run(["rosparam", "load", os.path.join(args.source, "clients/ros1/asr_ros/config/bridge.yaml"),
                        "/robot_bridge"], env=env, check=True)
        bridge_port = started(spawn([node("robot_bridge"), "--port", "0"]), "listening on")
        bridge = "http://127.0.0.1:%d" % bridge_port

        # The protocol, straight at the bridge.
        status, caps = http("GET", bridge + "/capabilities")
        check(status == 200 and caps.get("protocol_version") == 1, "GET /capabilities: %s %s" % (status, caps))
        status, state = http("GET", bridge + "/state")
        check(status == 200 and abs(state["configuration"]["x"] - START[0]) < 1e-6
              and abs(state["configuration"]["tilt"] - START[4]) < 1e-6, "GET /state: %s %s" % (status, state))
        status, bad = http("POST", bridge + "/move", {"goal": {"x": "left", "y": 0, "theta": 0}})
        check(status == 422 and bad.get("pointer") == "/goal/x", "bad move: %s %s" % (status, bad))
        status, far = http("POST", bridge + "/move", {"goal": {"x": 40, "y": 40, "theta": 0}})
        if status == 202:  # longer than the bridge waits: its operation says how it ended
            far = finished_operation(bridge, far)
            status = far.get("problem", {}).get("status")
            far = far.get("problem", {})
        check(status == 422 and far.get("type") == "urn:asr:robot:unreachable" and far.get("reached") is False,
              "unreachable move: %s %s" % (status, far))

        # A goal where the base stands turns only the head: no move_base goal, answered at once.
        status, head = http("POST", bridge + "/move",
                            {"goal": {"x": START[0], "y": START[1], "theta": START[2], "pan": 0.03, "tilt": START[4]}})
        check(status == 200 and abs(head["configuration"]["pan"] - 0.03) < 0.01
              and abs(head["configuration"]["x"] - START[0]) < 1e-6, "head-only move: %s %s" % (status, head))

        # A move that outlasts its request: 202, then the operation at Location.
        goal = {"goal": {"x": START[0] + 0.05, "y": START[1], "theta": START[2], "pan": 0.05, "tilt": START[4]}}
        status, op = http("POST", bridge + "/move", goal)
        check(status == 202 and op.get("status") == "running", "long move: %s %s" % (status, op))
        op = finished_operation(bridge, op)
        check(op.get("status") == "succeeded" and abs(op["result"]["configuration"]["pan"] - 0.05) < 0.01,
              "the long move's operation: %s" % op)
        status, back = http("POST", bridge + "/move", {"goal": dict(goal["goal"], x=START[0], pan=0.0)})
        if status == 202:
            finished_operation(bridge, back)

        # A session through the chain.
        port = started(spawn([args.server, "serve", "--db", db, "--port", "0"]), "listening on")
        asr = "http://127.0.0.1:%d" % port
        status, s = http("POST", asr + "/v1/sessions", {
            "environment": "story_1", "seed": 3, "limits": {"max_views": 6},
            "robot": {"adapter": "http", "url": bridge, "timeout_s": 30, "retries": 1}})
        check(status == 201, "create: %s %s" % (status, s))
        sid = s["id"]
        http("POST", asr + "/v1/sessions/%s/run" % sid)
        end = time.time() + 240
        while time.time() < end:
            status, s = http("GET", asr + "/v1/sessions/" + sid)
            if not s["running"] and s["outcome"] is not None:
                break
            time.sleep(0.2)
        print("session: outcome %s (%s), views %d, found %d" % (s["outcome"], s["reason"], s["statistics"]["views"],
                                                              len(s["found_objects"])), flush=True)
        check(s["outcome"] not in (None, "aborted"), "the session ended %s: %s" % (s["outcome"], s["reason"]))
        check(s["statistics"]["views"] >= 1, "no view was taken")
        check(len(s["found_objects"]) >= 1, "nothing was found")
        # Found where the world puts them (the detections went through ROS and back).
        _, env_ = http("GET", asr + "/v1/environments/story_1?cells=false")
        placed = {(o["type"], o["id"]): o["pose"]["position"] for o in env_["objects"]}
        for o in s["found_objects"]:
            p = placed.get((o["type"], o["id"]))
            check(p is not None and max(abs(a - b) for a, b in zip(p, o["pose"]["position"])) < 0.01,
                  "%s/%s found at %s, placed at %s" % (o["type"], o["id"], o["pose"]["position"], p))
    finally:
        processes.stop()
    return processes.finish("ros1 bridge")


if __name__ == "__main__":
    sys.exit(main())
