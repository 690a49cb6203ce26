"""The few calls of the ASR server's HTTP API the ROS nodes make (urllib, JSON)."""
import json
import urllib.error
import urllib.parse
import urllib.request


class ServerError(Exception):
    """A problem answer of the server: its status and problem+json body."""

    def __init__(self, status, problem):
        where = " " + problem["pointer"] if problem.get("pointer") else ""
        super().__init__("%s%s: %s" % (status, where, problem.get("detail", problem)))
        self.status, self.problem = status, problem


class Server:
    def __init__(self, url, timeout_s=30.0):
        self.url, self.timeout_s = url.rstrip("/"), timeout_s

    def call(self, method, path, body=None):
        data = None if body is None else json.dumps(body).encode()
        req = urllib.request.Request(self.url + path, method=method, data=data,
                                     headers={"Content-Type": "application/json", "Accept": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=self.timeout_s) as r:
                return json.loads(r.read() or b"{}")
        except urllib.error.HTTPError as e:
            try:
                problem = json.loads(e.read() or b"{}")
            except ValueError:
                problem = {"detail": str(e)}
            raise ServerError(e.code, problem)

    def create_session(self, request):
        return self.call("POST", "/v1/sessions", request)

    def run_session(self, sid):
        return self.call("POST", "/v1/sessions/%s/run" % urllib.parse.quote(sid))

    def session(self, sid):
        return self.call("GET", "/v1/sessions/%s" % urllib.parse.quote(sid))

    def cancel_session(self, sid):
        return self.call("POST", "/v1/sessions/%s/cancel" % urllib.parse.quote(sid))

    def events(self, sid, after=0):
        """A page of the session's events after `after`: (events, next_after, finished)."""
        page = self.call("GET", "/v1/sessions/%s/events?after=%d" % (urllib.parse.quote(sid), after))
        return page["events"], page["next_after"], page["finished"]
