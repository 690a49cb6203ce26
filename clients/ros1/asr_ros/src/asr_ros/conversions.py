"""Poses between the ASR server's JSON (position [x, y, z], orientation [w, x, y, z]) and
geometry_msgs/Pose (orientation x, y, z, w), and the server's objects as asr_ros messages."""
from geometry_msgs.msg import Pose

from asr_ros.msg import DetectedObject, SceneConfidence


def pose_to_msg(pose):
    msg = Pose()
    msg.position.x, msg.position.y, msg.position.z = pose["position"]
    w, x, y, z = pose["orientation"]
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = x, y, z, w
    return msg


def pose_from_msg(msg):
    q = msg.orientation
    return {"position": [msg.position.x, msg.position.y, msg.position.z], "orientation": [q.w, q.x, q.y, q.z]}


def to_world(pose, v):
    """The point v of a frame at `pose` (server JSON) in the pose's frame: rotated, translated."""
    w, x, y, z = pose["orientation"]
    vx, vy, vz = v
    tx, ty, tz = 2 * (y * vz - z * vy), 2 * (z * vx - x * vz), 2 * (x * vy - y * vx)
    px, py, pz = pose["position"]
    return (px + vx + w * tx + (y * tz - z * ty), py + vy + w * ty + (z * tx - x * tz),
            pz + vz + w * tz + (x * ty - y * tx))


def found_objects(objects):
    """The server's found objects (type, id, pose, confidence) as DetectedObject messages."""
    return [DetectedObject(type=o["type"], instance_id=o.get("id", ""), pose=pose_to_msg(o["pose"]),
                           confidence=float(o.get("confidence", 1.0))) for o in objects]


def scene_confidences(session):
    """The best confidence of each category so far (the session's `instances`)."""
    return [SceneConfidence(category=name, confidence=float(i.get("confidence", 0.0)))
            for name, i in sorted((session.get("instances") or {}).items())]
