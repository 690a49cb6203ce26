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


def found_objects(objects):
    """The server's found objects (type, id, pose, confidence) as DetectedObject messages."""
    return [DetectedObject(type=o["type"], instance_id=o.get("id", ""), pose=pose_to_msg(o["pose"]),
                           confidence=float(o.get("confidence", 1.0))) for o in objects]


def scene_confidences(session):
    """The best confidence of each category so far (the session's `instances`)."""
    return [SceneConfidence(category=name, confidence=float(i.get("confidence", 0.0)))
            for name, i in sorted((session.get("instances") or {}).items())]
