"""robot_bridge: serves the ASR robot protocol (api_spec/robot-protocol.yaml) for a ROS 1 robot.

The ASR server's `http` adapter calls this node; the node maps each call onto ROS:

  GET  /capabilities  the `~capabilities` parameter (MILD's numbers by default)
  GET  /state         tf map -> base frame (x, y, yaw) and the PTU's sensor_msgs/JointState
  POST /move          a move_base goal (actionlib) for the base, then a JointState command for
                      the PTU, waiting until the PTU state is within tolerance; a goal where the
                      base stands (1 mm, 0.001 rad) only points the PTU
  POST /detect        an asr_ros/DetectionRequest (request id, types, the camera poses from tf
                      when ~frames/cameras names them) to the detector; the asr_ros/DetectionResult
                      with that request id is the answer (poses in its header.frame_id)
  POST /stop          cancels the move_base goals and holds the PTU where it is

Names of topics, the action and frames are private parameters (config/bridge.yaml holds the
defaults); the URL it serves is set as ~url once it listens.
Quaternions: ROS messages hold x, y, z, w; the protocol writes [w, x, y, z]. This node reorders.
"""
import argparse
import json
import math
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import actionlib
import rospy
import tf2_ros
from actionlib_msgs.msg import GoalStatus
from geometry_msgs.msg import Pose
from move_base_msgs.msg import MoveBaseAction, MoveBaseGoal
from sensor_msgs.msg import JointState

from asr_ros.msg import DetectionRequest, DetectionResult

MILD_CAPABILITIES = {
    "protocol_version": 1,
    "name": "mild-ros1",
    "robot": {
        "pan_min_rad": math.radians(-20), "pan_max_rad": math.radians(20),
        "tilt_min_rad": math.radians(-45), "tilt_max_rad": math.radians(25),
        "head_height_m": 1.41, "stereo_baseline_m": 0.153,
        "camera_forward_m": 0.0, "camera_up_m": 0.0,
        "pan_axis_offset_m": [0.0, 0.0], "view_distance_m": 0.95,
    },
    "frustum": {"fovx_rad": math.radians(30), "fovy_rad": math.radians(20), "ncp_m": 0.4, "fcp_m": 1.5},
    "speeds": {"base_m_s": 0.35, "base_rad_s": 1.0, "ptu_rad_s": 1.0},
    "detectable_types": [],
}

DEFAULTS = {
    "listen": {"host": "127.0.0.1", "port": 8091},
    "frames": {"map": "map", "base": "base_link", "cameras": []},
    "move_base": {"action": "move_base", "timeout_s": 120.0},
    "ptu": {"command_topic": "/ptu/command", "state_topic": "/ptu/state",
            "pan_joint": "ptu_pan", "tilt_joint": "ptu_tilt",
            "tolerance_rad": 0.005, "timeout_s": 15.0},
    "detection": {"request_topic": "/asr/detect/request", "result_topic": "/asr/detect/result",
                  "timeout_s": 30.0},
    "capabilities": MILD_CAPABILITIES,
}


class ProtocolError(Exception):
    """A request the protocol does not allow: 400/422 with the field's JSON pointer."""

    def __init__(self, status, pointer, detail):
        super().__init__(detail)
        self.status, self.pointer, self.detail = status, pointer, detail


class RobotFailure(Exception):
    """ROS did not do what was asked: a problem of the given status and type."""

    def __init__(self, status, kind, detail, extra=None):
        super().__init__(detail)
        self.status, self.kind, self.detail, self.extra = status, kind, detail, extra or {}


def merged(defaults, given):
    out = dict(defaults)
    for key, value in (given or {}).items():
        out[key] = merged(defaults[key], value) if isinstance(defaults.get(key), dict) and isinstance(value, dict) else value
    return out


