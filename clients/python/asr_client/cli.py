"""asrctl: the ASR server from the command line.

  asrctl [--server URL] [--json] import FILE... [--environment NAME] [--replace] [--offset X,Y,Z]
  asrctl learn CATEGORY
  asrctl recognize FILE.json        (a /v1/recognize body)
  asrctl predict FILE.json          (a /v1/predict body)
  asrctl nbv FILE.json              (a /v1/next-best-view body)
  asrctl session create FILE.json   (a /v1/sessions body; prints the id)
  asrctl session run ID [--watch]   (starts it; --watch follows it to its outcome)
  asrctl session watch ID           (a live progress line until the outcome)
  asrctl session show ID
  asrctl session cancel ID          (exit 1 if it had ended already: nothing was cancelled)
  asrctl session list               (newest first, with environment and outcome)
  asrctl categories | environments  (the scene categories, the environments)

--server, --token and --json go before or after the command. --server defaults to
$ASR_SERVER, else http://127.0.0.1:8080. Exit codes: 0 success, 1 the server said no (its
problem is printed), a watched session did not succeed or a cancel found it ended, 2 usage.
"""
import os
import argparse
import json
import sys
from typing import Any, List, Optional

from . import Client, ConnectionFailed, ProblemError

SUCCESS = ("found_all_objects", "found_all_required_scenes")


def _load(path: str) -> Any:
    try:
        with (sys.stdin if path == "-" else open(path)) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise SystemExit(_usage_error("cannot read %s: %s" % (path, e)))


def _usage_error(message: str) -> int:
    print("asrctl: " + message, file=sys.stderr)
    return 2


def _print(args: argparse.Namespace, value: Any, text: Optional[str] = None) -> None:
    if args.json or text is None:
        print(json.dumps(value, indent=None if args.json else 2))
    else:
        print(text)


def _progress_line(s: Any) -> str:
    best = sorted(((v.get("confidence", 0.0), k) for k, v in s.get("instances", {}).items()), reverse=True)[:3]
    conf = " ".join("%s=%.2f" % (k, c) for c, k in best)
    return "%-24s views %3d  found %2d  %s" % (s["state"], s["statistics"]["views"], len(s["found_objects"]), conf)


def _watch(client: Client, args: argparse.Namespace, session_id: str) -> int:
    tty = sys.stdout.isatty() and not args.json
    s = client.get_session(session_id)
    for _ in client.iter_events(session_id, 0):
        if tty:
            s = client.get_session(session_id)
            sys.stdout.write("\r" + _progress_line(s)[:110].ljust(110))
            sys.stdout.flush()
    s = client.wait_session(session_id)
    if tty:
        sys.stdout.write("\n")
    summary = {"id": s["id"], "outcome": s["outcome"], "reason": s["reason"], "views": s["statistics"]["views"],
               "robot_seconds": s["statistics"]["robot_seconds"], "found": len(s["found_objects"])}
    _print(args, summary, "%s: %s%s after %d views, %d objects found" % (
        s["id"], s["outcome"], " (%s)" % s["reason"] if s["reason"] else "", summary["views"], summary["found"]))
    return 0 if s["outcome"] in SUCCESS else 1


def _job_line(job: Any) -> str:
    p = job.get("progress", {})
    line = "%-9s %-8s" % (job["state"], p.get("phase", ""))
    if "evaluated" in p:
        cap = max(1, p.get("max_evaluations", 1))
        bar = int(20 * min(1.0, p["evaluated"] / cap))
        line += " [%s%s] %d topologies" % ("#" * bar, "." * (20 - bar), p["evaluated"])
        if p.get("best_cost") is not None:
            line += ", best cost %.3f" % p["best_cost"]
    if "elapsed_s" in p:
        line += ", %.0f s" % p["elapsed_s"]
    return line


