# Three motexd replicas over ONE shared library volume, behind nginx.
#
#   docker compose -f docker/compose.yaml up --build
#   curl http://localhost:8080/v1/textures
#   motex play http://localhost:8080/v1/textures/flag
#
# The library volume is shared: a texture uploaded through nginx is written (atomically) into
# /library by the replica that got the request, and every replica watches the directory and
# serves it (or ends the streams of a deleted one) within 2 s; build jobs are in /library/.jobs,
# so any replica answers /v1/jobs/ID (writes need the token in secrets/motex_token; create it:
# `openssl rand -hex 32 > docker/secrets/motex_token`).
# Without a token, writes are disabled (403) and the library is whatever is in the volume
# (the first replica builds the demo textures flag and tree into it).
# Cursors are MACed with the key in secrets/motex_cursor_key, shared by the replicas so a client
# resumes on any of them: `openssl rand -hex 32 > docker/secrets/motex_cursor_key`.
# No top-level `name:` (Debian's docker-compose 1.29 rejects it): the project name is the
# folder's, `docker`, or `-p motex`. Checked by ctest compose_config with compose v1.

x-motexd: &motexd
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: motexd:latest
  restart: unless-stopped
  volumes:
    - library:/library
  secrets:
    - motex_token
    - motex_cursor_key
  environment: &motexd-env
    MOTEXD_TOKEN_FILE: /run/secrets/motex_token
    MOTEXD_CURSOR_KEY_FILE: /run/secrets/motex_cursor_key   # the same on every replica: cursors resume anywhere
    MOTEXD_MAX_STREAMS: "1000"
    MOTEXD_MAX_SESSIONS: "10000"
    MOTEXD_SHUTDOWN_GRACE: "5"
  ulimits:
    nofile: { soft: 65536, hard: 65536 }
  stop_grace_period: 15s            # > MOTEXD_SHUTDOWN_GRACE: streams get their END "shutdown"
  expose:
    - "8080"

services:
  motexd1:
    <<: *motexd
    command: ["--demo"]             # builds flag/tree into the shared library if missing
  motexd2:
    <<: *motexd
    depends_on:
      motexd1: { condition: service_healthy }   # the demo textures exist before it loads
  motexd3:
    <<: *motexd
    depends_on:
      motexd1: { condition: service_healthy }

  nginx:
    image: nginx:1.24-bookworm
    command: ["sh", "-c", "mkdir -p /tmp/nginx-run && exec nginx -c /etc/nginx/motex.conf -g 'daemon off;'"]
    volumes:
      - ./nginx.conf:/etc/nginx/motex.conf:ro
    ports:
      - "8080:80"
    ulimits:
      nofile: { soft: 65536, hard: 65536 }
    depends_on:
      motexd1: { condition: service_healthy }
      motexd2: { condition: service_healthy }
      motexd3: { condition: service_healthy }
    healthcheck:
      test: ["CMD", "curl", "-fsS", "-o", "/dev/null", "http://127.0.0.1/nginx-health"]
      interval: 10s
      timeout: 3s
      retries: 3
    restart: unless-stopped

volumes:
  library: {}

secrets:
  motex_token:
    file: ./secrets/motex_token
  motex_cursor_key:                 # openssl rand -hex 32 > docker/secrets/motex_cursor_key
    file: ./secrets/motex_cursor_key
