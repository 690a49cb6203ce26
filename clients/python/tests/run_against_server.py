#!/usr/bin/env python3
"""Seeds a database with the demo data, serves it on a free loopback port and runs the client
tests against it (make test).

  run_against_server.py --server BUILD/bin/asr-server --manifest data/demo-data.txt
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

ap = argparse.ArgumentParser()
ap.add_argument("--server", required=True)
ap.add_argument("--manifest", required=True)
args = ap.parse_args()
tmp = tempfile.mkdtemp(prefix="asr-py-")
db = os.path.join(tmp, "demo.sqlite")
subprocess.run([args.server, "seed", "--db", db, args.manifest], check=True, stdout=subprocess.DEVNULL)
log = open(os.path.join(tmp, "server.log"), "w+")
server = subprocess.Popen([args.server, "serve", "--db", db, "--port", "0", "--access-log", "off"],
                          stdout=log, stderr=subprocess.STDOUT)
port = None
for _ in range(200):
    log.seek(0)
    for line in log:
        if line.startswith("listening on ") and line.endswith("\n"):  # a whole line
            port = line.strip().rsplit(":", 1)[1]
    if port:
        break
    time.sleep(0.05)
try:
    if not port:
        sys.exit("the server did not start")
    env = dict(os.environ, ASR_SERVER="http://127.0.0.1:" + port)
    here = os.path.dirname(os.path.abspath(__file__))
    rc = subprocess.run([sys.executable, "-m", "unittest", "-v", "test_client"], cwd=here, env=env).returncode
finally:
    server.terminate()
    server.wait(timeout=30)
sys.exit(rc)
