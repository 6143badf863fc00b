#!/usr/bin/env bash
# Build the caplan image with podman, run it on a loopback port, check /healthz and one plan.
#
# Idempotent and self-contained (everything this host needs for rootful podman, done here):
#   1. installs podman, runc and debootstrap when missing (apt-get; needs root);
#   2. writes a containers.conf (runc, cgroupfs, ulimits this host allows) and uses it;
#   3. builds a local stand-in for python:3.11-slim (Debian bookworm + python3, the host's CA
#      certificates) under that exact name - no registry is reachable - and rebuilds it when the
#      certificates or this recipe change (their hash is the image label caplan.base-hash);
#   4. podman build --pull=never, podman run on a free 127.0.0.1 port with a read-only root
#      filesystem (tmpfs for the numba cache), checks GET /healthz, POST /v1/plan of a paper
#      example (status "reached") and the image's own HEALTHCHECK; removes the container.
# Environment: CAPLAN_IMAGE (default localhost/caplan:smoke), CAPLAN_SMOKE_STATE (default
# /var/tmp/caplan-smoke), CAPLAN_SMOKE_TIMEOUT (seconds to wait for /healthz, default 180).
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
IMAGE="${CAPLAN_IMAGE:-localhost/caplan:smoke}"
BASE="docker.io/library/python:3.11-slim"
STATE="${CAPLAN_SMOKE_STATE:-/var/tmp/caplan-smoke}"
WAIT_S="${CAPLAN_SMOKE_TIMEOUT:-180}"
EXAMPLE="$REPO/examples/paper-fig1-two-obstacles.json"
BASE_RECIPE="caplan-base-v1 bookworm minbase ca-certificates,python3,python3-pip,python3-venv"
BEGAN=$SECONDS

say() { printf '[container-smoke %3ds] %s\n' "$((SECONDS - BEGAN))" "$*"; }
die() { say "FAILED: $*"; exit 1; }

as_root() {
    if [ "$(id -u)" -eq 0 ]; then "$@"; elif command -v sudo >/dev/null; then sudo "$@";
    else die "need root for: $*"; fi
}

# -- 1. tools ---------------------------------------------------------------------------------
need_tools=()
for tool in podman runc debootstrap; do
    command -v "$tool" >/dev/null || need_tools+=("$tool")
