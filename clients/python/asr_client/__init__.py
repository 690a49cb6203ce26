"""asr_client: a Python client of the ASR server's HTTP/JSON API (api_spec/openapi.yaml).

Standard library only (Python >= 3.9). Every error answer of the server (RFC 9457
problem+json) is raised as `ProblemError` with its `status`, `detail` and `pointer` (the JSON
pointer of the bad field). Lists are followed page by page (`iter_*`), session events come as
a stream that reconnects with Last-Event-ID (`iter_events`).

    from asr_client import Client
    asr = Client("http://127.0.0.1:8080")
    print([c["name"] for c in asr.list_categories()])
"""
import json
import os
import time
import urllib.error
import urllib.parse
import urllib.request
from typing import Any, Dict, Iterator, List, Optional

__all__ = ["Client", "ProblemError", "ConnectionFailed"]
__version__ = "0.1.0"

Json = Dict[str, Any]


class ProblemError(Exception):
    """The server said no: an RFC 9457 problem."""

    def __init__(self, status: int, problem: Json):
        self.status = status
        self.problem = problem
        self.title = problem.get("title", "")
        self.detail = problem.get("detail", "")
        self.pointer = problem.get("pointer")
        self.type = problem.get("type", "")
        where = " (at %s)" % self.pointer if self.pointer else ""
        super().__init__("%d %s: %s%s" % (status, self.title, self.detail, where))


class ConnectionFailed(Exception):
    """No answer from the server."""


def _q(segment: str) -> str:
    return urllib.parse.quote(segment, safe="")


