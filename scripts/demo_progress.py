"""Prints one progress line of an ASR session (the JSON of GET /v1/sessions/{id} on stdin)."""
import json
import sys

s = json.load(sys.stdin)
st = s["statistics"]
best = ", ".join("%s %.2f" % (k, v["confidence"]) for k, v in sorted(s["instances"].items()))
line = "%-24s views %3d  robot %7.0f s  found %2d  [%s]" % (
    s["state"], st["views"], st["robot_seconds"], len(s["found_objects"]), best)
if s["outcome"]:
    line += "  -> %s %s" % (s["outcome"], s["reason"] or "")
print(line)
print("DONE" if s["state"] == "FINISHED" and not s["running"] else "")
