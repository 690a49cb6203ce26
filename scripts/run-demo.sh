#!/usr/bin/env bash
# `make run`: seeds the database with the bundled demo data if it holds no scene categories yet
# (all or nothing), then serves it.
set -euo pipefail
bin=$1 db=$2 host=$3 port=$4
"$bin" seed --db "$db" data/demo-data.txt
echo "make run: serving $db on http://$host:$port (Ctrl-C stops)"
echo "try:  curl -s http://$host:$port/v1/scene-categories     (and 'make demo' in a second terminal)"
exec "$bin" serve --db "$db" --host "$host" --port "$port"
