#!/usr/bin/env bash
# `make run` builds what it serves (asr-server and the viewer), not the tests and benchmarks:
# the commands `make -n run` would run build those two targets and nothing else.
set -euo pipefail
source_dir=$1
out=$(make -s -n -C "$source_dir" run BUILD_DIR=/nonexistent-asr-build)
builds=$(grep -E 'cmake --build' <<<"$out" || true)
echo "$builds"
[ -n "$builds" ] || { echo "make run builds nothing"; exit 1; }
if grep -vq -- '--target asr-server web_assets$' <<<"$builds"; then
  echo "make run builds more than the server and the viewer"
  exit 1
fi
