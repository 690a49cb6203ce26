#!/usr/bin/python3
"""An independent contract check: the pinned Prism proxy (@stoplight/prism-cli, --errors) in
front of a live server on the demo data, replaying the README walkthrough, the Python client's
tests and error cases through it. Prism answers 500 "VIOLATIONS" for any answer of the server
that its spec does not allow: the check fails on one. It first proves that it can fail: Prism on
a deliberately broken copy of the spec must catch the server. Binary (SQLite) imports go around
the proxy (Prism re-encodes binary bodies).

  prism_check.py --server BUILD/bin/asr-server --source SOURCE_DIR
"""
import argparse
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for(log, marker, proc, timeout=60):
    end = time.time() + timeout
    while time.time() < end:
        with open(log, errors="replace") as f:
            if marker in f.read():
                return
        if proc.poll() is not None:
            raise SystemExit("exited early: %s\n%s" % (proc.args, open(log).read()[-2000:]))
        time.sleep(0.1)
    raise SystemExit("no '%s' from %s" % (marker, proc.args))


def call(url, method="GET", body=None, headers=None):
    data = body.encode() if isinstance(body, str) else body
    req = urllib.request.Request(url, data=data, method=method, headers=headers or {})
    try:
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.status, r.read().decode(errors="replace")
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode(errors="replace")


def response_violations(text):
    try:
        p = json.loads(text)
    except ValueError:
        return []
    if not isinstance(p, dict) or "prism/errors#VIOLATIONS" not in str(p.get("type", "")):
        return []
    return [v for v in p.get("validation", []) if v.get("location", [""])[0] == "response"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--source", required=True)
    args = ap.parse_args()
    src = args.source
    prism = os.path.join(src, "tests/contract/node_modules/.bin/prism")
    tmp = tempfile.mkdtemp(prefix="asr-prism-")
    db = os.path.join(tmp, "demo.sqlite")
    subprocess.run([args.server, "seed", "--db", db, os.path.join(src, "data/demo-data.txt")], check=True,
                   stdout=subprocess.DEVNULL)
    procs = []

    def spawn(cmd, name):
        log = os.path.join(tmp, name + ".log")
        with open(log, "w") as out:
            procs.append(subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, cwd=src))
        return procs[-1], log

    failures = []
    try:
        port = free_port()
        p, log = spawn([args.server, "serve", "--db", db, "--port", str(port), "--access-log", "off"], "server")
        wait_for(log, "listening on", p)
        server = "http://127.0.0.1:%d" % port

        # The check can fail: a broken copy of the spec (/livez must answer a field it does not).
        broken = os.path.join(tmp, "spec")
        os.makedirs(broken)
        shutil.copy(os.path.join(src, "api_spec/robot-protocol.yaml"), broken)
        spec = open(os.path.join(src, "api_spec/openapi.yaml")).read()
        spec = spec.replace("                $ref: '#/components/schemas/Status'\n              example: {status: ok}",
                            "                type: object\n                required: [never_sent]\n"
                            "              example: {status: ok}", 1)
        open(os.path.join(broken, "openapi.yaml"), "w").write(spec)
        bport = free_port()
        bp, blog = spawn([prism, "proxy", os.path.join(broken, "openapi.yaml"), server, "--errors",
                          "--port", str(bport), "--host", "127.0.0.1"], "prism-broken")
        wait_for(blog, "Prism is listening", bp)
        status, text = call("http://127.0.0.1:%d/livez" % bport)
        if not response_violations(text):
            failures.append("Prism on a broken spec did not catch /livez: %s %s" % (status, text[:200]))
        bp.terminate()

        pport = free_port()
        pp, plog = spawn([prism, "proxy", os.path.join(src, "api_spec/openapi.yaml"), server, "--errors",
                          "--port", str(pport), "--host", "127.0.0.1"], "prism")
        wait_for(plog, "Prism is listening", pp)
        proxy = "http://127.0.0.1:%d" % pport

        # 1. The README walkthrough.
        env = dict(os.environ, ASR=proxy, ASR_UPLOAD=server)
        w = subprocess.run([os.path.join(src, "clients/curl/walkthrough.sh"), proxy], env=env,
                           capture_output=True, text=True, timeout=600)
        if w.returncode != 0 or '"outcome":"found_all_required_scenes"' not in w.stdout:
            failures.append("the walkthrough through Prism: rc %d\n%s" % (w.returncode, (w.stdout + w.stderr)[-1500:]))
        # 2. The Python client's tests.
        env = dict(os.environ, ASR_SERVER=proxy, ASR_UPLOAD_SERVER=server)
        t = subprocess.run([sys.executable, "-m", "unittest", "test_client.ClientTest"], env=env,
                           cwd=os.path.join(src, "clients/python/tests"), capture_output=True, text=True, timeout=900)
        if t.returncode != 0:
            failures.append("the Python client's tests through Prism:\n" + t.stderr[-2500:])
        # 3. Error answers (requests the spec allows, that the server refuses).
        j = {"Content-Type": "application/json"}
        cases = [
            ("GET", "/v1/scene-categories/no_such_category", None, {}),
            ("POST", "/v1/scene-categories", '{"name":"Gedeck_Schrank_2"}', j),
            ("POST", "/v1/scene-categories/Gedeck_Schrank_2/demonstrations",
             '{"snapshots":[{"objects":[{"type":"Cup","pose":{"position":[0,0,0],"orientation":[0,0,0,0]}}]}]}', j),
            ("GET", "/v1/sessions/s-000000000000", None, {}),
            ("DELETE", "/v1/object-types/Cup", None, {"If-Match": '"0000000000000000"'}),
            ("GET", "/v1/object-types?limit=5000", None, {}),
            ("POST", "/v1/recognize", '{"objects":[{"type":"Cup","pose":{"position":[0,0,0],"orientation":[1,0,0,0]}}],'
                                      '"categories":["no_such_category"]}', j),
        ]
        for method, path, body, headers in cases:
            status, text = call(proxy + path, method, body, headers)
            bad = response_violations(text)
            if bad or status < 400:
                failures.append("%s %s -> %d: %s" % (method, path, status, json.dumps(bad)[:400] if bad else text[:200]))
        with open(plog, errors="replace") as f:
            log_text = f.read()
        violations = log_text.count("prism/errors#VIOLATIONS")
        print("prism: %d requests proxied, %d answers not allowed by the spec"
              % (log_text.count("Request received"), violations))
        if violations:
            failures.append("Prism's log names %d violations:\n%s" % (violations, "\n".join(
                l for l in log_text.splitlines() if "VIOLATIONS" in l or "✖" in l)[:3000]))
    finally:
        for p in procs:
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()
    for f in failures:
        print("FAILED: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
