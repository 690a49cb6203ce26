"""session_to_bag: a finished (or running) session of the ASR server as a ROS bag.

  rosrun asr_ros session_to_bag --server http://127.0.0.1:8080 --session ID --out session.bag

Topics (stamped with each event's created_at):
  /asr/session/events  asr_ros/SessionEvent, every event in order
  /asr/session/views   geometry_msgs/PoseStamped, the view of each detection (map frame)
  /asr/session/found   asr_ros/DetectionResult, each detection's objects (map frame)
A bag `rosbag record`s from a live session_monitor holds the same events on
/session_monitor/events.
"""
import argparse
import calendar
import json
import sys
import time

import rosbag
import rospy
from geometry_msgs.msg import PoseStamped

from asr_ros.conversions import found_objects, pose_to_msg
from asr_ros.msg import DetectionResult, SessionEvent
from asr_ros.server_api import Server, ServerError


def stamp(created_at):
    """The API's created_at (2026-12-18T20:02:37.979Z) as a rospy.Time."""
    whole, _, rest = created_at.rstrip("Z").partition(".")
    seconds = calendar.timegm(time.strptime(whole, "%Y-%m-%dT%H:%M:%S"))
    return rospy.Time(seconds, int(float("0." + (rest or "0")) * 1e9))


def all_events(server, sid):
    after, out = 0, []
    while True:
        events, after, finished = server.events(sid, after)
        out += events
        if not events:
            return out


def write_bag(server, sid, path, frame="map"):
    events = all_events(server, sid)
    with rosbag.Bag(path, "w") as bag:
        for e in events:
            t = stamp(e["created_at"])
            d = e.get("details", {})
            msg = SessionEvent(session_id=sid, id=e["id"], kind=e["kind"], from_state=e.get("from_state", ""),
                               to_state=e.get("to_state", ""), message=e.get("message", ""),
                               details_json=json.dumps(d, separators=(",", ":")))
            msg.header.stamp, msg.header.frame_id = t, frame
            bag.write("/asr/session/events", msg, t)
            if e["kind"] == "detection" and "view" in d:
                view = PoseStamped(pose=pose_to_msg(d["view"]))
                view.header.stamp, view.header.frame_id = t, frame
                bag.write("/asr/session/views", view, t)
                found = DetectionResult(request_id=e["id"], objects=found_objects(d.get("found", [])))
                found.header.stamp, found.header.frame_id = t, frame
                bag.write("/asr/session/found", found, t)
    return len(events)


def main():
    ap = argparse.ArgumentParser(description="writes an ASR session as a ROS bag")
    ap.add_argument("--server", default="http://127.0.0.1:8080")
    ap.add_argument("--session", required=True)
    ap.add_argument("--out", required=True)
    args = ap.parse_args(rospy.myargv()[1:])
    try:
        n = write_bag(Server(args.server), args.session, args.out)
    except ServerError as e:
        print("session_to_bag: %s" % e, file=sys.stderr)
        return 1
    print("session_to_bag: %d events of %s in %s" % (n, args.session, args.out))
    return 0
