#!/usr/bin/env bash
# Installs dependencies, builds, and runs every test (C++ units, end-to-end, server integration,
# failover through nginx, the browser test in headless Chromium) through ctest.
# A test skipped although it could run here (its "SKIPPED: missing <path>" exists) fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
cd build
rc=0
ctest --output-on-failure --parallel 2 --timeout 900 --output-junit ctest-junit.xml "$@" || rc=$?
python3 ../scripts/check-skips.py ctest-junit.xml || rc=1
exit $rc
