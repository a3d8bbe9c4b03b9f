#!/usr/bin/env bash
# Long fuzzing, one target at a time (nice -n 10): fuzz/campaign.sh SECONDS [BUILD] [TARGET...]
# Fork mode (-fork=1) keeps going after a crash, OOM or timeout, so one run reports all of
# them; crash inputs land in BUILD/fuzz-artifacts/<target>/, logs in BUILD/fuzz-logs/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:?seconds per target}
build=${2:-build-asan}
shift $(($# < 2 ? $# : 2))
targets=("$@")
((${#targets[@]})) || targets=(mtex_open stream weights cursor tar gltf obj pc2 query ranges)
mkdir -p "$build/fuzz-logs"
for t in "${targets[@]}"; do
    bin=$build/fuzz/fuzz_$t
    [[ -x $bin ]] || { echo "$t: not built, skipped"; continue; }
    mkdir -p "$build/fuzz-corpus/$t" "$build/fuzz-artifacts/$t"
    echo "$(date -u +%T) $t: ${seconds} s"
    ASAN_OPTIONS=detect_leaks=1 nice -n 10 "$bin" -fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1 \
        -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=1024 -timeout=10 \
        -artifact_prefix="$build/fuzz-artifacts/$t/" "$build/fuzz-corpus/$t" "fuzz/corpus/$t" \
        >"$build/fuzz-logs/$t.log" 2>&1 || true
    # The last progress line: total execs, coverage, oom/timeout/crash counts.
    grep -E '^#[0-9]+: cov:' "$build/fuzz-logs/$t.log" | tail -1 || true
    ls "$build/fuzz-artifacts/$t" | sed 's/^/    artifact: /' || true
done
