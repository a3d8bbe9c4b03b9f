#!/usr/bin/env bash
# Regenerates fuzz/corpus/ from a MOTEX_FUZZ build: fuzz/make-seeds.sh [build-asan]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build-asan}
out=fuzz/corpus
rm -rf "$out"
"$build/fuzz/fuzz_make_seeds" "$out"
# The tar reader's seeds: the OBJ frames as ustar (with a folder) and as GNU tar.
mkdir -p "$out/tar"
tar --format=ustar -C "$out" -cf "$out/tar/frames-ustar.tar" obj-frames
tar --format=gnu -C "$out/obj-frames" -cf "$out/tar/frames-gnu.tar" .
rm -rf "$out/obj-frames"
du -ab "$out" | sort -k2
