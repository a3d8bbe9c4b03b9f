#!/usr/bin/env bash
# ctest blender_mesh_cache: the README "Blender" workflow in headless Blender. A demo texture,
# `motex synth -o out.pc2`, `motex export-base -o base.obj`, then tests/blender/mesh_cache_check.py
# inside Blender compares the Mesh Cache modifier's evaluated vertices with the PC2.
# Blender (Debian: 182 packages, ~220 MB download, ~760 MB installed) is not in CI's image:
# without it the test prints "SKIPPED: missing <blender>" and exits 77 (ctest: skipped).
#   blender_mesh_cache.sh MOTEX_EXE SOURCE_DIR        BLENDER=/path/to/blender overrides
set -euo pipefail
motex=$1 src=$2
blender=${BLENDER:-/usr/bin/blender}
if [[ ! -x $blender ]]; then
    echo "SKIPPED: missing $blender"
    exit 77
fi
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT
"$motex" demo drape -o "$t/drape" >/dev/null 2>&1
"$motex" build "$t/drape" -o "$t/drape.mtex" >/dev/null 2>&1
"$motex" synth "$t/drape.mtex" --seed 4 --frames 240 -o "$t/out.pc2"
"$motex" export-base "$t/drape.mtex" -o "$t/base.obj" 2>/dev/null
fps=$("$motex" info "$t/drape.mtex" --json | python3 -c 'import json, sys; print(json.load(sys.stdin)["fps"])')
"$blender" -b --factory-startup --python-exit-code 1 --python "$src/tests/blender/mesh_cache_check.py" -- \
    "$t/base.obj" "$t/out.pc2" "$fps"