done
if [ ${#need_tools[@]} -gt 0 ]; then
    say "installing ${need_tools[*]}"
    export DEBIAN_FRONTEND=noninteractive
    as_root apt-get update -qq
    as_root apt-get install -y -qq podman runc debootstrap >/dev/null
fi

# -- 2. runtime and limits --------------------------------------------------------------------
mkdir -p "$STATE"
nofile="$(ulimit -Hn)"
nproc="$(ulimit -Hu)"
[ "$nofile" = unlimited ] && nofile=1048576
if [ "$nproc" = unlimited ] || [ "$nproc" -gt 32768 ]; then nproc=32768; fi
cat >"$STATE/containers.conf" <<CONF
[containers]
default_ulimits = ["nofile=${nofile}:${nofile}", "nproc=${nproc}:${nproc}"]
[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
CONF
export CONTAINERS_CONF="$STATE/containers.conf"

# -- 3. base image ----------------------------------------------------------------------------
shopt -s nullglob
certs=(/usr/local/share/ca-certificates/*.crt)
shopt -u nullglob
want_hash="$( { echo "$BASE_RECIPE"; [ ${#certs[@]} -eq 0 ] || cat "${certs[@]}"; } \
    | sha256sum | cut -c1-16)"
have_hash="$(podman image inspect "$BASE" --format '{{ index .Labels "caplan.base-hash" }}' \
    2>/dev/null || true)"

mirror() {
    # The Debian mirror this machine's own apt sources name (deb822 .sources or one-line lists).
    local uri
    uri="$(grep -hsE '^URIs:' /etc/apt/sources.list.d/*.sources 2>/dev/null \
        | awk '{print $2}' | grep -v security | head -n1 || true)"
    if [ -z "$uri" ]; then
        uri="$(grep -hsE '^deb ' /etc/apt/sources.list /etc/apt/sources.list.d/*.list 2>/dev/null \
            | awk '{for (i = 2; i <= NF; i++) if ($i ~ /^https?:/) {print $i; exit}}' \
            | grep -v security | head -n1 || true)"
    fi
    echo "${uri:-http://deb.debian.org/debian}"
}

if [ "$have_hash" != "$want_hash" ]; then
    say "building the base image $BASE (hash $want_hash, had '${have_hash:-none}')"
    rootfs="$(mktemp -d "${TMPDIR:-/var/tmp}/caplan-rootfs.XXXXXX")"
    trap 'as_root rm -rf "$rootfs"' EXIT
    as_root debootstrap --variant=minbase \
        --include=ca-certificates,python3,python3-pip,python3-venv \
        bookworm "$rootfs" "$(mirror)" >"$STATE/debootstrap.log" 2>&1 \
        || { tail -n 20 "$STATE/debootstrap.log"; die "debootstrap"; }
    as_root rm -f "$rootfs"/usr/lib/python3*/EXTERNALLY-MANAGED
    as_root ln -sf python3 "$rootfs/usr/bin/python"
    as_root ln -sf pip3 "$rootfs/usr/bin/pip"
    if [ ${#certs[@]} -gt 0 ]; then
        as_root cp "${certs[@]}" "$rootfs/usr/local/share/ca-certificates/"
    fi
    as_root chroot "$rootfs" update-ca-certificates >/dev/null 2>&1
    as_root rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/lib/apt/lists/*
    as_root tar -C "$rootfs" --numeric-owner -c . \
        | podman import --change 'CMD ["python3"]' \
            --change "LABEL caplan.base-hash=$want_hash" - "$BASE" >"$STATE/import.log" 2>&1 \
        || { cat "$STATE/import.log"; die "podman import"; }
    as_root rm -rf "$rootfs"
    trap - EXIT
    say "base image ready"
else
    say "base image $BASE is current (hash $want_hash)"
fi

# -- 4. build, run, check ---------------------------------------------------------------------
say "building $IMAGE"
old_id="$(podman image inspect "$IMAGE" --format '{{.Id}}' 2>/dev/null || true)"
build_began=$SECONDS
# --format docker keeps HEALTHCHECK (the OCI image format has no field for it).
podman build --pull=never --format docker -t "$IMAGE" "$REPO" >"$STATE/build.log" 2>&1 \
    || { tail -n 40 "$STATE/build.log"; die "podman build"; }
say "image built in $((SECONDS - build_began))s"

port="$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
name="caplan-smoke-$$"
cleanup() { podman rm -f "$name" >/dev/null 2>&1 || true; }
trap cleanup EXIT
podman run -d --name "$name" -p "127.0.0.1:$port:8000" \
    --read-only --tmpfs /var/cache/caplan:rw,mode=1777,size=256m --health-interval disable \
    -e CAPLAN_WORKERS=1 "$IMAGE" >/dev/null 2>"$STATE/run.log" \
    || { cat "$STATE/run.log"; die "podman run"; }
# (run.log also gets podman's complaint that there is no systemd to time the healthcheck; the
# check itself is run by hand below.)
say "container $name on 127.0.0.1:$port"

python3 - "$port" "$EXAMPLE" "$WAIT_S" <<'PY' || { podman logs "$name" | tail -n 40; die "HTTP checks"; }
import json, sys, time, urllib.error, urllib.request

port, example, wait_s = int(sys.argv[1]), sys.argv[2], float(sys.argv[3])
base = f"http://127.0.0.1:{port}"
until = time.monotonic() + wait_s
while True:
    try:
        with urllib.request.urlopen(f"{base}/healthz", timeout=5) as r:
            health = json.load(r)
        break
    except (OSError, ValueError):
        if time.monotonic() > until:
            sys.exit(f"/healthz did not answer within {wait_s:.0f}s")
        time.sleep(0.5)
assert health["status"] == "ok", health
print(f"  /healthz: {health}")
with open(example, "rb") as f:
    body = f.read()
req = urllib.request.Request(f"{base}/v1/plan", data=body,
                             headers={"Content-Type": "application/json"})
with urllib.request.urlopen(req, timeout=60) as r:
    result = json.load(r)
assert result["status"] == "reached", result.get("status")
print(f"  POST /v1/plan: status={result['status']} arrival_time={result['arrival_time']} "
      f"intervals={len(result['intervals'])}")
req = urllib.request.Request(f"{base}/v1/plan", data=b"{", headers={"Content-Type": "application/json"})
try:
    urllib.request.urlopen(req, timeout=10)
    sys.exit("malformed JSON was accepted")
except urllib.error.HTTPError as err:
    assert err.code == 422 and json.load(err)["error"]["code"] == "MALFORMED_JSON", err.code
print("  malformed body: 422 MALFORMED_JSON")
PY

user="$(podman exec "$name" id -u)"
[ "$user" != 0 ] || die "the service runs as root"
podman healthcheck run "$name" >/dev/null || die "the image's HEALTHCHECK failed"
say "HEALTHCHECK passes; runs as uid $user with a read-only root filesystem"
cleanup
trap - EXIT
# The previous build's final image, now untagged (its cached layers are kept for the next build).
if [ -n "$old_id" ] && [ "$old_id" != "$(podman image inspect "$IMAGE" --format '{{.Id}}')" ]; then
    podman rmi "$old_id" >/dev/null 2>&1 || true
fi
say "OK in $((SECONDS - BEGAN))s"
