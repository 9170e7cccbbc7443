# Tessera images, from Debian packages alone:
#   docker build -f docker/Dockerfile --target server .     (and worker, redis)
# The package lists come from docker/debian-packages.txt, the same file `make`
# installs from. With podman or buildah, add --format docker: their default
# (OCI) format has no HEALTHCHECK and drops it.
#
# BINARIES picks where /opt/tessera comes from: `build` (the default) compiles
# it here from source; `prebuilt` copies binaries that `make build` made on a
# Debian 12 host (same packages, same libraries) from docker/prebuilt/ in the
# build context, as tests/containers/ does to keep within CI's time.
ARG BINARIES=build

# The first column less what only tests, benchmarks and the browser use
# (python3-yaml stays: the build embeds docs/openapi.yaml with it).
FROM debian:12 AS build
COPY docker/debian-packages.txt /tmp/debian-packages.txt
RUN apt-get update \
 && awk '!/^#/ && NF {print $1}' /tmp/debian-packages.txt \
    | grep -v -E '^(chromium|nodejs|npm|redis-server|iproute2|python3-(venv|pytest|numpy|openimageio|matplotlib)|openimageio-tools)$' \
    | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
 && cmake --build /build --target tessera-server tessera-validate tessera-worker web \
 && mkdir -p /opt/tessera/bin /opt/tessera/lib \
 && cp /build/bin/tessera-server /build/bin/tessera-validate /build/bin/tessera-worker /opt/tessera/bin/ \
 && cp /build/lib/libtessera_image_io.so /opt/tessera/lib/ \
 && cp -r /build/web /opt/tessera/web

# docker/prebuilt/ holds bin/, lib/ and web/ as BUILD/ has them.
FROM debian:12-slim AS prebuilt
COPY docker/prebuilt/ /opt/tessera/

FROM ${BINARIES} AS binaries

# What both images share: the user, the folders. Each image then installs
# its own runtime packages (docker/debian-packages.txt's third column) and
# only its own binaries: the server's has tessera-server and tessera-validate
# (the upload validator, without Embree or OpenImageIO), the worker's
# tessera-worker and the OpenImageIO module it loads. One uid and one gid,
# 10001 both, so that files in the volumes are 10001:10001 (useradd --system
# alone picks a gid of its own). A new volume copies its folder from the
# image, owner included: made here, as the user the images run as (a VOLUME
# folder the image lacks is root's, and the server could not create
# /data/scenes).
FROM debian:12-slim AS runtime
RUN groupadd --system --gid 10001 tessera \
 && useradd --system --create-home --home-dir /var/lib/tessera --uid 10001 --gid 10001 tessera \
 && mkdir -p /data /cache && chown tessera:tessera /data /cache
ENV PATH=/opt/tessera/bin:$PATH
WORKDIR /var/lib/tessera

# 184 MB against the worker's 850: no render libraries (docs/farm.md).
FROM runtime AS server
COPY docker/debian-packages.txt /tmp/debian-packages.txt
RUN apt-get update \
 && awk '!/^#/ && NF > 2 && $3 ~ /(^|,)server(,|$)/ {print $2}' /tmp/debian-packages.txt | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /tmp/debian-packages.txt
COPY --from=binaries /opt/tessera/bin/tessera-server /opt/tessera/bin/tessera-validate /opt/tessera/bin/
COPY --from=binaries /opt/tessera/web /opt/tessera/web
USER tessera
VOLUME /data
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s CMD curl -fs http://127.0.0.1:8080/healthz || exit 1
ENTRYPOINT ["tessera-server"]
CMD ["--listen", "0.0.0.0:8080", "--data", "/data", "--workers", "0", "--queue", "redis://redis:6379", "--token-file", "/run/secrets/tessera_token"]

# The cache is no VOLUME: it is a cache, and an anonymous volume per worker
# container would outlive every `down`. It stays in the container's layer.
# libopenimageio2.4's Depends (OpenCV, ffmpeg, OpenVDB, DCMTK, libheif, ...)
# are hard ones in Debian 12: no package set gives OpenImageIO without them.
FROM runtime AS worker
COPY docker/debian-packages.txt /tmp/debian-packages.txt
RUN apt-get update \
 && awk '!/^#/ && NF > 2 && $3 ~ /(^|,)worker(,|$)/ {print $2}' /tmp/debian-packages.txt | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /tmp/debian-packages.txt
COPY --from=binaries /opt/tessera/bin/tessera-worker /opt/tessera/bin/
COPY --from=binaries /opt/tessera/lib /opt/tessera/lib
USER tessera
ENTRYPOINT ["tessera-worker"]
CMD ["--server", "http://server:8080", "--queue", "redis://redis:6379", "--cache", "/cache", "--token-file", "/run/secrets/tessera_token"]

# Debian's Redis 7.0, AOF on. It has no password: Tessera's Redis client
# sends no AUTH, so the farm's Redis must sit on a network only the farm
# reaches (compose's private network, its port not published). On such a
# network protected mode, which refuses every client that is not on
# loopback when there is no password, is turned off explicitly.
FROM debian:12-slim AS redis
COPY docker/debian-packages.txt /tmp/debian-packages.txt
RUN apt-get update \
 && awk '!/^#/ && $1 == "redis-server" {print $1}' /tmp/debian-packages.txt | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /tmp/debian-packages.txt \
 && mkdir -p /data && chown redis:redis /data
USER redis
WORKDIR /data
VOLUME /data
EXPOSE 6379
HEALTHCHECK --interval=10s --timeout=3s CMD redis-cli ping | grep -q PONG || exit 1
ENTRYPOINT ["redis-server"]
CMD ["--bind", "0.0.0.0", "--protected-mode", "no", "--dir", "/data", "--appendonly", "yes", "--appendfsync", "everysec"]