class Client:
    def __init__(self, base_url: Optional[str] = None, timeout: float = 60.0, upload_url: Optional[str] = None,
                 token: Optional[str] = None):
        self.base_url = (base_url or os.environ.get("ASR_SERVER") or "http://127.0.0.1:8080").rstrip("/")
        self.timeout = timeout
        # An API token (docs/API.md "Authentication"), sent as Authorization: Bearer ($ASR_TOKEN).
        self.token = token or os.environ.get("ASR_TOKEN") or None
        # Binary uploads (SQLite imports) may take another way to the server than JSON calls,
        # e.g. around a proxy that re-encodes bodies ($ASR_UPLOAD_SERVER).
        self.upload_url = (upload_url or os.environ.get("ASR_UPLOAD_SERVER") or self.base_url).rstrip("/")

    # ---- transport
    def request(self, method: str, path: str, body: Any = None, *, data: Optional[bytes] = None,
                content_type: Optional[str] = None, query: Optional[Json] = None,
                headers: Optional[Dict[str, str]] = None, raw: bool = False,
                base: Optional[str] = None) -> Any:
        """One request; the decoded JSON answer (None for 204; bytes with raw=True)."""
        url = (base or self.base_url) + path
        if query:
            url += "?" + urllib.parse.urlencode({k: v for k, v in query.items() if v is not None})
        h = {"Accept": "application/json"}
        if self.token:
            h["Authorization"] = "Bearer " + self.token
        if body is not None:
            data = json.dumps(body).encode()
            content_type = content_type or "application/json"
        if content_type:
            h["Content-Type"] = content_type
        h.update(headers or {})
        req = urllib.request.Request(url, data=data, method=method, headers=h)
        try:
            with urllib.request.urlopen(req, timeout=self.timeout) as r:
                payload = r.read()
                if raw:
                    return payload
                return json.loads(payload) if payload else None
        except urllib.error.HTTPError as e:
            payload = e.read()
            try:
                problem = json.loads(payload)
            except ValueError:
                problem = {"title": e.reason, "detail": payload.decode(errors="replace")[:500]}
            raise ProblemError(e.code, problem) from None
        except (urllib.error.URLError, OSError) as e:
            raise ConnectionFailed("%s %s: %s" % (method, url, getattr(e, "reason", e))) from None

    def _pages(self, path: str, field: str, page_size: int = 100, query: str = "") -> Iterator[Json]:
        """Every item of a list, following its `next` links."""
        target: Optional[str] = path + "?limit=%d" % page_size + query
        while target:
            page = self.request("GET", target)
            yield from page[field]
            target = page.get("next")

    # ---- system
    def livez(self) -> Json:
        return self.request("GET", "/livez")

    def openapi(self) -> str:
        return self.request("GET", "/v1/openapi.yaml", raw=True, headers={"Accept": "application/yaml"}).decode()

    # ---- object types
    def list_object_types(self) -> List[Json]:
        return list(self._pages("/v1/object-types", "object_types"))

    def get_object_type(self, name: str) -> Json:
        return self.request("GET", "/v1/object-types/" + _q(name))

    def put_object_type(self, name: str, fields: Json) -> Json:
        return self.request("PUT", "/v1/object-types/" + _q(name), fields)

    def patch_object_type(self, name: str, fields: Json) -> Json:
        return self.request("PATCH", "/v1/object-types/" + _q(name), fields, content_type="application/merge-patch+json")

    def delete_object_type(self, name: str) -> None:
        self.request("DELETE", "/v1/object-types/" + _q(name))

    # ---- scene categories, demonstrations, models
    def list_categories(self) -> List[Json]:
        return list(self._pages("/v1/scene-categories", "scene_categories"))

    def create_category(self, name: str, description: str = "") -> Json:
        return self.request("POST", "/v1/scene-categories", {"name": name, "description": description})

    def get_category(self, name: str) -> Json:
        return self.request("GET", "/v1/scene-categories/" + _q(name))

    def delete_category(self, name: str) -> None:
        self.request("DELETE", "/v1/scene-categories/" + _q(name))

    def add_demonstration(self, category: str, snapshots: List[Json]) -> Json:
        return self.request("POST", "/v1/scene-categories/%s/demonstrations" % _q(category), {"snapshots": snapshots})

    def list_demonstrations(self, category: str) -> List[Json]:
        return list(self._pages("/v1/scene-categories/%s/demonstrations" % _q(category), "demonstrations"))

    def get_demonstration(self, category: str, demo_id: int) -> Json:
        return self.request("GET", "/v1/scene-categories/%s/demonstrations/%d" % (_q(category), demo_id))

    def learn(self, category: str, **parameters: Any) -> Json:
        """Learns (replaces) the category's ISM tree from its demonstrations."""
        return self.request("POST", "/v1/scene-categories/%s/model" % _q(category), parameters or None)

    def learn_job(self, category: str, **parameters: Any) -> Json:
        """Queues learning by relation-topology optimisation (trainer combinatorial): the job."""
        return self.request("POST", "/v1/scene-categories/%s/model" % _q(category),
                            dict(parameters, trainer="combinatorial"))

    def get_job(self, job_id: str) -> Json:
        return self.request("GET", "/v1/jobs/%s" % _q(job_id))

    def list_jobs(self, limit: int = 100) -> List[Json]:
        return self.request("GET", "/v1/jobs?limit=%d" % limit)["jobs"]

    def cancel_job(self, job_id: str) -> Json:
        return self.request("POST", "/v1/jobs/%s/cancel" % _q(job_id), {})

    def iter_job(self, job_id: str) -> Iterator[Json]:
        """The job as it changes (server-sent events), ending once it has ended; a lost
        connection is opened again (each event is the whole job, so nothing is missed)."""
        while True:
            try:
                for kind, data in self._sse("/v1/jobs/%s/events" % _q(job_id), {}):
                    if kind == "end":
                        return
                    if kind == "job":
                        yield json.loads(data)
                return
            except (ConnectionError, TimeoutError, urllib.error.URLError):
                time.sleep(0.5)

    def wait_job(self, job_id: str, on_progress: Optional[Any] = None) -> Json:
        """Follows the job to its end (calling on_progress(job) on every change); the ended job."""
        for job in self.iter_job(job_id):
            if on_progress:
                on_progress(job)
        return self.get_job(job_id)

    def get_model(self, category: str) -> Json:
        return self.request("GET", "/v1/scene-categories/%s/model" % _q(category))

    # ---- recognition, prediction, next best view
    def recognize(self, objects: List[Json], categories: Optional[List[str]] = None, **options: Any) -> Json:
        body = dict(options, objects=objects)
        if categories is not None:
            body["categories"] = categories
        return self.request("POST", "/v1/recognize", body)

    def predict(self, request: Json) -> Json:
        return self.request("POST", "/v1/predict", request)

    def next_best_view(self, request: Json) -> Json:
        return self.request("POST", "/v1/next-best-view", request)

    def invalidate(self, request: Json) -> Json:
        return self.request("POST", "/v1/next-best-view/invalidate", request)

    # ---- environments and imports
    def list_environments(self) -> List[Json]:
        return list(self._pages("/v1/environments", "environments"))

    def get_environment(self, name: str, cells: bool = False) -> Json:
        return self.request("GET", "/v1/environments/" + _q(name), query={"cells": "true" if cells else "false"})

    def import_file(self, path: str, *, environment: Optional[str] = None, replace: bool = False,
                    offset: Optional[List[float]] = None, idempotency_key: Optional[str] = None) -> Json:
        """Uploads an asr-ros file (ISM database, world XML, bounding boxes, lines of sight)."""
        with open(path, "rb") as f:
            data = f.read()
        lower = path.lower()
        if lower.endswith((".sqlite", ".db", ".sqlite3")):
            ctype = "application/vnd.sqlite3"
        elif lower.endswith(".xml"):
            ctype = "application/xml"
        else:
            ctype = "text/plain"
        query = {"environment": environment, "replace": "true" if replace else None,
                 "offset": ",".join(map(str, offset)) if offset else None}
        if lower.endswith(".nv.txt"):
            query["type"] = os.path.basename(path)[: -len(".nv.txt")]
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key else None
        base = self.upload_url if ctype == "application/vnd.sqlite3" else None
        return self.request("POST", "/v1/imports", data=data, content_type=ctype, query=query, headers=headers,
                            base=base)

    # ---- sessions
    def create_session(self, request: Json, idempotency_key: Optional[str] = None) -> Json:
        headers = {"Idempotency-Key": idempotency_key} if idempotency_key else None
        return self.request("POST", "/v1/sessions", request, headers=headers)

    def get_session(self, session_id: str) -> Json:
        return self.request("GET", "/v1/sessions/" + _q(session_id))

    def list_sessions(self, order: str = "newest") -> List[Json]:
        """Every session, the newest first (order="oldest" for the oldest first)."""
        return list(self._pages("/v1/sessions", "sessions", query="&order=" + _q(order)))

    def step_session(self, session_id: str) -> Json:
        return self.request("POST", "/v1/sessions/%s/step" % _q(session_id))

    def run_session(self, session_id: str) -> Json:
        return self.request("POST", "/v1/sessions/%s/run" % _q(session_id))

    def cancel_session(self, session_id: str) -> Json:
        return self.request("POST", "/v1/sessions/%s/cancel" % _q(session_id))

    def delete_session(self, session_id: str) -> None:
        self.request("DELETE", "/v1/sessions/" + _q(session_id))

    def post_robot_result(self, session_id: str, command_id: str, result: Json) -> Json:
        return self.request("POST", "/v1/sessions/%s/robot-results" % _q(session_id),
                            {"command_id": command_id, "result": result})

    def wait_session(self, session_id: str, poll_s: float = 0.2, timeout_s: float = 3600) -> Json:
        """Polls until the session has an outcome and no step is running."""
        end = time.monotonic() + timeout_s
        while True:
            s = self.get_session(session_id)
            if s["outcome"] is not None and not s["running"]:
                return s
            if time.monotonic() > end:
                raise TimeoutError("session %s still going after %s s" % (session_id, timeout_s))
            time.sleep(poll_s)

    def _sse(self, path: str, headers: Dict[str, str]) -> Iterator[Any]:
        """(event kind, data) of a text/event-stream response; ("heartbeat", "") for comments.
        Raises ProblemError for an error answer, ConnectionError & co. when the stream breaks."""
        h = dict(headers, Accept="text/event-stream")
        if self.token:
            h["Authorization"] = "Bearer " + self.token
        req = urllib.request.Request(self.base_url + path, headers=h)
        try:
            with urllib.request.urlopen(req, timeout=max(self.timeout, 60)) as r:
                kind, data = None, []
                for raw in r:
                    line = raw.decode().rstrip("\n")
                    if line.startswith("event: "):
                        kind = line[len("event: "):]
                    elif line.startswith("data: "):
                        data.append(line[len("data: "):])
                    elif line.startswith(":"):
                        yield "heartbeat", ""
                    elif line == "" and data:
                        yield kind, "\n".join(data)
                        kind, data = None, []
        except urllib.error.HTTPError as e:
            raise ProblemError(e.code, json.loads(e.read() or b"{}")) from None

    def iter_events(self, session_id: str, after: int = 0, until_finished: bool = True) -> Iterator[Json]:
        """The session's events as server-sent events, from after `after`, as they happen: the
        server holds the response open and ends it with an `end` event once the session will add
        no more. A lost connection is resumed with Last-Event-ID (nothing is missed or repeated).
        With until_finished=False, stops at the first quiet heartbeat instead of waiting."""
        last = after
        while True:
            try:
                for kind, data in self._sse("/v1/sessions/%s/events" % _q(session_id), {"Last-Event-ID": str(last)}):
                    if kind == "heartbeat":
                        if not until_finished:
                            return  # nothing new right now
                        continue
                    if kind == "end":
                        return
                    event = json.loads(data)
                    last = event["id"]
                    yield event
            except (ConnectionError, TimeoutError, urllib.error.URLError):
                time.sleep(0.5)  # the server went away: resume after the last event received
