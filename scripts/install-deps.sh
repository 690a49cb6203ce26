#!/usr/bin/env bash
# Installs everything the build, the tests and `make run` need (Debian 12, apt-get).
# Idempotent: packages already present are not touched, and nothing is printed for them.
set -euo pipefail

PACKAGES=(
  cmake ninja-build make g++ pkg-config
  libeigen3-dev libboost-dev nlohmann-json3-dev libsqlite3-dev catch2
  # libraries that do a job better than our own code would: ROS map YAML, the XML of asr-ros
  # files (untrusted uploads), the command line, token digests (OpenSSL)
  libyaml-cpp-dev libpugixml-dev libcli11-dev libssl-dev
  # PostgreSQL: the client library the server links (a fleet shares one database), the server
  # the storage suite and the fleet tests start throw-away clusters of
  libpq-dev postgresql
  sqlite3 curl jq python3 nodejs npm
  # the viewer's end-to-end test (clients/web): headless Chromium driven by playwright-core
  chromium
  # make bench: load on loopback (bench/bench_load.py)
  wrk
  # make fuzz (and its short pass in make test): libFuzzer with clang's sanitizers
  clang libclang-rt-14-dev
  # the ROS 1 package clients/ros1/asr_ros and its tests: roscore, rospy, actionlib, tf2,
  # move_base; catkin and genmsg to build it (the messages' CMake configs are in lib*-msgs-dev,
  # their .msg definitions in ros-*-msgs, which nothing above pulls in without recommends);
  # rosbag to record and write bags
  ros-core python3-rospy python3-actionlib python3-tf2-ros python3-move-base-msgs python3-visualization-msgs python3-sensor-msgs python3-yaml
  catkin ros-message-generation python3-genpy libstd-msgs-dev libgeometry-msgs-dev libactionlib-msgs-dev python3-rosbag rosbash rospack-tools
  ros-std-msgs ros-geometry-msgs ros-actionlib-msgs
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    # nodejs/npm may come from elsewhere than Debian (e.g. a preinstalled Node 20).
    if { [ "$p" = nodejs ] && command -v node >/dev/null; } || { [ "$p" = npm ] && command -v npm >/dev/null; }; then
      continue
    fi
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
