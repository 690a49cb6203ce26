#!/usr/bin/env python3
"""`make demo`: runs an ASR session with the simulated MILD in a bundled world against a running
`make run` server, prints its progress and a summary, and exits 0 only if the session succeeded.

    python3 scripts/demo.py [--server URL] [--world NAME] [--seed N] [--rater simple|apo]

Standard library only. Every world of the demo data has a preset: the categories to decide on,
the predicate the world can satisfy, and a start pose from which the robot can search it.
"""
import argparse
import json
import math
import sys
import time
import urllib.error
import urllib.request

STORY_CATEGORIES = ["Gedeck_Ende", "gedeck", "Gedeck_Schrank_2", "Spuelkorb_3"]
# In front of the lab's table, the PTU tilted down: (x, y, theta, pan, tilt), radians.
LAB_START = {"x": -1.1, "y": -0.34, "theta": math.radians(110), "pan": 0.0,
             "tilt": math.radians(-35)}
# The breakfast worlds were recorded by a camera at the origin (and lifted by the head height on
# import): the robot stands where the camera stood.
ORIGIN_START = {"x": 0.0, "y": 0.0, "theta": 0.0, "pan": 0.0, "tilt": math.radians(-30)}

PRESETS = {
    "story_1_all_in_schrank": {
        "about": "the whole place setting Gedeck_Schrank_2 stands in the cupboard",
        "categories": STORY_CATEGORIES,
        "required_scenes": [{"category": "Gedeck_Schrank_2", "min_confidence": 0.85}],
        "start": LAB_START,
    },
    "story_1": {
        "about": "a place setting on the table, its knife in the dish basket, a second plate "
                 "elsewhere; no category can reach 0.85, so success means finding all 11 objects",
        "categories": STORY_CATEGORIES,
        "required_scenes": [],
        "start": LAB_START,
    },
    "scene_a": {
        "about": "the breakfast scene_a at its demonstrated poses",
        "categories": ["scene_a", "scene_b"],
        "required_scenes": [{"category": "scene_a", "min_confidence": 0.85}],
        "start": ORIGIN_START,
    },
    "scene_b": {
        "about": "the breakfast scene_b at its demonstrated poses",
        "categories": ["scene_a", "scene_b"],
        "required_scenes": [{"category": "scene_b", "min_confidence": 0.85}],
        "start": ORIGIN_START,
    },
}
SUCCESS = {"found_all_objects", "found_all_required_scenes"}


class ServerSaidNo(Exception):
    """A 4xx/5xx answer; carries the problem's title and detail."""


