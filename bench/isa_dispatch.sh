#!/usr/bin/env bash
# The cost-matrix rate of a portable build (-DMOTEX_NATIVE=OFF: what docker/Dockerfile builds)
# against a -march=native build, same machine, same run, rounds alternating; the portable one
# also capped to each instruction set (MOTEX_ISA), so the table shows what run-time dispatch
# gains over the scalar path that portable builds ran before it. On a shared machine compare the
# per-round ratios (each round runs the four back to back), not the rates.
#
#   bench/isa_dispatch.sh [--rounds 3] [--frames 1000] [--vertices 10000] [--threads 2]
#
# Builds build-portable/ (bench_cost_matrix only) next to build/ (the native build, scripts/build.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
. bench/lib.sh
rounds=3 frames=1000 vertices=10000 threads=2
bench_options "rounds=rounds frames=frames vertices=vertices threads=threads" "$@"
export CCACHE_BASEDIR=$PWD CCACHE_NOHASHDIR=1
cmake --build build --target bench_cost_matrix >/dev/null
cmake -S . -B build-portable -G Ninja -DCMAKE_BUILD_TYPE=Release -DMOTEX_NATIVE=OFF -DMOTEX_BUILD_TESTS=OFF \
    -DCMAKE_CXX_COMPILER_LAUNCHER="$(command -v ccache || true)" >/dev/null
cmake --build build-portable --target bench_cost_matrix >/dev/null

rate() {   # rate BINARY [MOTEX_ISA]: pair·vertex/s of the last optimized row (--threads)
    MOTEX_ISA=${2:-} "$1" --frames "$frames" --vertices "$vertices" --threads "$threads" --ref-frames 20 |
        awk -F'|' '/optimized/ {gsub(/ /, "", $8); r = $8} END {print r}'
}
declare -A sum=() runs=()
labels=("native" "portable" "portable, MOTEX_ISA=avx2" "portable, MOTEX_ISA=scalar")
for ((r = 1; r <= rounds; ++r)); do
    for l in "${labels[@]}"; do
        case $l in
        native) v=$(rate build/bench/bench_cost_matrix) ;;
        portable) v=$(rate build-portable/bench/bench_cost_matrix) ;;
        *avx2) v=$(rate build-portable/bench/bench_cost_matrix avx2) ;;
        *scalar) v=$(rate build-portable/bench/bench_cost_matrix scalar) ;;
        esac
        runs[$l]="${runs[$l]:-}${runs[$l]:+ }$v"
        echo "round $r: $l $v" >&2
    done
done
isa=$(build-portable/bench/bench_cost_matrix --frames 40 --vertices 100 --ref-frames 10 | awk -F'|' '/optimized/ {r = $4} END {print r}')
echo
echo "$frames frames x $vertices vertices, $threads threads, $rounds rounds; portable build's default kernel:$isa"
echo
echo "| build | pair·vertex/s per round | median | ratio to native, per round | median ratio |"
echo "|---|---|---:|---|---:|"
median() { tr ' ' '\n' <<<"$1" | sort -g | awk '{a[NR]=$1} END {print a[int((NR + 1) / 2)]}'; }
read -ra nat <<<"${runs[native]}"
for l in "${labels[@]}"; do
    read -ra v <<<"${runs[$l]}"
    ratios=""
    for ((r = 0; r < ${#v[@]}; ++r)); do
        ratios="$ratios${ratios:+ }$(awk -v a="${v[$r]}" -v b="${nat[$r]}" 'BEGIN {printf "%.2f", a / b}')"
    done
    printf '| %s | %s | %s | %s | %s |\n' "$l" "${runs[$l]}" "$(median "${runs[$l]}")" "$ratios" "$(median "$ratios")"
done
