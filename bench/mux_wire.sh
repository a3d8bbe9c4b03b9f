#!/usr/bin/env bash
# Bytes on the wire per instance of a multiplexed live stream (/v1/textures/{id}/streams,
# proto/STREAM.md) against a single live stream, for each encoding and K: does every instance
# keep its 30 frames a second, and does the stream end early (END limit: the reader, here curl
# into a file, fell behind the send budget)? One motexd on loopback with the demo flag.
#
#   bench/mux_wire.sh [--seconds 6] [--port 18556]
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/lib.sh
seconds=6 port=18556
bench_options "seconds=seconds port=port" "$@"
dir=$(mktemp -d)
trap 'kill "$pid" 2>/dev/null || true; rm -rf "$dir"' EXIT
mkdir -p "$dir/lib"
build/server/motexd --library "$dir/lib" --demo --port "$port" >"$dir/motexd.log" 2>&1 &
pid=$!
wait_http "http://127.0.0.1:$port/readyz" || { echo "motexd did not start" >&2; exit 1; }
echo "| encoding | K | bytes / s per instance | frames / s per instance | instances ended early |"
echo "|---|---:|---:|---:|---:|"
for enc in draco delta weights; do
    for k in 1 16 256 1024; do
        if [[ $k == 1 ]]; then url="stream?seed=1"; else url="streams?instances=$k&seed=1"; fi
        curl -s --max-time "$seconds" "http://127.0.0.1:$port/v1/textures/flag/$url&encoding=$enc" -o "$dir/s.bin" || true
        python3 - "$dir/s.bin" "$enc" "$k" "$seconds" <<'PY'
import struct, sys
b = open(sys.argv[1], 'rb').read()
enc, k, sec = sys.argv[2], int(sys.argv[3]), float(sys.argv[4])
p, frames, ends = 8, 0, 0
while p + 8 <= len(b):
    length, kind, _ = struct.unpack_from('<IHH', b, p)
    if p + 8 + length > len(b):
        break
    frames += kind == 2
    ends += kind == 4
    p += 8 + length
print(f"| {enc} | {k} | {len(b) / sec / k:.0f} | {frames / sec / k:.1f} | {ends} |")
PY
    done
done
