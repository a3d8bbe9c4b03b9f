#!/usr/bin/env bash
# Installs dependencies, builds, and runs motexd on the built-in demo textures with the viewer:
# open http://127.0.0.1:${PORT:-8080}/ in a browser.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
mkdir -p library
echo "motex: viewer at http://${HOST:-127.0.0.1}:${PORT:-8080}/"
exec build/server/motexd --library library --demo --host "${HOST:-127.0.0.1}" --port "${PORT:-8080}" --web-root web/dist
