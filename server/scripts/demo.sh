#!/usr/bin/env bash
# `make demo`: starts tessera-server with the embedded queue and a local
# worker, uploads the bundled demo scene and probe, submits a job and prints
# the URL to watch. Ctrl-C stops the server.
set -euo pipefail
build=${1:-build}
listen=${TESSERA_DEMO_LISTEN:-127.0.0.1:8080}
data=${TESSERA_DEMO_DATA:-$build/demo-data}
url="http://$listen"
"$build/bin/tessera-server" --listen "$listen" --data "$data" --workers 1 &
server=$!
trap 'kill $server 2>/dev/null; wait $server 2>/dev/null' EXIT
# Ctrl-C is how the demo ends: a clean stop, not an error.
trap 'kill $server 2>/dev/null; wait $server 2>/dev/null; exit 0' INT TERM
for _ in $(seq 100); do
  curl -fs "$url/healthz" >/dev/null 2>&1 && break
  kill -0 $server 2>/dev/null || { echo "demo: the server did not start (is $listen in use? set TESSERA_DEMO_LISTEN)" >&2; exit 1; }
  sleep 0.1
done
field() { /usr/bin/python3 -c "import json,sys; print(json.load(sys.stdin)['$1'])"; }
scene=$(curl -fsS -H 'Content-Type: model/gltf-binary' --data-binary @"$build/scenes/probe_scene.glb" "$url/api/v1/scenes" | field id)
probe=$(curl -fsS -H 'Content-Type: application/octet-stream' --data-binary @"$build/scenes/sky.hdr" "$url/api/v1/probes" | field id)
job=$(curl -fsS -H 'Content-Type: application/json' \
  -d "{\"scene\":\"$scene\",\"probe\":\"$probe\",\"width\":640,\"height\":480,\"spp\":256}" "$url/api/v1/jobs" | field id)
echo
echo "Tessera demo: job $job is rendering."
echo "  Watch it:  $url/?job=$job"
echo "  The image: $url/api/v1/jobs/$job/image.png   (EXR: .../image.exr)"
echo "  From the command line: $build/bin/tessera watch $job; $build/bin/tessera get $job -o demo.exr"
echo "Press Ctrl-C to stop the server."
wait $server
