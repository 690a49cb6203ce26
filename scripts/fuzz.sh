#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (build-fuzz/, ASan + UBSan) and runs each for SECONDS
# (default 60), seeded with the bundled data (data/) and the request examples in
# tests/fuzz/seeds. A finding fails the run; its input is kept in build-fuzz/findings/ (turn it
# into a regression test). `make fuzz` runs it; `make test` runs a short pass.
#   scripts/fuzz.sh [SECONDS]
# FUZZ_RUNS=N runs N inputs per target instead, with -seed=1: the same findings every time (the
# pass in make test).
set -euo pipefail
seconds=${1:-60}
src=$(cd "$(dirname "$0")/.." && pwd)
out=${FUZZ_BUILD_DIR:-$src/build-fuzz}
mkdir -p "$out"
if [ ! -f "$out/build.ninja" ]; then
  CC=clang CXX=clang++ cmake -S "$src" -B "$out" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DASR_FUZZ=ON -DASR_BUILD_TESTS=OFF -DASR_WERROR=OFF > "$out/configure.log" 2>&1 ||
    { cat "$out/configure.log"; exit 1; }
fi
targets=(fuzz_http_json fuzz_world_xml fuzz_ros_map fuzz_asr_ros_sqlite fuzz_robot_protocol fuzz_session_codec)
# FUZZ_TARGETS="a b" runs only those.
[ -n "${FUZZ_TARGETS:-}" ] && read -r -a targets <<< "$FUZZ_TARGETS"
cmake --build "$out" -j "$(nproc)" --target "${targets[@]}" > "$out/fuzz-build.log" 2>&1 ||
  { tail -50 "$out/fuzz-build.log"; exit 1; }
mkdir -p "$out/findings"

# Seeds: copies (the data folders stay unchanged), each target its own working corpus.
seed() {  # target, files...
  local dir="$out/corpus/$1"; shift
  mkdir -p "$dir"
  for f in "$@"; do [ -f "$f" ] && cp -n "$f" "$dir/" || true; done
}
seed fuzz_http_json "$src"/tests/fuzz/seeds/http/*
seed fuzz_world_xml "$src"/data/asr-ros/worlds/*.xml "$src"/data/asr-ros-objects/*/*/*.nv.txt
seed fuzz_ros_map "$src"/tests/fuzz/seeds/map/*
seed fuzz_asr_ros_sqlite "$src"/data/asr-ros/recordings/breakfast_merge.sqlite \
  "$src"/data/asr-ros/recordings/office2016.sqlite
seed fuzz_robot_protocol "$src"/tests/fuzz/seeds/robot/*
seed fuzz_session_codec "$src"/tests/fuzz/seeds/session/*

status=0
for t in "${targets[@]}"; do
  if [ -n "${FUZZ_RUNS:-}" ]; then echo "fuzz: $t ($FUZZ_RUNS inputs, seed 1)"; else echo "fuzz: $t (${seconds} s)"; fi
  max_len=65536
  [ $t = fuzz_asr_ros_sqlite ] && max_len=131072  # the recordings' size
  budget=(-max_total_time="$seconds")
  [ -n "${FUZZ_RUNS:-}" ] && budget=(-runs="$FUZZ_RUNS" -seed=1)
  if ! ASAN_OPTIONS=detect_leaks=0 "$out/bin/$t" "$out/corpus/$t" "${budget[@]}" \
      -max_len=$max_len -timeout=20 -rss_limit_mb=4096 -artifact_prefix="$out/findings/$t-" \
      -print_final_stats=1 > "$out/$t.log" 2>&1; then
    echo "fuzz: $t found a problem:"; tail -40 "$out/$t.log"; status=1
  else
    grep -E "stat::number_of_executed_units|cov:" "$out/$t.log" | tail -2 || true
  fi
done
exit $status
