#!/usr/bin/env bash
# ctest blender_mesh_cache / blender_mesh_cache_morph_sphere: the README "Blender" workflow in
# headless Blender 3.4 (Debian's package; scripts/install-deps.sh installs it), a few seconds.
#   demo (default): a glTF source with a node transform and UVs made from a demo
#       (tests/blender/transform_glb.py); the OBJ route (`motex export-base --space world -o
#       base.obj`, the world-space PC2 as is) and the GLB route (`motex export-base -o base.glb`
#       imported with Blender's glTF importer, the local-space PC2 through Mesh Cache, checked
#       against the PC2 and, through the object's matrix_world, against `synth --space world`).
#   morph-sphere: the GLB route on the original AnimatedMorphSphere.gltf of ../shared/data (its
#       node scales by 100: issue 16's case), the source file itself imported, not a motex export.
# tests/blender/mesh_cache_check.py runs inside Blender and does the comparing.
# Skips (exit 77, "SKIPPED: missing <path>"): without Blender; without numpy, which Blender's
# glTF importer needs and Debian's blender package does not pull in (the OBJ route has run
# then); morph-sphere without the shared data.
#   blender_mesh_cache.sh MOTEX_EXE SOURCE_DIR [demo | morph-sphere SHARED_DATA_DIR]
#   BLENDER=/path/to/blender overrides
set -euo pipefail
motex=$1 src=$2 mode=${3:-demo}
blender=${BLENDER:-/usr/bin/blender}
numpy=/usr/lib/python3/dist-packages/numpy
if [[ ! -x $blender ]]; then
    echo "SKIPPED: missing $blender"
    exit 77
fi
t=$(mktemp -d)
trap 'rm -rf "$t"' EXIT

check() {   # check BASE PC2 FPS [WORLD.pc2]: mesh_cache_check.py in Blender, its log on failure
    if ! "$blender" -b --factory-startup --python-exit-code 1 --python "$src/tests/blender/mesh_cache_check.py" \
        -- "$@" >"$t/blender.log" 2>&1; then
        cat "$t/blender.log"
        echo "FAILED: mesh_cache_check.py $*"
        exit 1
    fi
    grep -E "^(scene frame|mesh cache check|uv layers)" "$t/blender.log"
}
fps_of() { "$motex" info "$1" --json | python3 -c 'import json, sys; print(json.load(sys.stdin)["fps"])'; }
need_numpy() {
    if [[ ! -d $numpy ]]; then
        echo "Blender's glTF importer needs python3-numpy (scripts/install-deps.sh installs it)"
        echo "SKIPPED: missing $numpy"
        exit 77
    fi
}

if [[ $mode == morph-sphere ]]; then
    gltf=$4/morph-sphere/gltf/AnimatedMorphSphere.gltf
    if [[ ! -f $gltf ]]; then
        echo "SKIPPED: missing $gltf"
        exit 77
    fi
    need_numpy
    "$motex" build "$gltf" -o "$t/sphere.mtex" -q >/dev/null
    "$motex" info "$t/sphere.mtex" | grep -A3 "node transform"
    "$motex" synth "$t/sphere.mtex" --seed 5 --frames 120 -o "$t/local.pc2"
    "$motex" synth "$t/sphere.mtex" --seed 5 --frames 120 --space world -o "$t/world.pc2"
    check "$gltf" "$t/local.pc2" "$(fps_of "$t/sphere.mtex")" "$t/world.pc2"
    exit 0
fi

# One glTF source whose node is translated, rotated and scaled non-uniformly, with UVs, made
# from a demo (40 frames: the build takes about 2 s).
"$motex" demo drape --frames 40 -o "$t/drape.glb" >/dev/null 2>&1
python3 "$src/tests/blender/transform_glb.py" "$t/drape.glb" "$t/moved.glb"
"$motex" build "$t/moved.glb" -o "$t/moved.mtex" -q >/dev/null
fps=$(fps_of "$t/moved.mtex")
"$motex" synth "$t/moved.mtex" --seed 6 --frames 120 -o "$t/local.pc2"
"$motex" synth "$t/moved.mtex" --seed 6 --frames 120 --space world -o "$t/world.pc2"

# OBJ route: an OBJ has no place for the node matrix, so base and PC2 in world space.
"$motex" export-base "$t/moved.mtex" --space world -o "$t/base.obj" 2>/dev/null
check "$t/base.obj" "$t/world.pc2" "$fps"
grep -q "^uv layers: 1" "$t/blender.log" || { echo "FAILED: the imported base.obj has no UV layer"; exit 1; }

# GLB route: the base in local space with the node matrix on its node, the local PC2.
need_numpy
"$motex" export-base "$t/moved.mtex" -o "$t/base.glb" 2>/dev/null
check "$t/base.glb" "$t/local.pc2" "$fps" "$t/world.pc2"
grep -q "^uv layers: 1" "$t/blender.log" || { echo "FAILED: the imported base.glb has no UV layer"; exit 1; }