def call(base, method, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(base + path, data=data, method=method,
                                 headers={"Content-Type": "application/json",
                                          "Accept": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return json.load(r)
    except urllib.error.HTTPError as e:
        try:
            p = json.load(e)
            text = "%s %s: %s" % (e.code, p.get("title", ""), p.get("detail", ""))
            if p.get("pointer") is not None:
                text += " (at %s)" % p["pointer"]
        except ValueError:
            text = "%s %s" % (e.code, e.reason)
        raise ServerSaidNo("%s %s -> %s" % (method, path, text)) from None


def session_request(world, preset, seed, rater, max_views):
    body = {"environment": world, "categories": preset["categories"],
            "robot": {"adapter": "sim", "start": preset["start"]}, "seed": seed}
    if preset["required_scenes"]:
        body["required_scenes"] = preset["required_scenes"]
    if rater:
        body["rater"] = rater
    if max_views:
        body["limits"] = {"max_views": max_views}
    return body


def progress_line(s):
    best = sorted(((v["confidence"], c) for c, v in s["instances"].items()), reverse=True)[:3]
    conf = " ".join("%s=%.2f" % (c, v) for v, c in best)
    return "%-24s views %3d  found %2d  robot %6.0f s  %s" % (
        s["state"], s["statistics"]["views"], len(s["found_objects"]),
        s["statistics"]["robot_seconds"], conf)


def distance_to_placement(obj, placements):
    best = None
    for p in placements:
        if p["type"] == obj["type"] and p["id"] == obj["id"]:
            d = math.dist(p["pose"]["position"], obj["pose"]["position"])
            best = d if best is None else min(best, d)
    return best


def print_summary(s, placements):
    ok = s["outcome"] in SUCCESS
    stats = s["statistics"]
    print()
    print("%s: %s%s" % ("SUCCESS" if ok else "FAILED", s["outcome"],
                        " (%s)" % s["reason"] if s["reason"] else ""))
    print("  views %d, robot time %.0f s, driven %.1f m, %d steps" % (
        stats["views"], stats["robot_seconds"], stats["distance_m"], s["steps"]))
    print("  found %d objects (distance to where the world placed them):" %
          len(s["found_objects"]))
    for o in s["found_objects"]:
        d = distance_to_placement(o, placements)
        where = "not placed in this world" if d is None else "%.3f m" % d
        print("    %-18s %-14s %s" % (o["type"], o["id"], where))
    for g in s["required_scenes"]:
        best = g["best"]
        if best is None:
            state = "no instance recognized"
        else:
            state = "best %s at %.3f%s" % (best["category"], best["confidence"],
                                          "" if best["all_found"] else ", objects missing")
        print("  required %s >= %.2f: %s (%s)" % ("|".join(g["categories"]), g["min_confidence"],
                                               "met" if g["met"] else "NOT met", state))
        if not g["met"] and g["confidence_short_by"] > 0:
            print("    short by %.3f in confidence" % g["confidence_short_by"])
    if not ok and s["missing_objects"]:
        print("  still missing: " + ", ".join("%s/%s" % (m["type"], m["id"])
                                             for m in s["missing_objects"]))
    return ok


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--server", default="http://127.0.0.1:8080")
    ap.add_argument("--world", default="story_1_all_in_schrank", choices=sorted(PRESETS))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--rater", choices=["simple", "apo"],
                    help="scene rater (default: the server's)")
    ap.add_argument("--max-views", type=int, help="view limit (default: the server's)")
    args = ap.parse_args()
    base = args.server.rstrip("/")
    preset = PRESETS[args.world]
    try:
        call(base, "GET", "/livez")
    except (urllib.error.URLError, OSError):
        print("make demo: no server at %s; start it with 'make run' in another terminal" % base,
              file=sys.stderr)
        return 1
    try:
        env = call(base, "GET", "/v1/environments/%s?cells=false" % args.world)
        body = session_request(args.world, preset, args.seed, args.rater, args.max_views)
        print("# world %s: %s" % (args.world, preset["about"]))
        print("# create:  curl -s -X POST %s/v1/sessions -H 'Content-Type: application/json' "
              "-d '%s'" % (base, json.dumps(body)))
        s = call(base, "POST", "/v1/sessions", body)
        sid = s["id"]
        print("# watch:   curl -s %s/v1/sessions/%s" % (base, sid))
        print("# events:  curl -s -N -H 'Accept: text/event-stream' %s/v1/sessions/%s/events"
              % (base, sid))
        call(base, "POST", "/v1/sessions/%s/run" % sid)
        after, views, last_line = 0, 0, 0.0
        while True:
            # The events first, then the session: the progress line is never older than the
            # events printed before it.
            page = call(base, "GET", "/v1/sessions/%s/events?after=%d&limit=1000" % (sid, after))
            s = call(base, "GET", "/v1/sessions/" + sid)
            for e in page["events"]:
                after = e["id"]
                views += e["kind"] == "detection"
                if (e["kind"] == "detection" and not e["message"].endswith("found []")) or \
                        e["kind"] in ("recognition", "outcome"):
                    print("  view %3d  %-11s %s" % (views, e["kind"], e["message"][:100]))
            if s["state"] != "FINISHED" and time.monotonic() - last_line > 2.0:
                print(progress_line(s), flush=True)
                last_line = time.monotonic()
            if s["state"] == "FINISHED" and not s["running"] and page["finished"]:
                if not page["events"]:
                    break
                continue  # more pages of events to print
            time.sleep(0.3)
        return 0 if print_summary(s, env["objects"]) else 1
    except ServerSaidNo as e:
        print("make demo: the server said no: %s" % e, file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
