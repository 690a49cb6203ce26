#!/usr/bin/env bash
# make docker-check: builds the Dockerfile here and runs what it built, without a registry.
# 1. a Debian 12 base made with mmdebstrap from the mirror this machine's apt uses, imported
#    with `podman import`; 2. `podman build --isolation chroot --build-arg BASE=…`; 3. the built
#    image's root filesystem mounted and its asr-server run under chroot as the image's user:
#    /livez, one import, one recognize, SIGTERM -> exit 0.
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
for tool in mmdebstrap podman; do
  command -v $tool >/dev/null || $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $tool >/dev/null
done
mirror=$(sed -n 's/^URIs: *//p' /etc/apt/sources.list.d/*.sources 2>/dev/null | head -1)
[ -n "$mirror" ] || mirror=$(awk '$1 == "deb" {print $2; exit}' /etc/apt/sources.list)
[ -n "$mirror" ] || { echo "docker-check: no apt mirror configured" >&2; exit 1; }
work=$(mktemp -d "${TMPDIR:-/tmp}/asr-docker-XXXXXX")
cleanup() {
  [ -n "${pid:-}" ] && kill "$pid" 2>/dev/null || true
  [ -n "${mnt:-}" ] && podman image unmount asr-server:check >/dev/null 2>&1 || true
  podman image prune -f >/dev/null 2>&1 || true  # the build stage: no need to keep it
  umount "$work/root/proc" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
base=localhost/asr-debian-base:12
echo "docker-check: a Debian 12 base from $mirror"
mmdebstrap --quiet --variant=minbase --include=ca-certificates bookworm "$work/base.tar" "$mirror"
podman import --quiet "$work/base.tar" "$base" >/dev/null
echo "docker-check: podman build"
# npm as this machine has it: its registry, and the CAs added to this machine's trust (a proxy's).
registry=${NPM_REGISTRY:-$(npm config get registry 2>/dev/null || echo https://registry.npmjs.org/)}
ca=${NPM_CA:-$(cat /usr/local/share/ca-certificates/*.crt 2>/dev/null || true)}
podman build --quiet --format docker --isolation chroot --build-arg BASE="$base" \
  --build-arg NPM_REGISTRY="$registry" --build-arg NPM_CA="$ca" -t asr-server:check "$src" >/dev/null
mnt=$(podman image mount asr-server:check)
root="$work/root"  # a writable copy of the image's root filesystem (the mount is read-only)
mkdir "$root"
cp -a "$mnt/." "$root/"
podman image unmount asr-server:check >/dev/null
mnt=""
echo "docker-check: running the image's asr-server under chroot in $root"
# What the image declares, as `podman run` would apply it.
user=$(podman image inspect --format '{{.Config.User}}' asr-server:check)
entry=$(podman image inspect --format '{{json .Config.Entrypoint}}' asr-server:check)
health=$(podman image inspect --format '{{json .Config.Healthcheck}}' asr-server:check)
[ "$user" = asr ] && [ "$entry" = '["asr-server"]' ] && [[ "$health" == *healthcheck* ]] ||
  { echo "docker-check: user '$user', entrypoint $entry, healthcheck $health" >&2; exit 1; }
# A free port (PORT=… to choose one).
port=${PORT:-$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')}
mount -t proc proc "$root/proc" 2>/dev/null || true
chroot --userspec=asr:asr "$root" env ASR_DB=/var/lib/asr/asr.sqlite ASR_SEED=/usr/share/asr/data/demo-data.txt \
  HOME=/var/lib/asr /usr/local/bin/asr-server serve --host 127.0.0.1 --port $port --access-log off \
  > "$work/serve.log" 2>&1 &
pid=$!
for _ in $(seq 1 300); do grep -q "listening on" "$work/serve.log" && break; sleep 0.2; done
grep -q "listening on" "$work/serve.log" || { cat "$work/serve.log"; exit 1; }
chroot --userspec=asr:asr "$root" /usr/local/bin/asr-server healthcheck --url http://127.0.0.1:$port/readyz
curl -sf http://127.0.0.1:$port/livez
curl -sf -X POST "http://127.0.0.1:$port/v1/imports?environment=check" -H 'Content-Type: application/xml' \
  --data-binary @"$src/data/asr-ros/worlds/story_1_all_in_schrank.xml" | grep -q '"environments":\["check"\]'
curl -sf -X POST http://127.0.0.1:$port/v1/recognize -H 'Content-Type: application/json' -d '{
  "objects": [{"type":"Cup","id":"011021054100","pose":{"position":[-0.55,0.8,0.95],"orientation":[1,0,0,0]}}],
  "categories": ["Gedeck_Schrank_2"]}' | grep -q '"instances"'
kill -TERM $pid
wait $pid
status=$?
pid=""
[ $status -eq 0 ] || { echo "docker-check: asr-server exited $status on SIGTERM" >&2; exit 1; }
echo
echo "docker-check: the image builds, serves as user asr, imports, recognizes and stops cleanly"
