"""search_scenes: the asr_ros/SearchScenes action, each goal an ASR session on the server.

Parameters (private): ~server_url (default http://127.0.0.1:8080), ~robot (the session's
`robot` object; default an http robot at ~robot_url, default http://127.0.0.1:8091),
~poll_s (how often the session's events are read, default 0.2).
A goal creates and runs a session; each batch of its events publishes feedback; the session's
end is the result (succeeded for found_all_required_scenes and found_all_objects, aborted
otherwise; a request the server refuses aborts with outcome "rejected" and its problem as
reason; a server that stops answering for MAX_ERRORS polls, with "server_unreachable").
Cancelling the goal cancels the session and waits for its end.
"""
import actionlib
import rospy

from asr_ros.conversions import found_objects, scene_confidences
from asr_ros.msg import SearchScenesAction, SearchScenesFeedback, SearchScenesResult
from asr_ros.server_api import Server, ServerError

SUCCESSES = ("found_all_required_scenes", "found_all_objects")
MAX_ERRORS = 25  # polls in a row the server may fail before the goal is aborted


def session_request(goal, robot):
    request = {"environment": goal.environment, "robot": robot}
    if goal.categories:
        request["categories"] = list(goal.categories)
    if goal.required_scenes:
        request["required_scenes"] = [{"categories": list(r.categories), "min_confidence": r.min_confidence}
                                      for r in goal.required_scenes]
    limits = {}
    if goal.max_views:
        limits["max_views"] = goal.max_views
    if goal.max_robot_seconds > 0:
        limits["max_robot_seconds"] = goal.max_robot_seconds
    if limits:
        request["limits"] = limits
    if goal.seed:
        request["seed"] = goal.seed
    return request


def result_of(session):
    r = SearchScenesResult()
    r.session_id = session["id"]
    r.outcome = session.get("outcome") or ""
    r.reason = session.get("reason") or ""
    r.views = session["statistics"]["views"]
    r.robot_seconds = session["statistics"]["robot_seconds"]
    r.scenes = scene_confidences(session)
    r.found_objects = found_objects(session["found_objects"])
    return r


class SearchScenesServer:
    def __init__(self):
        self.server = Server(rospy.get_param("~server_url", "http://127.0.0.1:8080"))
        self.robot = rospy.get_param("~robot", {"adapter": "http",
                                                "url": rospy.get_param("~robot_url", "http://127.0.0.1:8091")})
        self.poll_s = float(rospy.get_param("~poll_s", 0.2))
        self.action = actionlib.SimpleActionServer("search_scenes", SearchScenesAction, execute_cb=self.execute,
                                                   auto_start=False)
        self.action.start()

    def execute(self, goal):
        try:
            session = self.server.create_session(session_request(goal, self.robot))
            self.server.run_session(session["id"])
        except (ServerError, OSError) as e:
            self.action.set_aborted(SearchScenesResult(outcome="rejected", reason=str(e)), str(e))
            return
        sid = session["id"]
        rospy.loginfo("search_scenes: session %s", sid)
        try:
            if not self.follow(sid):
                self.server.cancel_session(sid)
                self.action.set_preempted(result_of(self.wait_for_end(sid)), "cancelled")
                return
            result = result_of(self.wait_for_end(sid))
        except (ServerError, OSError) as e:  # the server went away for longer than MAX_ERRORS polls
            self.action.set_aborted(SearchScenesResult(session_id=sid, outcome="server_unreachable", reason=str(e)),
                                    "the server did not answer: %s" % e)
            return
        if result.outcome in SUCCESSES:
            self.action.set_succeeded(result, result.outcome)
        else:
            self.action.set_aborted(result, "%s %s" % (result.outcome, result.reason))

    def follow(self, sid):
        """Feedback after each batch of the session's events until it ends (True) or the goal is
        cancelled (False). A server that does not answer is asked again, up to MAX_ERRORS times
        in a row."""
        after, errors = 0, 0
        while not rospy.is_shutdown():
            if self.action.is_preempt_requested():
                return False
            try:
                events, after, finished = self.server.events(sid, after)
                if events:
                    self.publish_feedback(self.server.session(sid), events[-1])
                errors = 0
            except (ServerError, OSError):
                errors += 1
                if errors >= MAX_ERRORS:
                    raise
                finished = False
            if finished:
                return True
            rospy.sleep(self.poll_s)
        return False

    def wait_for_end(self, sid):
        while True:
            session = self.server.session(sid)
            if not session["running"] and session.get("outcome") is not None:
                return session
            rospy.sleep(self.poll_s)

    def publish_feedback(self, session, last_event):
        f = SearchScenesFeedback()
        f.session_id = session["id"]
        f.state = session["state"]
        f.message = "%s: %s" % (last_event["kind"], last_event.get("message", ""))
        f.views = session["statistics"]["views"]
        f.scenes = scene_confidences(session)
        f.found_objects = found_objects(session["found_objects"])
        self.action.publish_feedback(f)


def main():
    rospy.init_node("search_scenes")
    SearchScenesServer()
    print("search_scenes: ready", flush=True)
    rospy.spin()
