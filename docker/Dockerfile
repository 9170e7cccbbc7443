# Tessera images: `docker build -f docker/Dockerfile --target server .` and
# `--target worker`. The package lists come from docker/debian-packages.txt,
# the same file `make` installs from.
FROM debian:12 AS build
COPY docker/debian-packages.txt /tmp/debian-packages.txt
RUN apt-get update \
 && awk '!/^#/ && NF {print $1}' /tmp/debian-packages.txt \
    | grep -v -E '^(chromium|nodejs|npm|redis-server|iproute2|python3-.*|openimageio-tools)$' \
    | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/*
COPY . /src
RUN cmake -S /src -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DBUILD_TESTING=OFF \
 && cmake --build /build --target tessera-server tessera-worker web \
 && mkdir -p /opt/tessera/bin /opt/tessera/lib \
 && cp /build/bin/tessera-server /build/bin/tessera-worker /opt/tessera/bin/ \
 && cp /build/lib/libtessera_image_io.so /opt/tessera/lib/ \
 && cp -r /build/web /opt/tessera/web

FROM debian:12-slim AS runtime
COPY docker/debian-packages.txt /tmp/debian-packages.txt
RUN apt-get update \
 && awk '!/^#/ && NF > 1 {print $2}' /tmp/debian-packages.txt | xargs apt-get install -y --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /tmp/debian-packages.txt \
 && useradd --system --create-home --home-dir /var/lib/tessera --uid 10001 tessera \
 && mkdir -p /data /cache && chown tessera:tessera /data /cache
# A new volume copies its folder from the image, owner included: made here,
# as the user the images run as (a VOLUME folder the image lacks is root's,
# and the server could not create /data/scenes).
COPY --from=build /opt/tessera /opt/tessera
ENV PATH=/opt/tessera/bin:$PATH
USER tessera
WORKDIR /var/lib/tessera

FROM runtime AS server
VOLUME /data
EXPOSE 8080
HEALTHCHECK --interval=10s --timeout=3s CMD curl -fs http://127.0.0.1:8080/healthz || exit 1
ENTRYPOINT ["tessera-server"]
CMD ["--listen", "0.0.0.0:8080", "--data", "/data", "--workers", "0", "--queue", "redis://redis:6379", "--token-file", "/run/secrets/tessera_token"]

FROM runtime AS worker
VOLUME /cache
ENTRYPOINT ["tessera-worker"]
CMD ["--server", "http://server:8080", "--queue", "redis://redis:6379", "--cache", "/cache", "--token-file", "/run/secrets/tessera_token"]
