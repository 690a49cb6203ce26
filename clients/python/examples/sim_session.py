#!/usr/bin/env python3
"""A whole ASR session with the simulated MILD in the cupboard world of the demo data, its
progress printed as it happens. Exits 0 when the session succeeds.

  python3 clients/python/examples/sim_session.py [--server URL] [--seed N]
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from asr_client import Client  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--server")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    asr = Client(args.server)
    session = asr.create_session({
        "environment": "story_1_all_in_schrank",
        "categories": ["Gedeck_Ende", "gedeck", "Gedeck_Schrank_2", "Spuelkorb_3"],
        "required_scenes": [{"category": "Gedeck_Schrank_2", "min_confidence": 0.85}],
        "robot": {"adapter": "sim", "start": {"x": -1.1, "y": -0.34, "theta": 1.92, "pan": 0, "tilt": -0.61}},
        "seed": args.seed})
    asr.run_session(session["id"])
    for event in asr.iter_events(session["id"]):
        if event["kind"] in ("detection", "recognition", "outcome"):
            print("%4d  %-12s %s" % (event["id"], event["kind"], event["message"]), flush=True)
    done = asr.wait_session(session["id"])
    print("%s after %d views, %.0f s of robot time, %d objects found"
          % (done["outcome"], done["statistics"]["views"], done["statistics"]["robot_seconds"],
             len(done["found_objects"])))
    return 0 if done["outcome"] in ("found_all_objects", "found_all_required_scenes") else 1


if __name__ == "__main__":
    sys.exit(main())
