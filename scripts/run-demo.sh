#!/usr/bin/env bash
# `make run`: creates the database with the bundled demo data if it is missing, then serves.
set -euo pipefail
bin=$1 db=$2 host=$3 port=$4
d=data/asr-ros
map=$d/environment/map_labor_manual_rearranged_anteroom.yaml
if [ ! -f "$db" ]; then
  echo "make run: creating $db with the bundled demo data"
  "$bin" import --db "$db" $d/recordings/breakfast_merge.sqlite $d/recordings/story_1.sqlite \
    $d/worlds/bounding_box_corners.xml
  "$bin" import --db "$db" --environment story_1 $d/worlds/story_1.xml "$map"
  "$bin" import --db "$db" --environment story_1_all_in_schrank $d/worlds/story_1_all_in_schrank.xml "$map"
  "$bin" import --db "$db" --environment scene_a $d/worlds/scene_a_correct.xml
  "$bin" import --db "$db" --environment scene_b $d/worlds/scene_b_correct.xml
fi
echo "make run: serving $db on http://$host:$port (Ctrl-C stops)"
echo "try:  curl -s http://$host:$port/v1/scene-categories"
exec "$bin" serve --db "$db" --host "$host" --port "$port"
