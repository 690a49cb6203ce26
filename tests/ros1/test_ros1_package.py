#!/usr/bin/python3
"""The asr_ros catkin package as a ROS user meets it: built with catkin_make in a fresh
workspace; its launch files' nodes and parameters; demo.launch (asr-server sim-robot of the
scene_a world, sim_mild, the robot bridge, the SearchScenes action, the session monitor) against
a real server on loopback; a goal that reaches found_all_required_scenes with feedback; the
monitor's events, markers and tf frames equal to the session's; a bag recorded during the session and one
exported after it; a cancelled goal that cancels its session. Exits 0 on success.

  test_ros1_package.py --server BUILD/bin/asr-server --source SOURCE_DIR
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from ros_support import (Processes, build_workspace, check, free_port, started, stop_recording,  # noqa: E402
                         subscribed)

def get(url):
    with urllib.request.urlopen(url, timeout=30) as r:
        return json.loads(r.read())


def api_events(asr, sid):
    out, after = [], 0
    while True:
        page = get("%s/v1/sessions/%s/events?after=%d" % (asr, sid, after))
        if not page["events"]:
            return out
        out += page["events"]
        after = page["next_after"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--source", required=True)
    args = ap.parse_args()
    args.server, args.source = os.path.abspath(args.server), os.path.abspath(args.source)
    tmp = tempfile.mkdtemp(prefix="asr-ros1-pkg-")
    ws, env = build_workspace(args.source, tmp)
    check(os.path.exists(os.path.join(ws, "devel/lib/python3/dist-packages/asr_ros/msg/_SearchScenesAction.py")),
          "genmsg generated the SearchScenes action")
    master = free_port()
    env.update(ROS_MASTER_URI="http://127.0.0.1:%d" % master, ROS_HOSTNAME="127.0.0.1", ROS_HOME=tmp,
               ROS_LOG_DIR=os.path.join(tmp, "log"), PYTHONUNBUFFERED="1", ASR_SERVER=args.server)
    db = os.path.join(tmp, "demo.sqlite")
    subprocess.run([args.server, "seed", "--db", db, os.path.join(args.source, "data/demo-data.txt")], check=True,
                   stdout=subprocess.DEVNULL)
    sim_port, bridge_port, asr_port = free_port(), free_port(), free_port()
    launch_args = ["db:=" + db, "environment:=scene_a", "start:=0,0,0,0,-0.5236",
                   "server_url:=http://127.0.0.1:%d" % asr_port, "sim_port:=%d" % sim_port,
                   "bridge_port:=%d" % bridge_port, "seconds_per_goal:=0.3"]

    # What roslaunch sees before anything runs.
    nodes = subprocess.run(["roslaunch", "--nodes", "asr_ros", "demo.launch"] + launch_args, env=env,
                           stdout=subprocess.PIPE, text=True, check=True).stdout.split()
    check(sorted(nodes) == ["/robot_bridge", "/search_scenes", "/session_monitor", "/sim_mild", "/sim_robot"],
          "demo.launch's nodes: %s" % nodes)
    dump = subprocess.run(["roslaunch", "--dump-params", "asr_ros", "demo.launch"] + launch_args, env=env,
                          stdout=subprocess.PIPE, text=True, check=True).stdout
    for line in ("/robot_bridge/detection/request_topic: /asr/detect/request",
                 "/robot_bridge/listen/port: %d" % bridge_port,
                 "/search_scenes/robot_url: http://127.0.0.1:%d" % bridge_port,
                 "/sim_mild/sim_url: http://127.0.0.1:%d" % sim_port):
        check(line in dump, "roslaunch --dump-params holds '%s'" % line)

    processes = Processes(tmp, env)

    try:
        core = processes.spawn(["roscore", "-p", str(master)])
        started(core, "started core service", 60)
        server = processes.spawn([args.server, "serve", "--db", db, "--port", str(asr_port)])
        started(server, "listening on", 60)
        asr = "http://127.0.0.1:%d" % asr_port
        launch = processes.spawn(["roslaunch", "asr_ros", "demo.launch"] + launch_args)
        started(launch, "search_scenes: ready", 90)
        started(launch, "robot_bridge: listening on", 30)
        started(launch, "session_monitor: ready", 30)
        bag_path = os.path.join(tmp, "recorded.bag")
        recorder = processes.spawn(["rosbag", "record", "-O", bag_path, "/session_monitor/events"])

        # This process becomes a ROS node of the workspace.
        for p in reversed(env.get("PYTHONPATH", "").split(":")):
            if p and p not in sys.path:
                sys.path.insert(0, p)
        os.environ.update(env)
        import actionlib
        import rospy
        from actionlib_msgs.msg import GoalStatus
        from visualization_msgs.msg import Marker, MarkerArray
        from tf2_msgs.msg import TFMessage
        from asr_ros.msg import RequiredScene, SearchScenesAction, SearchScenesGoal, SessionEvent

        rospy.init_node("test_client", disable_signals=True)
        seen = {"events": [], "found": None, "predictions": None, "view": None}
        lock = threading.Lock()

        def keep(name):
            def on(msg):
                with lock:
                    if name == "events":
                        seen["events"].append(msg)
                    else:
                        seen[name] = msg
            return on

        rospy.Subscriber("/session_monitor/events", SessionEvent, keep("events"))
        frames = {}  # child frame -> its last translation on /tf

        def on_tf(msg):
            with lock:
                for t in msg.transforms:
                    if t.header.frame_id == "map":
                        v = t.transform.translation
                        frames[t.child_frame_id] = (round(v.x, 6), round(v.y, 6), round(v.z, 6))
        rospy.Subscriber("/tf", TFMessage, on_tf)
        for name in ("found", "predictions", "view"):
            rospy.Subscriber("/session_monitor/" + name, MarkerArray, keep(name))
        client = actionlib.SimpleActionClient("search_scenes", SearchScenesAction)
        check(client.wait_for_server(rospy.Duration(30)), "the search_scenes action server is up")
        subscribed(recorder, "/session_monitor/events", 60)
        feedback = []
        goal = SearchScenesGoal(environment="scene_a", categories=["scene_a", "scene_b"],
                                required_scenes=[RequiredScene(categories=["scene_a"], min_confidence=0.85)], seed=1)
        client.send_goal(goal, feedback_cb=feedback.append)
        check(client.wait_for_result(rospy.Duration(180)), "the goal ended within 180 s")
        result = client.get_result()
        check(client.get_state() == GoalStatus.SUCCEEDED, "goal state %s" % client.get_state())
        check(result.outcome == "found_all_required_scenes", "outcome %s (%s)" % (result.outcome, result.reason))
        check(len(feedback) > 0 and all(f.session_id == result.session_id for f in feedback),
              "feedback of the goal's session: %d messages" % len(feedback))
        check(any(f.views > 0 for f in feedback), "feedback follows the views")
        session = get("%s/v1/sessions/%s" % (asr, result.session_id))
        check(result.views == session["statistics"]["views"], "result views %d, session %d"
              % (result.views, session["statistics"]["views"]))
        want = sorted((o["type"], o["id"], tuple(round(v, 6) for v in o["pose"]["position"]))
                      for o in session["found_objects"])
        got = sorted((o.type, o.instance_id, tuple(round(v, 6) for v in (o.pose.position.x, o.pose.position.y,
                                                                           o.pose.position.z)))
                     for o in result.found_objects)
        check(want == got and len(got) > 0, "result objects %s, session %s" % (got, want))
        best = {s.category: s.confidence for s in result.scenes}
        check(best.get("scene_a", 0) >= 0.85, "scene confidences %s" % best)

        # The monitor: every event once, in order; markers as the session's.
        events = api_events(asr, result.session_id)
        deadline = time.time() + 20
        while time.time() < deadline:
            with lock:
                if len([e for e in seen["events"] if e.session_id == result.session_id]) >= len(events):
                    break
            time.sleep(0.2)
        with lock:
            mine = [e for e in seen["events"] if e.session_id == result.session_id]
            found, predictions, view = seen["found"], seen["predictions"], seen["view"]
        check([e.id for e in mine] == [e["id"] for e in events],
              "monitor events %d, session events %d" % (len(mine), len(events)))
        check(all(e.header.frame_id == "map" for e in mine), "events in the map frame")
        found_markers = found.markers if found else []
        labels = sorted((m.text, round(m.pose.position.x, 6), round(m.pose.position.y, 6))
                        for m in found_markers if m.type == Marker.TEXT_VIEW_FACING)
        want_labels = sorted(("%s %s" % (o["type"], o["id"]), round(o["pose"]["position"][0], 6),
                              round(o["pose"]["position"][1], 6)) for o in session["found_objects"])
        check(labels == want_labels, "found labels %s, session %s" % (labels, want_labels))
        with lock:
            tf_frames = dict(frames)
        for o in session["found_objects"]:
            name = "asr/%s/%s" % (o["type"], o["id"] or "0")
            check(tf_frames.get(name) == tuple(round(v, 6) for v in o["pose"]["position"]),
                  "tf frame %s at %s, the session's object at %s" % (name, tf_frames.get(name), o["pose"]["position"]))
        boxes = [m for m in found_markers if m.type == Marker.CUBE]
        check(len(boxes) == len(want_labels), "a box per found object: %d" % len(boxes))
        for m in boxes:  # each its type's bounding box
            o = session["found_objects"][m.id]
            corners = get("%s/v1/object-types/%s" % (asr, o["type"]))["bounding_box"]
            extent = [max(c[k] for c in corners) - min(c[k] for c in corners) for k in range(3)]
            check(all(abs(a - b) < 1e-6 for a, b in zip(extent, (m.scale.x, m.scale.y, m.scale.z))),
                  "%s's box %s, its type's %s" % (o["type"], (m.scale.x, m.scale.y, m.scale.z), extent))
        clouds = [e for e in events if e["kind"] == "prediction" and "cloud" in e["details"]]
        spheres = sum(len(m.points) for m in (predictions.markers if predictions else []) if m.type == Marker.SPHERE_LIST)
        check(clouds and spheres == len(clouds[-1]["details"]["cloud"]["points"]),
              "prediction markers %d points, last cloud %d" % (spheres, len(clouds[-1]["details"]["cloud"]["points"]) if clouds else -1))
        planned = [e for e in events if e["kind"] == "view" and "planned" in e["details"]]
        arrows = [m for m in (view.markers if view else []) if m.type == Marker.ARROW and m.action == Marker.ADD]
        frustums = [m for m in (view.markers if view else []) if m.type == Marker.LINE_LIST]
        check(planned and arrows and abs(arrows[0].pose.position.x - planned[-1]["details"]["view"]["position"][0]) < 1e-6,
              "the view marker stands at the last planned view")
        check(len(frustums) == len(planned[-1]["details"].get("cameras", [])) and all(len(f.points) == 24 for f in frustums),
              "a frustum of 12 edges per camera: %d" % len(frustums))
        check(all(m.header.frame_id == "map" for a in (found, predictions, view) if a for m in a.markers
                  if m.action == Marker.ADD), "markers in the map frame")

        # The bag recorded during the session, and one exported from the API.
        stop_recording(recorder, bag_path, 30)
        import rosbag
        with rosbag.Bag(bag_path) as bag:
            recorded = [m.id for _, m, _ in bag.read_messages(topics=["/session_monitor/events"])
                        if m.session_id == result.session_id]
        check(recorded == [e["id"] for e in events], "recorded bag: %d events of %d (ids %s…%s of %s…%s)" % (
            len(recorded), len(events), recorded[:1], recorded[-1:], events[0]["id"], events[-1]["id"]))
        replayed = []
        rospy.Subscriber("/replayed/events", SessionEvent, lambda m: replayed.append(m.id))
        time.sleep(1.0)
        subprocess.run(["rosbag", "play", "-q", bag_path, "/session_monitor/events:=/replayed/events"], env=env,
                       check=True, timeout=120, stdout=subprocess.DEVNULL)
        deadline = time.time() + 10
        while len(replayed) < len(recorded) and time.time() < deadline:
            time.sleep(0.1)
        check(replayed == recorded, "the bag replays: %d events of %d" % (len(replayed), len(recorded)))
        exported = os.path.join(tmp, "exported.bag")
        subprocess.run([os.path.join(ws, "devel/lib/asr_ros/session_to_bag"), "--server", asr,
                        "--session", result.session_id, "--out", exported], env=env, check=True)
        with rosbag.Bag(exported) as bag:
            topics = bag.get_type_and_topic_info().topics
            ids = [m.id for _, m, _ in bag.read_messages(topics=["/asr/session/events"])]
        detections = [e for e in events if e["kind"] == "detection"]
        check(ids == [e["id"] for e in events], "exported bag: %d events of %d" % (len(ids), len(events)))
        check(topics.get("/asr/session/views") is not None
              and topics["/asr/session/views"].message_count == len(detections),
              "exported bag: a view per detection")

        # A goal the server refuses: aborted, naming the field.
        client.send_goal(SearchScenesGoal(environment="", categories=["scene_a"]))
        check(client.wait_for_result(rospy.Duration(30)), "the refused goal ended")
        refused = client.get_result()
        check(client.get_state() == GoalStatus.ABORTED and refused.outcome == "rejected"
              and "/environment" in refused.reason, "a refused goal: %s %s" % (client.get_state(), refused))

        # A cancelled goal cancels its session.
        feedback.clear()
        client.send_goal(SearchScenesGoal(environment="scene_a", categories=["scene_a", "scene_b"], seed=2),
                         feedback_cb=feedback.append)
        deadline = time.time() + 60
        while not feedback and time.time() < deadline:
            time.sleep(0.05)
        check(bool(feedback), "feedback before the cancel")
        client.cancel_goal()
        check(client.wait_for_result(rospy.Duration(60)), "the cancelled goal ended")
        check(client.get_state() == GoalStatus.PREEMPTED, "cancelled goal state %s" % client.get_state())
        cancelled = client.get_result()
        if cancelled is not None and cancelled.session_id:
            s = get("%s/v1/sessions/%s" % (asr, cancelled.session_id))
            check(s["outcome"] == "aborted" and s["reason"] == "cancelled",
                  "the session ended %s (%s)" % (s["outcome"], s["reason"]))
        else:
            check(False, "the cancelled goal's result names its session")
        rospy.signal_shutdown("done")
    finally:
        processes.stop()
    return processes.finish("ros1 package")


if __name__ == "__main__":
    sys.exit(main())
