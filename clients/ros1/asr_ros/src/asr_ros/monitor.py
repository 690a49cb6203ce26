"""session_monitor: follows an ASR session's events and shows them in ROS.

Parameters (private): ~server_url (default http://127.0.0.1:8080); ~session_id (empty: the
session of each goal of the SearchScenes action, learnt from ~feedback_topic, default
/search_scenes/feedback); ~frame (the map frame, default map); ~poll_s (default 0.2).
Publishes (latched, in ~frame):
  ~events       asr_ros/SessionEvent, each event once, in order (what a bag records)
  ~predictions  visualization_msgs/MarkerArray: the planner's cloud, a sphere list per object
                type, and each prediction's lines of sight (green active, red deactivated)
  ~view         MarkerArray: the next best view (an arrow) and both cameras' frustums
  ~found        MarkerArray: each found object as its type's bounding box (the server's object
                types) with its type and id as label
  ~scenes       MarkerArray: one text of every category's confidence
and a tf frame asr/<type>/<id> per found object.
"""
import colorsys
import json
import math
import urllib.parse
import zlib

import rospy
import tf2_ros
from geometry_msgs.msg import Point, TransformStamped
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from asr_ros.conversions import pose_to_msg, to_world
from asr_ros.msg import SearchScenesActionFeedback, SessionEvent
from asr_ros.server_api import Server, ServerError

LINE_LENGTH_M = 0.08
OBJECT_SIZE_M = 0.08


def type_color(name, alpha=1.0):
    r, g, b = colorsys.hsv_to_rgb((zlib.crc32(name.encode()) % 360) / 360.0, 0.8, 0.9)
    return ColorRGBA(r, g, b, alpha)


def marker(frame, ns, mid, kind, scale, color):
    m = Marker()
    m.header.frame_id, m.header.stamp = frame, rospy.Time.now()
    m.ns, m.id, m.type, m.action = ns, mid, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = scale
    m.color = color
    return m


def cloud_markers(frame, cloud, active_lines):
    """A sphere list per type and the lines of sight of the cloud of a prediction event."""
    out = MarkerArray(markers=[Marker(action=Marker.DELETEALL)])
    types, points, lines = cloud.get("types", []), cloud.get("points", []), cloud.get("lines", [])
    for t, name in enumerate(types):
        m = marker(frame, "predictions/" + name, 0, Marker.SPHERE_LIST, (0.02, 0.02, 0.02), type_color(name))
        m.points = [Point(*p[1:4]) for p in points if p[0] == t]
        out.markers.append(m)
    sight = marker(frame, "lines_of_sight", 0, Marker.LINE_LIST, (0.003, 0, 0), ColorRGBA(0, 1, 0, 1))
    for i, p in enumerate(points):
        mask = active_lines[i] if i < len(active_lines) else p[4]
        directions = lines[p[0]] if p[0] < len(lines) else []
        for j, d in enumerate(directions):
            a = Point(*p[1:4])
            b = Point(p[1] + LINE_LENGTH_M * d[0], p[2] + LINE_LENGTH_M * d[1], p[3] + LINE_LENGTH_M * d[2])
            on = bool(mask >> j & 1) if j < 32 else True
            sight.points += [a, b]
            sight.colors += [ColorRGBA(0, 1, 0, 1) if on else ColorRGBA(1, 0, 0, 1)] * 2
    out.markers.append(sight)
    return out


