#!/usr/bin/env bash
# The README's curl walkthrough end to end against a running server (`make run`): the block under
# "## A curl walkthrough" in README.md, run as it stands (ids kept in shell variables).
# Usage: clients/curl/walkthrough.sh [BASE_URL]     (default $ASR or http://127.0.0.1:8080)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
export ASR=${1:-${ASR:-http://127.0.0.1:8080}}
cd "$root"
script=$(awk '/^## A curl walkthrough/ {s = 1} s && /^```sh$/ {b = 1; next} b && /^```$/ {exit} b {print}' README.md)
if [ -z "$script" ]; then
  echo "walkthrough.sh: no walkthrough block in README.md" >&2
  exit 2
fi
bash -eu -c "$script"
