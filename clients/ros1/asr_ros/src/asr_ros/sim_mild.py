"""sim_mild: the ROS side of a simulated robot, for the demo and the tests: a move_base action
server (and the tf map -> base_link it moves), a PTU (sensor_msgs/JointState command and state)
and a detector (asr_ros/DetectionRequest -> DetectionResult). What they do to the robot they do
to an `asr-server sim-robot` at ~sim_url, which detects from its environment's world, so that
ROS sees a robot in that world. ~seconds_per_goal: how long a base goal takes (default 0)."""
import math
import threading

import actionlib
import rospy
import tf2_ros
from geometry_msgs.msg import TransformStamped
from move_base_msgs.msg import MoveBaseAction
from sensor_msgs.msg import JointState

from asr_ros.conversions import found_objects
from asr_ros.msg import DetectionRequest, DetectionResult
from asr_ros.server_api import Server, ServerError


class SimMild:
    def __init__(self):
        self.sim = Server(rospy.get_param("~sim_url", "http://127.0.0.1:8090"), timeout_s=10.0)
        self.seconds_per_goal = float(rospy.get_param("~seconds_per_goal", 0.0))
        self.lock = threading.Lock()  # one command to the sim at a time
        self.tf = tf2_ros.TransformBroadcaster()
        self.ptu_state = rospy.Publisher("/ptu/state", JointState, queue_size=1)
        self.detections = rospy.Publisher("/asr/detect/result", DetectionResult, queue_size=10)
        rospy.Subscriber("/ptu/command", JointState, self.on_ptu_command)
        rospy.Subscriber("/asr/detect/request", DetectionRequest, self.on_detection_request)
        self.move_base = actionlib.SimpleActionServer("move_base", MoveBaseAction, execute_cb=self.on_goal,
                                                      auto_start=False)
        self.move_base.start()
        threading.Thread(target=self.publish_state, daemon=True).start()

    def configuration(self):
        return self.sim.call("GET", "/state")["configuration"]

    def move(self, **change):
        with self.lock:
            goal = dict(self.configuration(), **change)
            try:
                self.sim.call("POST", "/move", {"goal": goal})
                return True
            except ServerError:
                return False

    def publish_state(self):
        rate = rospy.Rate(20)
        while not rospy.is_shutdown():
            try:
                c = self.configuration()
            except (ServerError, OSError):
                rate.sleep()
                continue
            now = rospy.Time.now()
            t = TransformStamped()
            t.header.stamp, t.header.frame_id, t.child_frame_id = now, "map", "base_link"
            t.transform.translation.x, t.transform.translation.y = c["x"], c["y"]
            t.transform.rotation.z, t.transform.rotation.w = math.sin(c["theta"] / 2), math.cos(c["theta"] / 2)
            self.tf.sendTransform(t)
            js = JointState(name=["ptu_pan", "ptu_tilt"], position=[c["pan"], c["tilt"]])
            js.header.stamp = now
            self.ptu_state.publish(js)
            rate.sleep()

    def on_goal(self, goal):
        try:
            rospy.sleep(self.seconds_per_goal)  # a base takes its time
            p = goal.target_pose.pose
            q = p.orientation
            theta = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
            if self.move(x=p.position.x, y=p.position.y, theta=theta):
                self.move_base.set_succeeded()
            else:
                self.move_base.set_aborted(text="unreachable")
        except Exception as e:  # a goal must always end, or the bridge waits for it
            rospy.logerr("sim_mild move_base: %r", e)
            self.move_base.set_aborted(text=str(e))

    def on_ptu_command(self, msg):
        angles = dict(zip(msg.name, msg.position))
        change = {k: angles[j] for k, j in (("pan", "ptu_pan"), ("tilt", "ptu_tilt")) if j in angles}
        self.move(**change)

    def on_detection_request(self, msg):
        with self.lock:
            found = self.sim.call("POST", "/detect", {"types": list(msg.types)})
        out = DetectionResult(request_id=msg.request_id)
        out.header.stamp, out.header.frame_id = rospy.Time.now(), "map"
        out.objects = found_objects(found.get("objects", []))
        self.detections.publish(out)


def main():
    rospy.init_node("sim_mild")
    SimMild()
    print("sim_mild: ready", flush=True)
    rospy.spin()
