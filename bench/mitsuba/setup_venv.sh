#!/usr/bin/env bash
# Creates bench/.venv (gitignored) from the pinned bench/requirements.txt, and
# again whenever that file changes. Needs python3-venv and PyPI.
set -euo pipefail
bench=$(cd "$(dirname "$0")/.." && pwd)
venv=$bench/.venv
req=$bench/requirements.txt
stamp=$venv/.requirements.sha256
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ -x "$venv/bin/python" ] && [ "$(cat "$stamp" 2>/dev/null || true)" = "$want" ]; then
  exit 0
fi
echo "setting up $venv from $req ..." >&2
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$req" >&2
echo "$want" > "$stamp"
