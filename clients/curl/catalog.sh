#!/usr/bin/env bash
# Walks through the catalog endpoints against a running server (make run).
# Usage: clients/curl/catalog.sh [BASE_URL]
set -euo pipefail
BASE=${1:-http://127.0.0.1:8080}
J='Content-Type: application/json'
say() { printf '\n# %s\n' "$*"; }

say "health"; curl -s "$BASE/livez"; echo
say "categories"; curl -s "$BASE/v1/scene-categories"; echo
say "create a category"
curl -s -X POST "$BASE/v1/scene-categories" -H "$J" -d '{"name":"curl_demo","description":"from catalog.sh"}'; echo
say "add a demonstration"
curl -s -X POST "$BASE/v1/scene-categories/curl_demo/demonstrations" -H "$J" -d '{
  "snapshots":[{"objects":[{"type":"Cup","id":"1","pose":{"position":[0,0,0.8],"orientation":[1,0,0,0]}}]}]}'; echo
say "list its demonstrations"; curl -s "$BASE/v1/scene-categories/curl_demo/demonstrations"; echo
say "object type with default lines of sight"
curl -s -X PUT "$BASE/v1/object-types/Cup" -H "$J" -d '{"detection_seconds":3.0}'; echo
say "environment"
curl -s -X PUT "$BASE/v1/environments/curl_room" -H "$J" -d '{
  "occupancy_grid":{"resolution":0.5,"origin":[0,0],"width":2,"height":2,"cells":[0,0,100,-1]},
  "objects":[{"type":"Cup","id":"1","pose":{"position":[0.2,0.3,0.8],"orientation":[1,0,0,0]}}]}'; echo
say "a bad request"
curl -s -X POST "$BASE/v1/scene-categories" -H "$J" -d '{"name":"bad_sub1"}'; echo
say "clean up"
curl -s -o /dev/null -w '%{http_code}\n' -X DELETE "$BASE/v1/scene-categories/curl_demo"
curl -s -o /dev/null -w '%{http_code}\n' -X DELETE "$BASE/v1/environments/curl_room"
