# A Tessera farm: Redis (AOF on), one server, N workers, every image built
# from docker/Dockerfile on Debian packages (README.md, "A farm in containers"):
#   head -c 24 /dev/urandom | base64 > docker/tessera-token.txt
#   chmod 644 docker/tessera-token.txt   # the containers' user (uid 10001) reads it
#   docker compose -f docker/compose.yaml up -d --build --scale worker=4
# The page and the API are then on http://localhost:8080/ (with the token).
name: tessera

services:
  redis:
    image: tessera/redis
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: redis
    # The image's command: AOF on, no password, protected mode off. Its port
    # is not published: only the farm's network reaches it (Dockerfile).
    volumes:
      - redis-data:/data
    healthcheck:
      test: ["CMD-SHELL", "redis-cli ping | grep -q PONG"]
      interval: 10s
      timeout: 3s
      retries: 3
    restart: unless-stopped

  server:
    image: tessera/server
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: server
      # Said, not left to the Dockerfile's default: buildah 1.28 (podman 4.3)
      # decides which stages to build without reading an ARG's default.
      args:
        BINARIES: build
    command: ["--listen", "0.0.0.0:8080", "--data", "/data", "--workers", "0",
              "--queue", "redis://redis:6379", "--lease-seconds", "30",
              "--token-file", "/run/secrets/tessera_token", "--public-host", "server"]
    # TESSERA_PORT: another port on this host (the container's stays 8080).
    ports:
      - "${TESSERA_PORT:-8080}:8080"
    volumes:
      - server-data:/data
    secrets:
      - tessera_token
    depends_on:
      - redis
    healthcheck:
      test: ["CMD", "curl", "-fs", "http://127.0.0.1:8080/healthz"]
      interval: 10s
      timeout: 3s
      retries: 3
    restart: unless-stopped

  worker:
    image: tessera/worker
    build:
      context: ..
      dockerfile: docker/Dockerfile
      target: worker
      args:
        BINARIES: build
    command: ["--server", "http://server:8080", "--queue", "redis://redis:6379",
              "--lease-seconds", "30", "--cache", "/cache",
              "--token-file", "/run/secrets/tessera_token"]
    # /cache, the asset cache, is in each worker's own container layer: it
    # goes with the container, and `down` leaves no volume behind. (A tmpfs
    # would need its owner set: podman 4.3 ignores tmpfs mode=, and neither
    # podman's U nor docker's uid= is understood by the other.)
    # Every worker traces with Embree's AVX2 kernels by default, so hosts of
    # different CPU generations give the same bits; set the widest set all
    # hosts share if one lacks AVX2 (docs/farm.md).
    # environment:
    #   TESSERA_EMBREE_ISA: sse4.2
    secrets:
      - tessera_token
    # podman-compose starts workers without waiting for this; a worker waits
    # up to 30 s for the server by itself.
    depends_on:
      server:
        condition: service_healthy
    restart: unless-stopped
    # On SIGTERM a worker finishes the (up to two) tasks it holds before it exits.
    stop_grace_period: 60s

secrets:
  tessera_token:
    file: ./tessera-token.txt

volumes:
  redis-data:
  server-data:
