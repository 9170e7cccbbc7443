#!/usr/bin/env bash
# stage_context.sh BUILD CONTEXT: a build context of a few MB for
# docker/Dockerfile with BINARIES=prebuilt: the Dockerfile, the package list
# and what `make build` made (bin/, lib/, web/ as docker/prebuilt/). The
# repository root would do too, but the context would then hold the source
# tree and its build trees (gigabytes) for nothing.
set -euo pipefail
build=${1:?usage: stage_context.sh BUILD CONTEXT}
ctx=${2:?usage: stage_context.sh BUILD CONTEXT}
src=$(cd "$(dirname "$0")/../.." && pwd)
rm -rf "$ctx"
mkdir -p "$ctx/docker/prebuilt/bin" "$ctx/docker/prebuilt/lib"
cp "$src/docker/Dockerfile" "$src/docker/debian-packages.txt" "$ctx/docker/"
cp "$build/bin/tessera-server" "$build/bin/tessera-validate" "$build/bin/tessera-worker" "$ctx/docker/prebuilt/bin/"
cp "$build/lib/libtessera_image_io.so" "$ctx/docker/prebuilt/lib/"
cp -r "$build/web" "$ctx/docker/prebuilt/web"
