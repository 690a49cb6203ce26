#!/usr/bin/env bash
# `make demo`: against a running `make run` server, creates an ASR session in the story_1 world
# with the simulated MILD, runs it and prints its progress until it ends.
set -euo pipefail
BASE=${1:-http://127.0.0.1:8080}
if ! curl -sf "$BASE/livez" > /dev/null; then
  echo "make demo: no server at $BASE — start it with 'make run' in another terminal" >&2
  exit 1
fi
body='{"environment":"story_1",
  "categories":["Gedeck_Ende","gedeck","Gedeck_Schrank_2","Spuelkorb_3"],
  "robot":{"adapter":"sim","start":{"x":-1.1,"y":-0.34,"theta":1.9199,"pan":0,"tilt":-0.6109}},
  "required_scenes":[{"categories":["Gedeck_Ende","gedeck","Gedeck_Schrank_2","Spuelkorb_3"],"min_confidence":0.85}],
  "rater":"simple","limits":{"max_views":100},"seed":1}'
echo "# create:  curl -s -X POST $BASE/v1/sessions -H 'Content-Type: application/json' -d '<body>'"
id=$(curl -sf -X POST "$BASE/v1/sessions" -H 'Content-Type: application/json' -d "$body" |
     python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
echo "# session $id"
echo "# watch:   curl -s $BASE/v1/sessions/$id"
echo "# events:  curl -s -N -H 'Accept: text/event-stream' $BASE/v1/sessions/$id/events"
curl -sf -X POST "$BASE/v1/sessions/$id/run" > /dev/null
while :; do
  line=$(curl -sf "$BASE/v1/sessions/$id" | python3 "$(dirname "$0")/demo_progress.py")
  echo "$line" | head -1
  if echo "$line" | grep -q DONE; then break; fi
  sleep 0.5
done
