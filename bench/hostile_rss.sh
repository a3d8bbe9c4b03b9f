#!/usr/bin/env bash
# Peak RSS (VmHWM) of motexd across single hostile requests (issue 10): each request runs against
# a fresh motexd, and the table shows VmHWM before and after it.
#   bench/hostile_rss.sh [--build DIR] [--mtex FILE.mtex]
# Default texture: a horse-gallop build (../shared/data) if FILE is not given.
set -euo pipefail
build=build
mtex=""
. "$(dirname "$0")/lib.sh"
bench_options "build=build mtex=mtex" "$@"
work=$(mktemp -d)
trap 'kill ${MOTEXD_PID:-} 2>/dev/null || true; rm -rf "$work"' EXIT
mkdir -p "$work/lib"
if [ -z "$mtex" ]; then
  "$build/cli/motex" build ../shared/data/horse-gallop -o "$work/lib/t.mtex" --threads 1 >/dev/null 2>&1
else
  cp "$mtex" "$work/lib/t.mtex"
fi
hwm() { awk '/VmHWM/ {print int($2/1024)}' /proc/$1/status; }
run() {   # name, a shell function using $port
  local name="$1" fn="$2"
  start_motexd "$build/server/motexd" "$work" --library "$work/lib" --threads 64
  pid=$MOTEXD_PID port=${MOTEXD_URL##*:}
  local before after t0 t1 out
  before=$(hwm $pid)
  t0=$(date +%s.%N)
  out=$($fn 2>&1 | tail -1)
  t1=$(date +%s.%N)
  after=$(hwm $pid)
  printf '| %s | %s | %s | %s | %.1f | %s |\n' "$name" "$before" "$after" "$((after - before))" "$(echo "$t1 - $t0" | bc)" "$out"
  kill $pid; wait $pid 2>/dev/null || true
}
get() { curl -s -o /dev/null -w '%{http_code} %{size_download}B' "$@"; }
frames() { echo "http://127.0.0.1:$port/v1/textures/t/frames?seed=1&$1"; }
ranges() { seq 0 "$2" "$3" | awk -v p="$1" '{printf "%s%d-%d", (NR>1?",":p), $1, $1}'; }
spaces() { head -c "$1" /dev/zero | tr '\0' ' '; }
t_pc2() { get "$(frames 'n=10000&format=pc2')"; }
t_stream() { get "$(frames 'n=10000')"; }
t_glb() { get "$(frames 'n=10000&format=glb')"; }
t_glb_small() { get "$(frames 'n=120&format=glb')"; }
t_ranges390() { get -H "Range: $(ranges bytes= 1000 389000)" "$(frames 'n=10000')"; }
t_ranges16() { get -H "Range: $(ranges bytes= 100000 1500000)" "$(frames 'n=10000')"; }
t_chunked() {
  spaces 200000000 | curl -s -o /dev/null -w '%{http_code}' -H 'Transfer-Encoding: chunked' \
    -H 'Content-Type: application/json' --data-binary @- "http://127.0.0.1:$port/v1/sessions"
}
t_gzip() {
  spaces 600000000 | gzip -1 | curl -s -o /dev/null -w '%{http_code}' -H 'Content-Encoding: gzip' \
    -H 'Content-Type: application/json' --data-binary @- "http://127.0.0.1:$port/v1/sessions"
}
echo "| request | VmHWM before (MB) | after (MB) | growth (MB) | seconds | answer |"
echo "|---|---|---|---|---|---|"
run "frames n=10000 format=pc2" t_pc2
run "frames n=10000 format=stream" t_stream
run "frames n=10000 format=glb" t_glb
run "frames n=120 format=glb" t_glb_small
run "390 one-byte ranges of n=10000" t_ranges390
run "16 one-byte ranges of n=10000" t_ranges16
run "200 MB chunked POST /v1/sessions" t_chunked
run "gzip body (600 MB inflated) POST /v1/sessions" t_gzip
