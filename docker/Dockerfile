# motexd container image.
#
#   docker build -f docker/Dockerfile -t motexd .          (context: the repository root)
#   docker run --rm -p 8080:8080 -v motex-library:/library motexd --demo
#
# Stages: web (the static viewer, web/dist), build (Debian 12 toolchain + -dev packages,
# CMake/Ninja, tests and benches off, no -march=native so the image runs on any x86-64; the
# cost matrix still runs its AVX-512 or AVX2 kernel where the CPU has one: core/offline/isa.h),
# runtime (debian:12-slim with only the shared libraries motexd links, curl for HEALTHCHECK,
# a non-root user). Extra motexd flags go after the image name; limits can also be set
# with MOTEXD_* environment variables (see server/config.h), e.g. -e MOTEXD_MAX_STREAMS=5000.

# ---- web viewer ----------------------------------------------------------------------------
FROM node:20-bookworm-slim AS web
WORKDIR /src/web
COPY web/package.json web/package-lock.json ./
RUN npm ci --omit=dev --no-audit --no-fund
COPY web/ ./
# The viewer vendors the motex-client package's modules (web/build.mjs).
COPY clients/js/src/ /src/clients/js/src/
RUN node build.mjs

# ---- build ---------------------------------------------------------------------------------
FROM debian:12 AS build
ARG DEBIAN_FRONTEND=noninteractive
RUN apt-get update && apt-get install -y --no-install-recommends \
        build-essential cmake ninja-build pkg-config \
        libdraco-dev libcpp-httplib-dev libtinygltf-dev libtinyobjloader-dev libxxhash-dev \
        libcli11-dev nlohmann-json3-dev libglm-dev libstb-dev catch2 \
        libssl-dev zlib1g-dev libbrotli-dev \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY CMakeLists.txt ./
COPY cmake/ cmake/
COPY core/ core/
COPY include/ include/
COPY lib/ lib/
COPY proto/ proto/
COPY cli/ cli/
COPY server/ server/
COPY bench/ bench/
COPY tests/ tests/
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
          -DMOTEX_NATIVE=OFF -DMOTEX_BUILD_TESTS=OFF -DMOTEX_BUILD_BENCH=OFF \
    && cmake --build build --target motexd motex \
    && strip build/server/motexd build/cli/motex

# ---- runtime -------------------------------------------------------------------------------
FROM debian:12-slim AS runtime
ARG DEBIAN_FRONTEND=noninteractive
# Runtime libraries of motexd/motex, exactly what they link (ldd; ctest dockerfile_runtime_libs
# checks this list against the built binaries): libdraco7, libcpp-httplib0.11 (pulls libssl3,
# brotli), libtinyobjloader2rc10, libxxhash0; libstdc++6 and zlib are in the base image
# (tinygltf and stb are compiled in). curl: HEALTHCHECK.
RUN apt-get update && apt-get install -y --no-install-recommends \
        libdraco7 libcpp-httplib0.11 libtinyobjloader2rc10 libxxhash0 \
        curl ca-certificates tini \
    && rm -rf /var/lib/apt/lists/* \
    && groupadd --system --gid 10001 motex \
    && useradd --system --uid 10001 --gid motex --home-dir /nonexistent --shell /usr/sbin/nologin motex \
    && mkdir -p /library && chown motex:motex /library
COPY --from=build /src/build/server/motexd /usr/local/bin/motexd
COPY --from=build /src/build/cli/motex /usr/local/bin/motex
COPY --from=web /src/web/dist /usr/share/motex/web
ENV MOTEXD_WEB_ROOT=/usr/share/motex/web
VOLUME ["/library"]
USER motex:motex
EXPOSE 8080
# /readyz is 503 while the library loads and during shutdown; /healthz only says "alive".
HEALTHCHECK --interval=10s --timeout=3s --start-period=30s --retries=3 \
    CMD curl -fsS -o /dev/null http://127.0.0.1:8080/readyz || exit 1
# SIGTERM: motexd stops accepting, sends END "shutdown" (with cursors) on live streams, exits 0.
# tini reaps children and forwards signals; give `docker stop -t` more than --shutdown-grace (5 s).
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/bin/tini", "--", "motexd", "--library", "/library", "--host", "0.0.0.0", "--port", "8080"]
CMD []
