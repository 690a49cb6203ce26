"""Shared by the ROS 1 tests: a catkin workspace with the asr_ros package, built with Debian's
catkin in a temporary folder, and the environment its devel space sets up; checks that collect
their failures; free loopback ports."""
import os
import random
import signal
import socket
import subprocess
import time

DEBIAN_PATH = "/usr/sbin:/usr/bin:/sbin:/bin"  # Debian's python3, the one that sees catkin_pkg


def build_workspace(source, root):
    """Builds clients/ros1/asr_ros of `source` in root/ws; returns the devel space's environment."""
    ws = os.path.join(root, "ws")
    os.makedirs(os.path.join(ws, "src"))
    os.symlink(os.path.join(source, "clients/ros1/asr_ros"), os.path.join(ws, "src/asr_ros"))
    env = dict(os.environ, PATH=DEBIAN_PATH, PWD=ws)
    with open(os.path.join(root, "catkin_make.log"), "w") as log:
        subprocess.run(["catkin_make", "-C", ws, "-DPYTHON_EXECUTABLE=/usr/bin/python3", "-DCATKIN_ENABLE_TESTING=OFF"],
                       cwd=ws, env=env, stdout=log, stderr=subprocess.STDOUT, check=True, timeout=600)
    out = subprocess.run(["bash", "-c", "source devel/setup.bash && env -0"], cwd=ws, env=env,
                         stdout=subprocess.PIPE, check=True).stdout
    devel = dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)
    devel["PATH"] = DEBIAN_PATH
    return ws, devel


failures = []


def check(cond, what):
    """Records a failed check (the test goes on, and reports them all at its end)."""
    if not cond:
        failures.append(what)
        print("FAILED: " + what, flush=True)


def free_port():
    """A port free now, below the kernel's ephemeral range: a port the kernel hands out for
    port 0 may be handed out again before our child binds it — roslaunch's own XML-RPC server
    once took the port chosen for sim-robot. Ports under the range are never handed out so."""
    with open("/proc/sys/net/ipv4/ip_local_port_range") as f:
        ephemeral_low = int(f.read().split()[0])
    pick = random.SystemRandom()
    for _ in range(200):
        port = pick.randrange(max(1024, ephemeral_low - 12000), ephemeral_low)
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
            return port
    raise RuntimeError("no free port below %d" % ephemeral_low)


class Processes:
    """Children of a test, each writing to a log file of its own in `folder` (never to a pipe
    that nobody reads: a full pipe would block it); stopped in reverse order of their start."""

    def __init__(self, folder, env):
        self.folder, self.env, self.procs = folder, env, []

    def spawn(self, cmd):
        log = os.path.join(self.folder, "process-%d.log" % len(self.procs))
        with open(log, "w") as out:
            p = subprocess.Popen(cmd, env=self.env, stdout=out, stderr=subprocess.STDOUT)
        p.log = log
        self.procs.append(p)
        return p

    def stop(self, timeout_s=20):
        for p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in self.procs:
            try:
                p.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                p.kill()

    def finish(self, name):
        """The test's exit status: 0 without failures; else 1, after what each process said."""
        if not failures:
            print("%s: ok" % name)
            return 0
        for p in self.procs:
            with open(p.log, errors="replace") as f:
                print("---- %s\n%s" % (" ".join(map(str, p.args[:3])), f.read()[-3000:]))
        print("%d failures" % len(failures))
        return 1


def started(proc, marker, timeout=30):
    """Waits for the line of a child's log holding `marker` ("listening on HOST:PORT", ...);
    returns the port it names, if any. Children write to log files, never to a pipe that
    nobody reads (a full pipe would block them)."""
    end = time.time() + timeout
    while time.time() < end:
        with open(proc.log) as f:
            for line in f:
                if marker in line and line.endswith("\n"):  # a whole line, not one being written
                    tail = line.strip().rsplit(":", 1)[-1]
                    return int(tail) if tail.isdigit() else None
        if proc.poll() is not None:
            with open(proc.log, errors="replace") as f:
                said = f.read()[-3000:]
            raise RuntimeError("a process exited early: %s; its log ends:\n%s" % (proc.args, said))
        time.sleep(0.05)
    raise RuntimeError("no '%s' from %s" % (marker, proc.args))


def subscribed(recorder, topic, timeout_s):
    """Waits until a `rosbag record` child of `recorder` is connected to every publisher of
    `topic`. Registering at the master is not enough (a fixed sleep neither, on a loaded host):
    each publisher connects to a new subscriber afterwards, and what it publishes before is lost
    to it. The publishers' bus info (XML-RPC getBusInfo) lists their connections."""
    import xmlrpc.client

    import rosgraph
    master = rosgraph.Master("/test_waiter")
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        if recorder.poll() is not None:
            raise RuntimeError("rosbag record ended early (see %s)" % recorder.log)
        try:
            publishers, subscribers, _ = master.getSystemState()
            recorders = [n for t, nodes in subscribers if t == topic for n in nodes if n.startswith("/record")]
            sources = [n for t, nodes in publishers if t == topic for n in nodes]
            connected = bool(recorders) and bool(sources)
            for node in sources:
                code, _, info = xmlrpc.client.ServerProxy(master.lookupNode(node)).getBusInfo("/test_waiter")
                connected = connected and code == 1 and any(
                    c[4] == topic and c[1] in recorders for c in info)
            if connected:
                return
        except Exception:  # the master or a node is still starting
            pass
        time.sleep(0.2)
    raise RuntimeError("rosbag record did not connect to %s within %d s" % (topic, timeout_s))


def stop_recording(recorder, bag_path, timeout_s):
    """Stops `rosbag record` as Ctrl-C would and waits for its bag. The rosbag wrapper passes
    SIGINT on to its `record` child and exits at once; the child closes the bag afterwards
    (renaming `.bag.active` to `.bag`), so the wrapper's exit alone does not mean the bag is there."""
    recorder.send_signal(signal.SIGINT)
    recorder.wait(timeout=timeout_s)
    deadline = time.time() + timeout_s
    while not os.path.exists(bag_path) or os.path.exists(bag_path + ".active"):
        if time.time() > deadline:
            raise RuntimeError("no %s %d s after rosbag record was stopped" % (bag_path, timeout_s))
        time.sleep(0.1)
