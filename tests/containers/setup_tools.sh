#!/usr/bin/env bash
# setup_tools.sh WORK: what the container test needs and the build does not.
# Debian's podman 4.3 and buildah (its build engine), runc (crun refuses
# hybrid cgroup hierarchies), netavark and aardvark-dns (the containers'
# network and the service names on it), iptables (netavark's firewall
# driver; only recommended by its package), debootstrap (the base images);
# podman-compose, pinned, from PyPI into WORK/venv (Debian's 1.0.3 predates
# compose files with `name:` and `--scale`).
set -euo pipefail
work=${1:?usage: setup_tools.sh WORK}
here=$(cd "$(dirname "$0")" && pwd)
packages="podman buildah runc netavark aardvark-dns iptables debootstrap python3-venv"
missing=$(for p in $packages; do
  dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q 'install ok installed' || echo "$p"; done)
if [ -n "$missing" ]; then
  echo "installing:" $missing >&2
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $missing > "$work/apt.log" 2>&1 \
    || { tail -20 "$work/apt.log" >&2; exit 1; }
fi
venv=$work/venv
req=$here/requirements.txt
stamp=$venv/.requirements.sha256
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ ! -x "$venv/bin/podman-compose" ] || [ "$(cat "$stamp" 2>/dev/null || true)" != "$want" ]; then
  rm -rf "$venv"
  /usr/bin/python3 -m venv "$venv"
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" >&2
  echo "$want" > "$stamp"
fi
