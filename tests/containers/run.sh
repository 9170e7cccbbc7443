#!/usr/bin/env bash
# run.sh BUILD: `make test-containers`. The farm of docker/compose.yaml in
# containers, every image from docker/Dockerfile on Debian packages alone
# (bases by debootstrap, nothing from a registry), with the binaries BUILD
# already has (BINARIES=prebuilt: compiling in the image would take CI's
# whole budget). Everything lives under BUILD/containers: podman's
# configuration and storage, the cached bases, the venv, the farm's files.
# Skips (exit 0, one line saying why) where containers cannot run.
set -euo pipefail
src=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:?usage: run.sh BUILD}" && pwd)
work=$build/containers
here=$src/tests/containers
started=$(date +%s)

skip() { echo "SKIP make test-containers: $*" >&2; exit 0; }
step() { echo "[test-containers $(( $(date +%s) - started )) s] $*" >&2; }

[ "$(uname -s)" = Linux ] || skip "containers need Linux"
[ "$(id -u)" = 0 ] || skip "needs root: the test runs rootful podman on the kernel's overlay storage"
unshare --mount --net --pid --fork true 2>/dev/null \
  || skip "this machine cannot make mount, network and PID namespaces (a container without privileges?)"
grep -qw overlay /proc/filesystems || modprobe overlay 2>/dev/null || grep -qw overlay /proc/filesystems \
  || skip "the kernel has no overlay file system"
for f in tessera-server tessera-validate tessera-worker; do
  [ -x "$build/bin/$f" ] || { echo "error: $build/bin/$f is missing (make build)" >&2; exit 1; }
done

# Image builds write one file outside the storage they are given (a blob
# cache, /var/lib/containers/cache, its path fixed for root): removed after,
# unless the machine had that folder already.
if [ ! -e /var/lib/containers ]; then trap 'rm -rf /var/lib/containers' EXIT; fi

mkdir -p "$work"
step "tools (apt, podman-compose)"
"$here/setup_tools.sh" "$work"
. "$here/podman_env.sh" "$work/podman"
step "base images (debootstrap, cached in $work/base)"
"$here/make_base.sh" "$work/base"

step "images"
"$here/stage_context.sh" "$build" "$work/context"
for target in redis server worker; do
  # docker format: the OCI one has no HEALTHCHECK. --pull=never: no registry.
  podman build -q --format docker --pull=never --build-arg BINARIES=prebuilt \
    -f "$work/context/docker/Dockerfile" --target "$target" -t "tessera/$target" "$work/context" \
    > "$work/build-$target.log" 2>&1 || { tail -30 "$work/build-$target.log" >&2; exit 1; }
done
podman images --format '{{.Repository}}:{{.Tag}} {{.Size}}' --filter reference='tessera/*' >&2

step "the farm"
status=0
TESSERA_BIN_DIR=$build/bin TESSERA_SCENES_DIR=$build/scenes TESSERA_TEST_TMP=$work/tmp \
  TESSERA_CONTAINERS_WORK=$work TESSERA_PODMAN_COMPOSE=$work/venv/bin/podman-compose \
  /usr/bin/python3 -m pytest -q -p no:cacheprovider --durations=0 "$here/test_farm_containers.py" || status=$?
if [ "$status" != 0 ] && [ -f "$work/farm/logs.txt" ]; then cat "$work/farm/logs.txt" >&2; fi
step "done (exit $status)"
exit "$status"
