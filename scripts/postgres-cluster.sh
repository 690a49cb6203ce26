#!/usr/bin/env bash
# A throw-away PostgreSQL cluster on loopback, for tests, benchmarks and trying a fleet locally.
#   scripts/postgres-cluster.sh start DIR [PORT]  creates DIR (it must not exist), starts the
#                                                 server on 127.0.0.1:PORT (default: a free port)
#                                                 and prints the URL of its `postgres` database
#   scripts/postgres-cluster.sh stop DIR          stops it and removes DIR
# The superuser is `asr`, trusted on loopback only; fsync is off (the data is thrown away).
# PostgreSQL refuses to run as root: as root the cluster belongs to the `postgres` user (made by
# Debian's postgresql-common), else to the caller. Exit code 3: no PostgreSQL server binaries.
set -euo pipefail

bin=$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1 || true)
if [ -z "$bin" ] || [ ! -x "$bin/initdb" ]; then
  echo "postgres-cluster: no PostgreSQL server binaries (apt-get install postgresql)" >&2
  exit 3
fi

as_owner() {
  # From /: the caller's folder may be closed to the cluster's user.
  if [ "$(id -u)" -eq 0 ]; then (cd / && runuser -u postgres -- "$@"); else "$@"; fi
}

free_port() {
  /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

case "${1:-}" in
  start)
    dir=$(realpath -m "${2:?usage: postgres-cluster.sh start DIR [PORT]}")
    port=${3:-$(free_port)}
    if [ -e "$dir" ]; then
      echo "postgres-cluster: $dir exists" >&2
      exit 2
    fi
    mkdir -p "$dir"
    if [ "$(id -u)" -eq 0 ]; then chown postgres: "$dir"; fi
    as_owner "$bin/initdb" -D "$dir/data" -U asr --auth=trust --no-sync --encoding=UTF8 \
      --locale=C >"$dir/initdb.log" 2>&1 || { cat "$dir/initdb.log" >&2; exit 1; }
    as_owner "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 \
      -o "-c listen_addresses=127.0.0.1 -p $port -c unix_socket_directories='$dir' -c fsync=off -c synchronous_commit=off -c full_page_writes=off -c max_connections=200" \
      start >/dev/null || { cat "$dir/server.log" >&2; exit 1; }
    echo "postgresql://asr@127.0.0.1:$port/postgres"
    ;;
  stop)
    dir=$(realpath -m "${2:?usage: postgres-cluster.sh stop DIR}")
    if [ -d "$dir/data" ]; then
      as_owner "$bin/pg_ctl" -D "$dir/data" -m immediate -w stop >/dev/null 2>&1 || true
    fi
    rm -rf "$dir"
    ;;
  *)
    echo "usage: postgres-cluster.sh start DIR [PORT] | stop DIR" >&2
    exit 2
    ;;
esac
