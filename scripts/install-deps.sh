#!/usr/bin/env bash
# Installs everything motex needs on Debian 12 (run as root): the compilers (gcc; clang-14 for
# the sanitizer and fuzz builds) and libraries from
# Debian's packages, Chromium and nginx for the browser and failover tests, Blender for the
# README "Blender" tests (blender_mesh_cache*: Blender 3.4.1, ~48 s to install, ~760 MB; plus
# python3-numpy, which its glTF importer needs and the package does not depend on), and the npm packages
# of the viewer and the test tools from their lock files.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config git curl ca-certificates
  libdraco-dev libcpp-httplib-dev nlohmann-json3-dev libglm-dev catch2
  libtinyobjloader-dev libtinygltf-dev libcli11-dev libstb-dev libxxhash-dev zlib1g-dev libssl-dev ccache
  chromium nginx-light wrk python3
  clang-14 libclang-rt-14-dev llvm-14 lld-14 clang-format-14
  docker-compose   # compose v1 (1.29): ctest compose_config checks docker/compose.yaml with it
  blender python3-numpy
)
command -v node >/dev/null && command -v npm >/dev/null || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do dpkg -s "$p" >/dev/null 2>&1 || missing+=("$p"); done
if ((${#missing[@]})); then
  echo "install-deps: apt-get install ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# promtool (tests/test_server_metrics.cpp: `promtool check metrics`) from Debian's prometheus
# package, extracted alone: the package with its dependencies is 332 MB installed and ~25 s; the
# one binary is 48 MB and ~3 s (19 MB download), and nothing else of Prometheus is needed.
if ! command -v promtool >/dev/null; then
  echo "install-deps: promtool from Debian's prometheus package -> /usr/local/bin/promtool"
  tmp=$(mktemp -d) && chmod 755 "$tmp"   # readable by apt's _apt user
  (cd "$tmp" && { apt-get download -qq prometheus || { apt-get update -qq && apt-get download -qq prometheus; }; } && dpkg-deb --fsys-tarfile prometheus_*.deb | tar -xO ./usr/bin/promtool >promtool)
  install -m 0755 "$tmp/promtool" /usr/local/bin/promtool
  rm -rf "$tmp"
fi
# nginx-light's package starts a system nginx on port 80; motex never needs it.
systemctl disable --now nginx >/dev/null 2>&1 || true

(cd web && npm ci --no-audit --no-fund --loglevel=error && npm run build --silent)
(cd tests/node && npm ci --no-audit --no-fund --loglevel=error)
(cd clients/js && npm ci --no-audit --no-fund --loglevel=error)