def _follow_job(client: Client, args: argparse.Namespace, job_id: str) -> int:
    tty = sys.stdout.isatty() and not args.json

    def show(job: Any) -> None:
        if tty:
            sys.stdout.write("\r" + ("%s: %s" % (job_id, _job_line(job)))[:110].ljust(110))
            sys.stdout.flush()

    job = client.wait_job(job_id, show)
    if tty:
        sys.stdout.write("\n")
    result = job.get("result") or {}
    text = "%s: %s" % (job_id, job["state"])
    if job["state"] == "succeeded":
        text += ", %s: %s ISMs, %s relations" % (job["category"], result.get("ism_count"), result.get("relation_count"))
    elif job.get("error"):
        text += " (%s)" % job["error"].get("detail", "")
    _print(args, job, text)
    return 0 if job["state"] == "succeeded" else 1


def _job(client: Client, args: argparse.Namespace) -> int:
    if args.action == "list":
        jobs = client.list_jobs()
        _print(args, jobs, "\n".join("%s %-12s %s" % (j["id"], j["category"], _job_line(j)) for j in jobs))
        return 0
    if not args.target:
        return _usage_error("job %s needs the job id" % args.action)
    if args.action == "watch":
        return _follow_job(client, args, args.target)
    job = client.cancel_job(args.target) if args.action == "cancel" else client.get_job(args.target)
    _print(args, job, "%s: %s" % (job["id"], _job_line(job)))
    return 0


def _session(client: Client, args: argparse.Namespace) -> int:
    if args.action == "list":
        return _session_list(client, args)
    if not args.target:
        return _usage_error("session %s needs %s" % (args.action, "FILE.json" if args.action == "create" else "the session id"))
    if args.action == "create":
        s = client.create_session(_load(args.target))
        _print(args, s, s["id"])
    elif args.action == "run":
        client.run_session(args.target)
        if args.watch:
            return _watch(client, args, args.target)
        _print(args, {"id": args.target, "running": True}, "%s: running" % args.target)
    elif args.action == "watch":
        return _watch(client, args, args.target)
    elif args.action == "show":
        s = client.get_session(args.target)
        _print(args, s, _progress_line(s) + ("  -> %s" % s["outcome"] if s["outcome"] else ""))
    elif args.action == "cancel":
        return _cancel(client, args)
    return 0


def _cancel(client: Client, args: argparse.Namespace) -> int:
    before = client.get_session(args.target)
    if before["outcome"] is not None and not before["running"]:
        _print(args, before, "%s: had ended already (%s%s); nothing cancelled" % (
            before["id"], before["outcome"], ", " + before["reason"] if before["reason"] else ""))
        return 1
    s = client.cancel_session(args.target)
    _print(args, s, "%s: cancelled (%s%s)" % (s["id"], s["outcome"], ", " + s["reason"] if s["reason"] else ""))
    return 0


def _lists(client: Client, args: argparse.Namespace) -> int:
    if args.command == "categories":
        items = client.list_categories()
        _print(args, items, "\n".join("%-24s %4d snapshots%s" % (
            c["name"], c.get("snapshot_count", 0), ", model (%s)" % c.get("model_source") if c.get("has_model") else "")
            for c in items))
    else:
        items = client.list_environments()

        def grid(e: Any) -> str:
            g = e.get("occupancy_grid")
            return "map %sx%s" % (g.get("width"), g.get("height")) if g else "no map"
        _print(args, items, "\n".join("%-28s %3d objects, %s" % (e["name"], e.get("object_count", 0), grid(e))
                                       for e in items))
    return 0


def _session_list(client: Client, args: argparse.Namespace) -> int:
    items = client.list_sessions()  # newest first
    _print(args, items, "\n".join("%s  %s  %-24s %-20s %-26s %3d steps" % (
        s["id"], s["created_at"][:19].replace("T", " "), s.get("environment", ""), s["state"],
        s["outcome"] or "-", s["steps"]) for s in items))
    return 0


