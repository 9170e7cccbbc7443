#!/usr/bin/env bash
# Creates tests/contract/.venv (gitignored) from the pinned requirements.txt,
# and again whenever that file changes. It sees Debian's python3 packages
# (numpy, OpenImageIO) for the e2e harness. Needs python3-venv and PyPI.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
venv=$here/.venv
req=$here/requirements.txt
stamp=$venv/.requirements.sha256
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ -x "$venv/bin/schemathesis" ] && [ "$(cat "$stamp" 2>/dev/null || true)" = "$want" ]; then
  exit 0
fi
echo "setting up $venv from $req ..." >&2
/usr/bin/python3 -m venv --system-site-packages "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" >&2
echo "$want" > "$stamp"
