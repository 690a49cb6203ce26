#!/usr/bin/env bash
# docs/images/rviz-demo.png: rviz under Xvfb with the demo's markers. Builds the asr_ros package
# in a temporary workspace, starts a server on the demo data, demo.launch (scene_a) with rviz,
# sends a SearchScenes goal, and grabs the screen once it succeeded. Needs rviz, xvfb and
# imagemagick (apt-get install rviz xvfb imagemagick); not part of make test.
#   scripts/rviz-screenshot.sh BUILD/bin/asr-server [OUT.png]
set -euo pipefail
server=$(realpath "$1")
out=$(realpath -m "${2:-docs/images/rviz-demo.png}")
repo=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; sleep 1; rm -rf "$tmp"' EXIT
export PATH=/usr/bin:/bin ROS_HOME=$tmp ASR_SERVER=$server ROS_MASTER_URI=http://127.0.0.1:11499 DISPLAY=:97
mkdir -p "$tmp/ws/src" && ln -s "$repo/clients/ros1/asr_ros" "$tmp/ws/src/"
(cd "$tmp/ws" && catkin_make -C "$tmp/ws" -DPYTHON_EXECUTABLE=/usr/bin/python3 > "$tmp/catkin.log")
set +u; source "$tmp/ws/devel/setup.bash"; set -u
"$server" seed --db "$tmp/demo.sqlite" "$repo/data/demo-data.txt" > /dev/null
"$server" serve --db "$tmp/demo.sqlite" --port 18499 > "$tmp/server.log" 2>&1 &
Xvfb :97 -screen 0 1280x860x24 > "$tmp/xvfb.log" 2>&1 &
sleep 2
roslaunch -p 11499 asr_ros demo.launch db:="$tmp/demo.sqlite" environment:=scene_a start:=0,0,0,0,-0.5236 \
  server_url:=http://127.0.0.1:18499 sim_port:=18498 bridge_port:=18497 rviz:=true > "$tmp/launch.log" 2>&1 &
for _ in $(seq 60); do grep -q "search_scenes: ready" "$tmp/launch.log" && break; sleep 1; done
sleep 8  # rviz draws its first frame
timeout 120 rostopic echo -n 1 /search_scenes/result > "$tmp/result.txt" &
echo=$!
sleep 1
rostopic pub --once /search_scenes/goal asr_ros/SearchScenesActionGoal '{goal: {environment: scene_a,
  categories: [scene_a, scene_b], required_scenes: [{categories: [scene_a], min_confidence: 0.85}], seed: 3}}' > /dev/null
wait $echo
grep -q found_all_required_scenes "$tmp/result.txt" || { echo "the goal did not succeed"; cat "$tmp/result.txt"; exit 1; }
sleep 5
mkdir -p "$(dirname "$out")"
import -window root "$out"
echo "rviz-screenshot: $out"
