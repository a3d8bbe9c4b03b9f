#!/usr/bin/env bash
# CI: installs dependencies, then builds and tests motex three ways, timing each phase:
#   1. Release (build/): every test (C++ units, end-to-end, server integration, failover
#      through nginx, the browser test in headless Chromium) through ctest.
#   2. ASan + UBSan + LeakSanitizer, clang-14 (build-asan/, CMakePresets.json "debug-asan"): the
#      whole suite again but the longest quality measurements (MOTEX_ASAN_SKIP: 2,000-frame
#      walks analyzed, and the glTF-Validator on 2,000-frame GLBs; ~430 s of ASan test time, the
#      same code paths as the shorter cases that do run; and the headless-Chromium and Blender
#      tests, ~330 s, whose motexd paths the C++ server tests and client_js cover under ASan;
#      all run in the Release phase), then the fuzz targets' regression inputs and MOTEX_FUZZ_SECONDS (20) of
#      fuzzing per target (ctest label "fuzz").
#   3. TSan, clang-14 (build-tsan/, preset "tsan"): the concurrency tests (motexd, sessions,
#      streams, writer gate, worker pool, morph cache: MOTEX_TSAN_TESTS).
# The sanitizer phases run with MOTEX_TEST_SCALE=0.25 (long played walks a quarter as long:
# tests/test_support.h `test::scaled`), build with -Werror (the presets), and TSan ignores the
# interceptor calls of Debian's uninstrumented cpp-httplib (scripts/tsan.supp).
# A test skipped although it could run here (its "SKIPPED: missing <path>" exists) fails the run
# (scripts/check-skips.py); so does any sanitizer report, also from the motexd and motex processes
# the tests start (reports go to build-*/sanitizer-logs/, printed at the end).
#
#   scripts/test.sh [ctest args for the Release run]     MOTEX_CI_PHASES="format release asan fuzz tsan"
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
# ccache: paths inside the checkout are hashed relative to it, and the working directory is not
# hashed, so a fresh clone in another folder reuses what a developer's builds cached.
export CCACHE_BASEDIR=$root CCACHE_NOHASHDIR=1
phases=${MOTEX_CI_PHASES:-format release asan fuzz tsan}
# ctest names (-E): the long pure-measurement cases, left to the Release phase (header above).
asan_skip=${MOTEX_ASAN_SKIP:-'^test_frame_terms:frame terms: (demo (collapse|performer)|pdance)$|^test_quality:quality( gap)?: (demo drape, 45 frames|first 20 frames of pdance)|glTF-Validator with 0 errors|^browser_|^blender_'}
tsan_tests=${MOTEX_TSAN_TESTS:-'^test_(server_[a-z]+|writer_gate|worker_pool|player|client|sessions|morph_cache|response_cache|library):'}
jobs=$(nproc)
rc=0
declare -a timing

phase() {   # phase NAME COMMAND...: runs it, records its wall time, remembers a failure
    local name=$1 t0=$SECONDS r=0
    shift
    echo "=== $name"
    "$@" || r=$?
    timing+=("$(printf '%-28s %4d s  %s' "$name" $((SECONDS - t0)) "$([[ $r == 0 ]] && echo ok || echo "FAILED ($r)")")")
    [[ $r == 0 ]] || rc=1
}
on() { [[ " $phases " == *" $1 "* ]]; }

# ctest in DIR with sanitizer reports collected in DIR/sanitizer-logs; fails on any report.
sanitized_ctest() {
    local dir=$1 r=0
    shift
    rm -rf "$dir/sanitizer-logs" && mkdir -p "$dir/sanitizer-logs"
    local logs=$root/$dir/sanitizer-logs
    # The textures the tests build are data: the Release run's (same sources) serve here too, so
    # the builder runs instrumented in its own tests and the fuzzers, not once per fixture.
    local cache=$root/$dir/test-cache
    [[ -d $root/build/test-cache ]] && cache=$root/build/test-cache
    MOTEX_TEST_CACHE_DIR=$cache MOTEX_TEST_SCALE=0.25 \
    ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:log_path=$logs/asan" \
    UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:log_path=$logs/ubsan" \
    TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$root/scripts/tsan.supp:log_path=$logs/tsan" \
        ctest --test-dir "$dir" --output-on-failure --parallel 2 --timeout 900 --output-junit ctest-junit.xml "$@" || r=$?
    python3 scripts/check-skips.py "$dir/ctest-junit.xml" || r=1
    if compgen -G "$logs/*" >/dev/null; then
        echo "sanitizer reports ($dir/sanitizer-logs):"
        for f in "$logs"/*; do echo "--- $f"; head -c 20000 "$f"; done
        r=1
    fi
    return $r
}

release_tests() {
    local r=0
    ctest --test-dir build --output-on-failure --parallel 2 --timeout 900 --output-junit ctest-junit.xml "$@" || r=$?
    python3 scripts/check-skips.py build/ctest-junit.xml || r=1
    return $r
}

build_preset() {   # configure (quietly) and build a preset, only `targets` when given
    local preset=$1
    shift
    cmake --preset "$preset" >/dev/null
    cmake --build --preset "$preset" --parallel "$jobs" ${1:+--target "$@"}
}

fuzz_tests() {   # the fuzzers print their own crash reports: no log_path here
    ASAN_OPTIONS="halt_on_error=1:detect_leaks=1" UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1" \
        ctest --test-dir build-asan --output-on-failure --parallel 2 -L fuzz
}

tsan_targets() {   # the test binaries the TSan regex selects, and the daemon they start
    local t
    echo motexd motex
    for t in tests/test_*.cpp; do
        t=$(basename "$t" .cpp)
        [[ "$t:" =~ ${tsan_tests#^} ]] && echo "$t"
    done
}

phase install-deps bash scripts/install-deps.sh
on format && phase "format: clang-format --check" bash scripts/format.sh --check
if on release; then
    phase "release: build" bash scripts/build.sh
    phase "release: tests" release_tests "$@"
fi
if on asan || on fuzz; then
    phase "asan+ubsan: build" build_preset debug-asan
fi
on asan && phase "asan+ubsan: tests" sanitized_ctest build-asan -LE fuzz -E "$asan_skip"
on fuzz && phase "fuzz: regressions + 20 s each" fuzz_tests
if on tsan; then
    # shellcheck disable=SC2046
    phase "tsan: build" build_preset tsan $(tsan_targets)
    phase "tsan: concurrency tests" sanitized_ctest build-tsan -R "$tsan_tests"
fi

echo "=== timing (wall clock, $(nproc) cores)"
printf '%s\n' "${timing[@]}"
echo "total: ${SECONDS} s"
exit $rc