def number(obj, key, pointer, default=None):
    if key not in obj:
        if default is None:
            raise ProtocolError(422, pointer + "/" + key, "required field is missing")
        return default
    v = obj[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ProtocolError(422, pointer + "/" + key, "must be a finite number")
    return float(v)


def read_configuration(obj, pointer):
    if not isinstance(obj, dict):
        raise ProtocolError(422, pointer, "must be an object")
    for key in obj:
        if key not in ("x", "y", "theta", "pan", "tilt"):
            raise ProtocolError(422, pointer + "/" + key, "unknown field")
    return {"x": number(obj, "x", pointer), "y": number(obj, "y", pointer),
            "theta": number(obj, "theta", pointer), "pan": number(obj, "pan", pointer, 0.0),
            "tilt": number(obj, "tilt", pointer, 0.0)}


def yaw_of(q):  # q: ROS (x, y, z, w)
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def quaternion_multiply(a, b):  # both (w, x, y, z)
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def rotate(q, v):  # q (w, x, y, z), v (x, y, z)
    w, x, y, z = quaternion_multiply(quaternion_multiply(q, (0.0,) + tuple(v)), (q[0], -q[1], -q[2], -q[3]))
    return (x, y, z)


class Operation:
    """A move in a thread of its own: answered 202 when it outlasts its request."""

    def __init__(self, op_id, work):
        self.id, self.done, self.status, self.body = op_id, threading.Event(), None, None

        def run():
            try:
                self.status, self.body = 200, work()
            except RobotFailure as e:
                body = {"type": e.kind, "title": "robot bridge", "status": e.status, "detail": e.detail}
                body.update(e.extra)
                self.status, self.body = e.status, body
            except Exception as e:
                self.status, self.body = 500, {"type": "urn:asr:robot:internal", "title": "robot bridge",
                                               "status": 500, "detail": str(e)}
            self.done.set()

        threading.Thread(target=run, daemon=True).start()

    def resource(self):
        if not self.done.is_set():
            return {"id": self.id, "status": "running"}
        if self.status == 200:
            return {"id": self.id, "status": "succeeded", "result": self.body}
        return {"id": self.id, "status": "failed", "problem": self.body}


class Bridge:
    """The ROS side: move_base, the PTU, the detector and tf."""

    def __init__(self, config):
        self.config = config
        self.lock = threading.Lock()  # one request at a time
        self.robot_lock = threading.Lock()  # one motion at a time (moves run in operations)
        self.ptu = None  # (pan, tilt) from the last JointState
        self.ptu_event = threading.Condition()
        self.detections = None
        self.detect_event = threading.Condition()
        self.request_counter = 0
        self.answers = {}  # Idempotency-Key -> (status, content type, body, headers)
        self.answer_order = []
        self.operations = {}  # id -> Operation (moves that outlast their request)
        self.tf_buffer = tf2_ros.Buffer()
        self.tf_listener = tf2_ros.TransformListener(self.tf_buffer)
        ptu = config["ptu"]
        self.ptu_command = rospy.Publisher(ptu["command_topic"], JointState, queue_size=1, latch=True)
        rospy.Subscriber(ptu["state_topic"], JointState, self.on_ptu_state)
        det = config["detection"]
        self.detect_request = rospy.Publisher(det["request_topic"], DetectionRequest, queue_size=1)
        rospy.Subscriber(det["result_topic"], DetectionResult, self.on_detections)
        self.move_base = actionlib.SimpleActionClient(config["move_base"]["action"], MoveBaseAction)

    # ---- ROS callbacks
    def on_ptu_state(self, msg):
        names = list(msg.name)
        ptu = self.config["ptu"]
        try:
            pan = msg.position[names.index(ptu["pan_joint"])]
            tilt = msg.position[names.index(ptu["tilt_joint"])]
        except ValueError:
            return
        with self.ptu_event:
            self.ptu = (pan, tilt)
            self.ptu_event.notify_all()

    def on_detections(self, msg):
        with self.detect_event:
            if msg.request_id == self.request_counter:  # an answer to an earlier request is late
                self.detections = msg
                self.detect_event.notify_all()

    # ---- robot state
    def base_pose(self, after=None):
        """x, y, yaw of the base from the latest transform; with `after`, from one stamped no
        earlier than that time (after a move: where it ended, not where tf last saw it)."""
        frames = self.config["frames"]
        deadline = time.monotonic() + 2.0
        while True:
            try:
                t = self.tf_buffer.lookup_transform(frames["map"], frames["base"], rospy.Time(0), rospy.Duration(2.0))
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException) as e:
                raise RobotFailure(503, "urn:asr:robot:no-pose", "no transform %s -> %s: %s" % (frames["map"], frames["base"], e))
            if after is None or t.header.stamp >= after or time.monotonic() > deadline:
                break
            time.sleep(0.01)
        tr = t.transform.translation
        return tr.x, tr.y, yaw_of(t.transform.rotation)

    def ptu_angles(self, timeout_s=2.0):
        with self.ptu_event:
            if self.ptu is None:
                self.ptu_event.wait_for(lambda: self.ptu is not None, timeout=timeout_s)
            if self.ptu is None:
                raise RobotFailure(503, "urn:asr:robot:no-ptu-state",
                                   "no sensor_msgs/JointState on " + self.config["ptu"]["state_topic"])
            return self.ptu

    def configuration(self, after=None):
        x, y, theta = self.base_pose(after)
        pan, tilt = self.ptu_angles()
        return {"x": x, "y": y, "theta": theta, "pan": pan, "tilt": tilt}

    # ---- commands
    def move(self, goal):
        start = time.monotonic()
        frames = self.config["frames"]
        # A goal where the base stands turns only the head (the server aims the head again after
        # a base that stopped off its goal): no move_base goal, which might creep the base.
        x, y, theta = self.base_pose()
        turn = math.atan2(math.sin(goal["theta"] - theta), math.cos(goal["theta"] - theta))
        if math.hypot(goal["x"] - x, goal["y"] - y) < 1e-3 and abs(turn) < 1e-3:
            self.point_ptu(goal["pan"], goal["tilt"])
            return {"reached": True, "configuration": self.configuration(after=rospy.Time.now()),
                    "seconds": time.monotonic() - start}
        if not self.move_base.wait_for_server(rospy.Duration(5.0)):
            raise RobotFailure(503, "urn:asr:robot:no-move-base", "no move_base action server")
        g = MoveBaseGoal()
        g.target_pose.header.frame_id = frames["map"]
        g.target_pose.header.stamp = rospy.Time.now()
        g.target_pose.pose.position.x = goal["x"]
        g.target_pose.pose.position.y = goal["y"]
        g.target_pose.pose.orientation.z = math.sin(goal["theta"] / 2.0)  # ROS order: x, y, z, w
        g.target_pose.pose.orientation.w = math.cos(goal["theta"] / 2.0)
        self.move_base.send_goal(g)
        if not self.move_base.wait_for_result(rospy.Duration(self.config["move_base"]["timeout_s"])):
            self.move_base.cancel_all_goals()
            raise RobotFailure(503, "urn:asr:robot:move-timeout", "move_base did not end in time")
        if self.move_base.get_state() != GoalStatus.SUCCEEDED:
            here = self.configuration()
            raise RobotFailure(422, "urn:asr:robot:unreachable",
                               "move_base could not reach the goal (state %d)" % self.move_base.get_state(),
                               {"reached": False, "configuration": here, "seconds": time.monotonic() - start})
        self.point_ptu(goal["pan"], goal["tilt"])
        return {"reached": True, "configuration": self.configuration(after=rospy.Time.now()),
                "seconds": time.monotonic() - start}

    def point_ptu(self, pan, tilt):
        ptu = self.config["ptu"]
        cmd = JointState()
        cmd.header.stamp = rospy.Time.now()
        cmd.name = [ptu["pan_joint"], ptu["tilt_joint"]]
        cmd.position = [pan, tilt]
        self.ptu_command.publish(cmd)
        tol = ptu["tolerance_rad"]

        def there():
            return self.ptu is not None and abs(self.ptu[0] - pan) <= tol and abs(self.ptu[1] - tilt) <= tol

        with self.ptu_event:
            if not self.ptu_event.wait_for(there, timeout=ptu["timeout_s"]):
                raise RobotFailure(503, "urn:asr:robot:ptu-timeout", "the PTU did not reach (%.3f, %.3f)" % (pan, tilt))

    def detect(self, types):
        start = time.monotonic()
        self.request_counter += 1
        deadline = start + self.config["detection"]["timeout_s"]
        while self.detect_request.get_num_connections() == 0 and time.monotonic() < deadline:
            time.sleep(0.01)  # a message published before the detector subscribed is lost
        request = DetectionRequest(request_id=self.request_counter, types=types)
        request.header.stamp = rospy.Time.now()
        request.header.frame_id = self.config["frames"]["map"]
        request.camera_views = self.camera_views()
        with self.detect_event:
            self.detections = None
            self.detect_request.publish(request)
            if not self.detect_event.wait_for(lambda: self.detections is not None,
                                              timeout=self.config["detection"]["timeout_s"]):
                raise RobotFailure(503, "urn:asr:robot:detector-failure", "no answer on " + self.config["detection"]["result_topic"])
            result = self.detections
        objects = []
        for o in result.objects:
            if o.type not in types:
                continue
            objects.append({"type": o.type, "id": o.instance_id,
                            "pose": self.in_map(result.header.frame_id, o.pose),
                            "confidence": min(1.0, max(0.0, o.confidence))})
        return {"objects": objects, "seconds": time.monotonic() - start}

    def camera_views(self):
        """The poses of the frames ~frames/cameras names, in the map frame, from tf."""
        views = []
        for frame in self.config["frames"]["cameras"]:
            try:
                t = self.tf_buffer.lookup_transform(self.config["frames"]["map"], frame, rospy.Time(0),
                                                    rospy.Duration(0.5)).transform
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
                return []
            view = Pose()
            view.position.x, view.position.y, view.position.z = t.translation.x, t.translation.y, t.translation.z
            view.orientation = t.rotation
            views.append(view)
        return views

    def in_map(self, frame, pose):
        """A ROS pose in `frame` as a protocol pose in the map frame ([w, x, y, z])."""
        p = (pose.position.x, pose.position.y, pose.position.z)
        q = (pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z)
        map_frame = self.config["frames"]["map"]
        if frame and frame != map_frame:
            t = self.tf_buffer.lookup_transform(map_frame, frame, rospy.Time(0), rospy.Duration(2.0)).transform
            tq = (t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z)
            r = rotate(tq, p)
            p = (r[0] + t.translation.x, r[1] + t.translation.y, r[2] + t.translation.z)
            q = quaternion_multiply(tq, q)
        return {"position": list(p), "orientation": list(q)}

    def stop(self):
        self.move_base.cancel_all_goals()
        if self.ptu is not None:
            self.point_ptu(*self.ptu)
        return {"stopped": True, "configuration": self.configuration()}