def frustum_points(pose, frustum):
    """The 12 edges of a camera's frustum (camera looking along its x axis) as point pairs."""
    tx, ty = math.tan(math.radians(frustum["fovx_deg"]) / 2), math.tan(math.radians(frustum["fovy_deg"]) / 2)
    corners = [[Point(*to_world(pose, (d, sy * d * tx, sz * d * ty))) for sy, sz in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
               for d in (frustum["ncp_m"], frustum["fcp_m"])]
    edges = []
    for k in range(4):
        edges += [corners[0][k], corners[0][(k + 1) % 4], corners[1][k], corners[1][(k + 1) % 4],
                  corners[0][k], corners[1][k]]
    return edges


def view_markers(frame, view, cameras, frustum):
    out = MarkerArray(markers=[Marker(action=Marker.DELETEALL)])
    arrow = marker(frame, "next_best_view", 0, Marker.ARROW, (0.4, 0.04, 0.04), ColorRGBA(1, 0.6, 0, 1))
    arrow.pose = pose_to_msg(view)
    out.markers.append(arrow)
    if frustum:
        for i, camera in enumerate(cameras):
            f = marker(frame, "frustums", i, Marker.LINE_LIST, (0.01, 0, 0), ColorRGBA(1, 0.6, 0, 1))
            f.points = frustum_points(camera, frustum)
            out.markers.append(f)
    return out


def box_of(corners):
    """The centre and size of an object type's bounding box (its 8 corners, object frame)."""
    if not corners:
        return (0.0, 0.0, 0.0), (OBJECT_SIZE_M,) * 3
    lo = [min(c[k] for c in corners) for k in range(3)]
    hi = [max(c[k] for c in corners) for k in range(3)]
    return tuple((a + b) / 2 for a, b in zip(lo, hi)), tuple(max(b - a, 0.005) for a, b in zip(lo, hi))


def found_markers(frame, objects, boxes):
    """Each found object as its type's box (`boxes`: type -> corners) and a label above it."""
    out = MarkerArray(markers=[Marker(action=Marker.DELETEALL)])
    for i, o in enumerate(objects):
        centre, size = box_of(boxes.get(o["type"]))
        box = marker(frame, "found", i, Marker.CUBE, size, type_color(o["type"]))
        box.pose = pose_to_msg(o["pose"])
        box.pose.position.x, box.pose.position.y, box.pose.position.z = to_world(o["pose"], centre)
        label = marker(frame, "labels", i, Marker.TEXT_VIEW_FACING, (0, 0, 0.05), ColorRGBA(1, 1, 1, 1))
        label.pose = pose_to_msg(o["pose"])
        label.pose.position.z += max(size) / 2 + 0.05
        label.text = "%s %s" % (o["type"], o.get("id", ""))
        out.markers += [box, label]
    return out


def scene_markers(frame, confidences, at):
    text = marker(frame, "scenes", 0, Marker.TEXT_VIEW_FACING, (0, 0, 0.06), ColorRGBA(1, 1, 1, 1))
    text.pose.position.x, text.pose.position.y, text.pose.position.z = at[0], at[1], at[2] + 0.3
    text.text = "\n".join("%s %.2f" % (c, v) for c, v in sorted(confidences.items()))
    return MarkerArray(markers=[text])


class SessionMonitor:
    def __init__(self):
        self.server = Server(rospy.get_param("~server_url", "http://127.0.0.1:8080"))
        self.frame = rospy.get_param("~frame", "map")
        self.poll_s = float(rospy.get_param("~poll_s", 0.2))
        self.session_id = rospy.get_param("~session_id", "")
        pub = lambda name, kind: rospy.Publisher("~" + name, kind, queue_size=100, latch=True)
        self.events = pub("events", SessionEvent)
        self.predictions, self.view = pub("predictions", MarkerArray), pub("view", MarkerArray)
        self.found, self.scenes = pub("found", MarkerArray), pub("scenes", MarkerArray)
        self.tf = tf2_ros.TransformBroadcaster()
        self.after, self.frustum, self.robot_at, self.cloud = 0, None, (0.0, 0.0, 0.0), None
        self.boxes = {}  # object type -> its bounding box corners (the server's object types)
        rospy.Subscriber(rospy.get_param("~feedback_topic", "/search_scenes/feedback"), SearchScenesActionFeedback,
                         self.on_feedback)

    def on_feedback(self, msg):
        if msg.feedback.session_id and msg.feedback.session_id != self.session_id:
            self.session_id, self.after = msg.feedback.session_id, 0

    def spin(self):
        while not rospy.is_shutdown():
            sid = self.session_id
            if sid:
                try:
                    events, after, _ = self.server.events(sid, self.after)
                    for e in events:
                        self.show(sid, e)
                    self.after = max(self.after, after)
                except (ServerError, OSError) as e:
                    rospy.logwarn_throttle(10, "session_monitor: %s" % e)
            rospy.sleep(self.poll_s)

    def show(self, sid, e):
        d = e.get("details", {})
        msg = SessionEvent(session_id=sid, id=e["id"], kind=e["kind"], from_state=e.get("from_state", ""),
                           to_state=e.get("to_state", ""), message=e.get("message", ""),
                           details_json=json.dumps(d, separators=(",", ":")))
        msg.header.stamp, msg.header.frame_id = rospy.Time.now(), self.frame
        self.events.publish(msg)
        if "frustum" in d:
            self.frustum = d["frustum"]
        if "view" in d:
            self.robot_at = tuple(d["view"]["position"])
        if e["kind"] == "prediction" and "cloud" in d:
            self.cloud = d["cloud"]
            self.predictions.publish(cloud_markers(self.frame, self.cloud, []))
        elif e["kind"] == "view" and "planned" in d and "view" in d:
            self.view.publish(view_markers(self.frame, d["view"], d.get("cameras", []), self.frustum))
            if self.cloud and "active_lines" in d:  # the lines the planned view leaves active
                self.predictions.publish(cloud_markers(self.frame, self.cloud, d["active_lines"]))
        elif e["kind"] == "detection":
            self.show_found(self.server.session(sid)["found_objects"])
        elif e["kind"] == "recognition" and "confidences" in d:
            self.scenes.publish(scene_markers(self.frame, d["confidences"], self.robot_at))

    def box_corners(self, name):
        if name not in self.boxes:
            try:
                self.boxes[name] = self.server.call("GET", "/v1/object-types/" + urllib.parse.quote(name, safe=""))[
                    "bounding_box"]
            except (ServerError, OSError, KeyError):
                self.boxes[name] = None  # a box of OBJECT_SIZE_M
        return self.boxes[name]

    def show_found(self, objects):
        boxes = {o["type"]: self.box_corners(o["type"]) for o in objects}
        self.found.publish(found_markers(self.frame, objects, boxes))
        now = rospy.Time.now()
        for o in objects:
            t = TransformStamped()
            t.header.stamp, t.header.frame_id = now, self.frame
            t.child_frame_id = "asr/%s/%s" % (o["type"], o.get("id", "") or "0")
            p = pose_to_msg(o["pose"])
            t.transform.translation.x, t.transform.translation.y, t.transform.translation.z = (
                p.position.x, p.position.y, p.position.z)
            t.transform.rotation = p.orientation
            self.tf.sendTransform(t)


def main():
    rospy.init_node("session_monitor")
    monitor = SessionMonitor()
    print("session_monitor: ready", flush=True)
    monitor.spin()
