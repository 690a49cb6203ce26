"""The benches' server: seeds a database with the demo manifest in `tmp`, serves it on a free
loopback port, and returns (process, port) once its whole "listening on" line is written."""
import os
import subprocess
import time


def start_server(server, manifest, tmp, extra=(), launcher=()):
    db = os.path.join(tmp, "bench.sqlite")
    subprocess.run([server, "seed", "--db", db, manifest], check=True, stdout=subprocess.DEVNULL)
    log = open(os.path.join(tmp, "server.log"), "w+")
    proc = subprocess.Popen([*launcher, server, "serve", "--db", db, "--port", "0", "--access-log", "off", *extra],
                            stdout=log, stderr=subprocess.STDOUT)
    for _ in range(400):
        log.seek(0)
        for line in log:
            if line.startswith("listening on ") and line.endswith("\n"):  # a whole line
                return proc, int(line.strip().rsplit(":", 1)[1])
        time.sleep(0.05)
    raise SystemExit("the server did not start")
