#!/usr/bin/env bash
# Installs dependencies, builds, and runs every test (C++ units, end-to-end, server integration,
# failover through nginx, the browser test in headless Chromium) through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
cd build
ctest --output-on-failure --parallel 2 --timeout 900 "$@"