def _common_options(p: argparse.ArgumentParser, default: Any) -> None:
    """--server, --token, --json: on the top parser and on each command's, so that they go
    before or after the command (a command's parser leaves them unset unless given)."""
    p.add_argument("--server", default=default, help="the server (default $ASR_SERVER or http://127.0.0.1:8080)")
    p.add_argument("--token", default=default, help="an API token (default $ASR_TOKEN)")
    p.add_argument("--json", action="store_true", default=False if default is None else default,
                   help="print JSON for scripts")


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="asrctl", description="The ASR server from the command line.",
                                epilog="Exit codes: 0 success, 1 the server said no, 2 usage.")
    _common_options(p, None)
    common = argparse.ArgumentParser(add_help=False)
    _common_options(common, argparse.SUPPRESS)
    sub = p.add_subparsers(dest="command", required=True)
    real_add = sub.add_parser
    sub.add_parser = lambda *a, **k: real_add(*a, parents=[common], **k)  # type: ignore
    imp = sub.add_parser("import", help="upload asr-ros files")
    imp.add_argument("files", nargs="+")
    imp.add_argument("--environment")
    imp.add_argument("--replace", action="store_true")
    imp.add_argument("--offset", help="X,Y,Z in metres")
    learn = sub.add_parser("learn", help="learn a category's ISM tree")
    learn.add_argument("category")
    learn.add_argument("--optimise", action="store_true",
                       help="by relation-topology optimisation (a job, with a progress bar)")
    learn.add_argument("--seed", type=int, help="--optimise: the seed (same seed, same tree)")
    learn.add_argument("--search", choices=["record_hunt", "hill_climbing", "annealing"])
    job = sub.add_parser("job", help="background jobs")
    job.add_argument("action", choices=["show", "watch", "cancel", "list"])
    job.add_argument("target", nargs="?", help="the job id (not for list)")
    for name in ("recognize", "predict", "nbv"):
        sub.add_parser(name, help="POST the request in FILE.json").add_argument("file")
    sess = sub.add_parser("session", help="ASR sessions")
    sess.add_argument("action", choices=["create", "run", "watch", "show", "cancel", "list"])
    sess.add_argument("target", nargs="?", help="FILE.json for create, else the session id (not for list)")
    sess.add_argument("--watch", action="store_true", help="run: follow it to its outcome")
    sub.add_parser("categories", help="list the scene categories")
    sub.add_parser("environments", help="list the environments")
    return p


def main(argv: Optional[List[str]] = None) -> int:
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return 0 if e.code == 0 else 2
    client = Client(args.server, token=args.token)
    try:
        if args.command == "import":
            offset = None
            if args.offset:
                try:
                    offset = [float(v) for v in args.offset.split(",")]
                except ValueError:
                    return _usage_error("--offset must be X,Y,Z")
                if len(offset) != 3:
                    return _usage_error("--offset must be X,Y,Z")
            for f in args.files:
                r = client.import_file(f, environment=args.environment, replace=args.replace, offset=offset)
                _print(args, r, "%s: %s, categories %s, skipped %s" % (f, r.get("kind"), r.get("categories"), r.get("skipped")))
        elif args.command == "learn":
            if not args.optimise:
                r = client.learn(args.category)
                _print(args, r, "%s: learned, %s ISMs" % (args.category, r.get("ism_count")))
                return 0
            options = {k: v for k, v in (("seed", args.seed), ("search", args.search)) if v is not None}
            return _follow_job(client, args, client.learn_job(args.category, **options)["id"])
        elif args.command == "job":
            return _job(client, args)
        elif args.command == "recognize":
            _print(args, client.request("POST", "/v1/recognize", _load(args.file)))
        elif args.command == "predict":
            _print(args, client.predict(_load(args.file)))
        elif args.command == "nbv":
            _print(args, client.next_best_view(_load(args.file)))
        elif args.command == "session":
            return _session(client, args)
        elif args.command in ("categories", "environments"):
            return _lists(client, args)
        return 0
    except ProblemError as e:
        print("asrctl: the server said no: %s" % e, file=sys.stderr)
        if args.json:
            print(json.dumps(e.problem))
        return 1
    except ConnectionFailed as e:
        print("asrctl: %s" % e, file=sys.stderr)
        return 1
    except SystemExit as e:
        return int(e.code or 0)


def run() -> int:
    """main() for the console script: a reader that stopped reading (`asrctl … | head`) ends the
    output quietly, without a traceback."""
    try:
        code = main()
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # Python's own flush at exit must not fail again
        return 0


if __name__ == "__main__":
    sys.exit(run())
