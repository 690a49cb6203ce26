#!/usr/bin/python3
"""Stand-in ROS 1 nodes of a robot for the bridge's test: a move_base action server (with the
tf map -> base_link it moves), a PTU (sensor_msgs/JointState command and state) and an object
detector (std_msgs/String request, visualization_msgs/MarkerArray answer). What they do to the
"robot" they do to `asr-server sim-robot` at --sim, which detects from the environment's world
file, so that the ROS side behaves like a robot in that world.

  standins.py move_base|ptu|detector --sim http://127.0.0.1:PORT [--seconds-per-goal S]
"""
import argparse
import json
import math
import threading
import urllib.error
import urllib.request

import actionlib
import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped
from move_base_msgs.msg import MoveBaseAction
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from visualization_msgs.msg import Marker, MarkerArray


def call(sim, method, path, body=None):
    req = urllib.request.Request(sim + path, method=method,
                                 data=None if body is None else json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read() or b"{}")


def configuration(sim):
    return call(sim, "GET", "/state")[1]["configuration"]


def move_base(sim, seconds_per_goal):
    broadcaster = tf2_ros.TransformBroadcaster()
    lock = threading.Lock()

    def publish_tf():
        rate = rospy.Rate(20)
        while not rospy.is_shutdown():
            with lock:
                c = configuration(sim)
            t = TransformStamped()
            t.header.stamp = rospy.Time.now()
            t.header.frame_id = "map"
            t.child_frame_id = "base_link"
            t.transform.translation.x, t.transform.translation.y = c["x"], c["y"]
            t.transform.rotation.z = math.sin(c["theta"] / 2)  # ROS order: x, y, z, w
            t.transform.rotation.w = math.cos(c["theta"] / 2)
            broadcaster.sendTransform(t)
            rate.sleep()

    def execute(goal):
        try:
            reach(goal)
        except Exception as e:  # a goal must always end, or the bridge waits for it
            rospy.logerr("standin move_base: %r", e)
            server.set_aborted(text=str(e))

    def reach(goal):
        rospy.sleep(seconds_per_goal)  # a base takes its time
        p = goal.target_pose.pose
        q = p.orientation
        theta = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        with lock:
            here = configuration(sim)
            status, _ = call(sim, "POST", "/move", {"goal": {"x": p.position.x, "y": p.position.y, "theta": theta,
                                                             "pan": here["pan"], "tilt": here["tilt"]}})
        if status == 200:
            server.set_succeeded()
        else:
            server.set_aborted(text="unreachable")

    server = actionlib.SimpleActionServer("move_base", MoveBaseAction, execute_cb=execute, auto_start=False)
    server.start()
    threading.Thread(target=publish_tf, daemon=True).start()


def ptu(sim):
    state = rospy.Publisher("/ptu/state", JointState, queue_size=1)

    def on_command(msg):
        angles = dict(zip(msg.name, msg.position))
        here = configuration(sim)
        call(sim, "POST", "/move", {"goal": {"x": here["x"], "y": here["y"], "theta": here["theta"],
                                             "pan": angles.get("ptu_pan", here["pan"]),
                                             "tilt": angles.get("ptu_tilt", here["tilt"])}})

    rospy.Subscriber("/ptu/command", JointState, on_command)

    def publish_state():
        rate = rospy.Rate(20)
        while not rospy.is_shutdown():
            c = configuration(sim)
            js = JointState()
            js.header.stamp = rospy.Time.now()
            js.name = ["ptu_pan", "ptu_tilt"]
            js.position = [c["pan"], c["tilt"]]
            state.publish(js)
            rate.sleep()

    threading.Thread(target=publish_state, daemon=True).start()


def detector(sim):
    result = rospy.Publisher("/asr/detect/result", MarkerArray, queue_size=1)

    def on_request(msg):
        request = json.loads(msg.data)
        status, found = call(sim, "POST", "/detect", {"types": request["types"]})
        out = MarkerArray()
        for i, o in enumerate(found.get("objects", [])):
            m = Marker()
            m.header.frame_id = "map"
            m.header.stamp = rospy.Time.now()
            m.ns, m.id, m.text = o["type"], i, o.get("id", "")
            m.pose.position.x, m.pose.position.y, m.pose.position.z = o["pose"]["position"]
            w, x, y, z = o["pose"]["orientation"]  # protocol [w, x, y, z] -> ROS x, y, z, w
            m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = x, y, z, w
            m.color.a = o.get("confidence", 1.0)
            out.markers.append(m)
        result.publish(out)

    rospy.Subscriber("/asr/detect/request", String, on_request)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("node", choices=["move_base", "ptu", "detector"])
    parser.add_argument("--sim", required=True)
    parser.add_argument("--seconds-per-goal", type=float, default=0.0, help="move_base: how long a goal takes")
    args, _ = parser.parse_known_args()
    rospy.init_node("standin_" + args.node)
    if args.node == "move_base":
        move_base(args.sim, args.seconds_per_goal)
    else:
        {"ptu": ptu, "detector": detector}[args.node](args.sim)
    print("standin %s: ready" % args.node, flush=True)
    rospy.spin()


if __name__ == "__main__":
    main()