def make_handler(bridge):
    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def log_message(self, fmt, *args):  # quiet; rospy logs what matters
            pass

        def answer(self, status, body, content_type="application/json", headers=()):
            data = json.dumps(body).encode()
            self.send_response(status)
            self.send_header("Content-Type", content_type)
            self.send_header("Content-Length", str(len(data)))
            for k, v in headers:
                self.send_header(k, v)
            self.end_headers()
            self.wfile.write(data)
            return status, content_type, body, tuple(headers)

        def problem(self, status, kind, detail, pointer=None, extra=None):
            body = {"type": kind, "title": "robot bridge", "status": status, "detail": detail}
            if pointer is not None:
                body["pointer"] = pointer
            body.update(extra or {})
            return self.answer(status, body, "application/problem+json")

        def body(self):
            length = int(self.headers.get("Content-Length") or 0)
            if length > 1 << 20:
                raise ProtocolError(413, "", "body too large")
            raw = self.rfile.read(length) if length else b""
            try:
                value = json.loads(raw or b"{}")
            except ValueError as e:
                raise ProtocolError(400, "", "malformed JSON: %s" % e)
            if not isinstance(value, dict):
                raise ProtocolError(422, "/", "must be an object")
            return value

        def run(self, action):
            try:
                status, body = action()
                self.answer(status, body)
            except ProtocolError as e:
                self.problem(e.status, "urn:asr:robot:invalid", e.detail, e.pointer)
            except RobotFailure as e:
                self.problem(e.status, e.kind, e.detail, None, e.extra)
            except Exception as e:  # the node keeps serving whatever one call did
                rospy.logerr("robot_bridge: %s %s failed: %r", self.command, self.path, e)
                self.problem(500, "urn:asr:robot:internal", str(e))

        def idempotent(self, action):
            key = self.headers.get("Idempotency-Key")
            if key and key in bridge.answers:
                status, content_type, body, headers = bridge.answers[key]
                self.answer(status, body, content_type, headers)
                return
            with bridge.lock:
                try:
                    status, body, *headers = action()
                    stored = self.answer(status, body, "application/json", headers[0] if headers else ())
                except ProtocolError as e:
                    self.problem(e.status, "urn:asr:robot:invalid", e.detail, e.pointer)
                    return
                except RobotFailure as e:
                    stored = self.problem(e.status, e.kind, e.detail, None, e.extra)
                    if e.status >= 500:
                        return  # not stored: a retry may succeed
                except Exception as e:
                    rospy.logerr("robot_bridge: %s %s failed: %r", self.command, self.path, e)
                    self.problem(500, "urn:asr:robot:internal", str(e))
                    return
                if key:
                    bridge.answers[key] = stored
                    bridge.answer_order.append(key)
                    if len(bridge.answer_order) > 1000:
                        bridge.answers.pop(bridge.answer_order.pop(0), None)

        def do_GET(self):
            if self.path == "/capabilities":
                self.run(lambda: (200, bridge.config["capabilities"]))
            elif self.path.startswith("/operations/"):
                op = bridge.operations.get(self.path[len("/operations/"):])
                if op is None:
                    self.problem(404, "urn:asr:robot:not-found", "no operation at '%s'" % self.path)
                else:
                    self.answer(200, op.resource())
            elif self.path == "/state":
                self.run(lambda: (200, {"configuration": bridge.configuration(),
                                        "timestamp": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}))
            else:
                self.problem(404, "urn:asr:robot:not-found", "no resource at '%s'" % self.path)

        def do_POST(self):
            try:
                body = self.body()  # read first: the connection may carry the next request
            except ProtocolError as e:
                self.problem(e.status, "urn:asr:robot:invalid", e.detail, e.pointer)
                return
            if self.path == "/move":
                def move():
                    for key in body:
                        if key != "goal":
                            raise ProtocolError(422, "/" + key, "unknown field")
                    if "goal" not in body:
                        raise ProtocolError(422, "/goal", "required field is missing")
                    goal = read_configuration(body["goal"], "/goal")
                    bridge.request_counter += 1
                    def work():
                        with bridge.robot_lock:
                            return bridge.move(goal)
                    op = Operation("op-%d" % bridge.request_counter, work)
                    bridge.operations[op.id] = op
                    if op.done.wait(1.0):  # quick: answer it; else poll it at Location
                        if op.status != 200:
                            raise RobotFailure(op.status, op.body["type"], op.body["detail"],
                                               {k: v for k, v in op.body.items() if k not in ("type", "title", "status", "detail")})
                        return 200, op.body
                    return 202, op.resource(), (("Location", "/operations/" + op.id),)
                self.idempotent(move)
            elif self.path == "/detect":
                def detect():
                    types = body.get("types")
                    if not isinstance(types, list) or not all(isinstance(t, str) for t in types):
                        raise ProtocolError(422, "/types", "must be an array of strings")
                    return 200, bridge.detect(types)
                self.idempotent(detect)
            elif self.path == "/stop":
                self.run(lambda: (200, bridge.stop()))
            else:
                self.problem(404, "urn:asr:robot:not-found", "no resource at '%s'" % self.path)

    return Handler


def read_config():
    """The private parameters over the defaults; --port overrides ~listen/port."""
    parser = argparse.ArgumentParser(description="serves the ASR robot protocol for a ROS 1 robot")
    parser.add_argument("--port", type=int, help="overrides ~listen/port (0 picks a free port)")
    args, _ = parser.parse_known_args(rospy.myargv()[1:])
    config = merged(DEFAULTS, rospy.get_param("~", {}))
    if args.port is not None:
        config["listen"]["port"] = args.port
    return config


def main():
    rospy.init_node("robot_bridge", disable_signals=True)
    config = read_config()
    bridge = Bridge(config)
    server = ThreadingHTTPServer((config["listen"]["host"], int(config["listen"]["port"])), make_handler(bridge))
    host, port = server.server_address[:2]
    rospy.set_param("~url", "http://%s:%d" % (host, port))
    print("robot_bridge: listening on %s:%d" % (host, port), flush=True)
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
        rospy.signal_shutdown("stopped")
