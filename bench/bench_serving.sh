#!/usr/bin/env bash
# bench_serving.sh: motexd's frames endpoint against nginx serving the same bytes as a static file.
#
#   bench/bench_serving.sh [--build DIR] [--n 300] [--seed 7] [--duration 10] [--conns "1 64 1000"]
#                          [--texture pdance|flag] [--threads 2] [--distinct-seeds] [--server-threads N]
#
# 1. starts motexd (DIR/server/motexd, default build dir: build-client, else build) on a loopback
#    port over a temp library: pdance (the .mtex bench_load cached in DIR/bench, built from
#    ../shared/data/pdance with `motex build` if missing) or the demo flag;
# 2. curls GET /v1/textures/ID/frames?n=N&seed=S once to a file (and checks a second response is
#    byte-identical: same n + seed = same bytes);
# 3. starts Debian's nginx (daemon off, in the background, temp prefix, loopback port) serving that
#    file;
# 4. runs wrk (threads 2; 1 for concurrency 1) for --duration seconds per concurrency against both,
#    and prints a markdown table: requests/s, MB/s, p99 latency, and motexd/nginx.
#    Repeating one URL hits motexd's response cache (--response-cache-bytes: a body is cached
#    from its second request), so that column measures serving cached bytes; --distinct-seeds
#    adds a motexd run per concurrency in which every request has its own seed (a wrk Lua script):
#    different frames, never the cache, every body computed (one recording pass for n <= 4096,
#    else two player passes + copies).
#    --cpu adds, per run, the CPU time per request of the server (all its threads; nginx: master
#    and workers) and of wrk, from /proc/PID/stat and wrk's rusage: a steadier measure than
#    requests/s on a shared host (it does not count the time another tenant holds a core).
# Both servers are stopped on exit (trap), whatever happens.
set -euo pipefail

HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
BUILD=""
N=300
SEED=7
DURATION=10
CONNS="1 64 1000"
TEXTURE=""
THREADS=2
SERVER_THREADS=0
DISTINCT=0
CPU=0
NGINX=${NGINX:-/usr/sbin/nginx}

. "$HERE/lib.sh"
bench_options "build=BUILD n=N seed=SEED duration=DURATION conns=CONNS texture=TEXTURE threads=THREADS
               server-threads=SERVER_THREADS distinct-seeds!DISTINCT cpu!CPU" "$@"

if [[ -z $BUILD ]]; then
    for d in build-client build build-server; do
        if [[ -x $ROOT/$d/server/motexd ]]; then BUILD=$ROOT/$d; break; fi
    done
fi
MOTEXD=$BUILD/server/motexd
MOTEX=$BUILD/cli/motex
[[ -x $MOTEXD ]] || { echo "bench_serving: motexd not found (pass --build DIR)" >&2; exit 1; }
[[ -x $NGINX ]] || { echo "bench_serving: nginx not found at $NGINX (apt-get install -y nginx)" >&2; exit 1; }
if ! command -v wrk >/dev/null; then
    echo "bench_serving: installing wrk" >&2
    apt-get install -y wrk >/dev/null 2>&1 || { apt-get update >/dev/null && apt-get install -y wrk >/dev/null; }
fi
command -v curl >/dev/null || { echo "bench_serving: curl is required" >&2; exit 1; }

TMP=$(mktemp -d /tmp/bench_serving.XXXXXX)
MOTEXD_PID=""
NGINX_PID=""
cleanup() {
    local rc=$?
    [[ -n $NGINX_PID ]] && kill -TERM "$NGINX_PID" 2>/dev/null || true
    [[ -n $MOTEXD_PID ]] && kill -TERM "$MOTEXD_PID" 2>/dev/null || true
    for pid in $NGINX_PID $MOTEXD_PID; do
        for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -KILL "$pid" 2>/dev/null || true
        wait "$pid" 2>/dev/null || true
    done
    rm -rf "$TMP"
    exit $rc
}
trap cleanup EXIT
trap 'exit 130' INT TERM

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

ulimit -n "$(ulimit -Hn)" 2>/dev/null || true
mkdir -p "$TMP/library" "$TMP/www" "$TMP/nginx/logs"

# ---- texture ----
DEMO=()
if [[ -z $TEXTURE || $TEXTURE == pdance ]]; then
    CACHE=$BUILD/bench/bench_load_pdance.mtex
    SRC=${MOTEX_SHARED_DATA:-$ROOT/../shared/data}/pdance
    if [[ ! -f $CACHE && -d $SRC && -x $MOTEX ]]; then
        echo "bench_serving: building pdance.mtex from $SRC (cached at $CACHE)" >&2
        "$MOTEX" build "$SRC" -o "$CACHE.tmp.mtex" -q && mv "$CACHE.tmp.mtex" "$CACHE"
    fi
    if [[ -f $CACHE ]]; then
        cp "$CACHE" "$TMP/library/pdance.mtex"
        TEXTURE=pdance
    else
        [[ $TEXTURE == pdance ]] && { echo "bench_serving: no pdance data" >&2; exit 1; }
        TEXTURE=flag
        DEMO=(--demo)
    fi
else
    DEMO=(--demo)
fi

# ---- motexd ----
MAXC=0; for c in $CONNS; do ((c > MAXC)) && MAXC=$c; done
# wrk keeps every connection open; with pacers an idle connection waits in the parker and a body is
# written by a pacer, so motexd's own default pool serves (--server-threads N sets one; with
# `--pacers 0` in MOTEXD_ARGS size it above the highest concurrency). A stream slot per response.
THREAD_ARGS=()
((SERVER_THREADS > 0)) && THREAD_ARGS=(--threads "$SERVER_THREADS")
# shellcheck disable=SC2086
start_motexd "$MOTEXD" "$TMP" --library "$TMP/library" "${DEMO[@]}" "${THREAD_ARGS[@]}" \
    --max-streams $((MAXC + 100)) --max-frames $((N > 10000 ? N : 10000)) ${MOTEXD_ARGS:-}
PATH_Q="/v1/textures/$TEXTURE/frames?n=$N&seed=$SEED"
curl -fsS -o "$TMP/www/frames.bin" "$MOTEXD_URL$PATH_Q"
curl -fsS -o "$TMP/frames2.bin" "$MOTEXD_URL$PATH_Q"
cmp -s "$TMP/www/frames.bin" "$TMP/frames2.bin" || { echo "bench_serving: two identical requests gave different bytes" >&2; exit 1; }
BYTES=$(stat -c %s "$TMP/www/frames.bin")

# ---- nginx ----
NPORT=$(free_port)
USER_LINE=""
[[ $(id -u) == 0 ]] && USER_LINE="user root;"
cat >"$TMP/nginx/nginx.conf" <<EOF
$USER_LINE
worker_processes auto;
pid $TMP/nginx/nginx.pid;
error_log $TMP/nginx/logs/error.log warn;
events { worker_connections 8192; }
http {
    access_log off;
    sendfile on;
    tcp_nopush on;
    tcp_nodelay on;
    keepalive_requests 100000;
    client_body_temp_path $TMP/nginx/client_body;
    proxy_temp_path $TMP/nginx/proxy;
    fastcgi_temp_path $TMP/nginx/fastcgi;
    uwsgi_temp_path $TMP/nginx/uwsgi;
    scgi_temp_path $TMP/nginx/scgi;
    server {
        listen 127.0.0.1:$NPORT backlog=4096;
        location = /frames.bin {
            root $TMP/www;
            default_type application/vnd.motex.stream;
        }
    }
}
EOF
"$NGINX" -p "$TMP/nginx" -c "$TMP/nginx/nginx.conf" -g 'daemon off;' >"$TMP/nginx/logs/stderr.log" 2>&1 &
NGINX_PID=$!
wait_http "http://127.0.0.1:$NPORT/frames.bin" || { cat "$TMP/nginx/logs/"* >&2; exit 1; }
cmp -s "$TMP/www/frames.bin" <(curl -fsS "http://127.0.0.1:$NPORT/frames.bin") || { echo "bench_serving: nginx bytes differ" >&2; exit 1; }

# ---- wrk ----
# CPU clock ticks (user + system) the processes PIDS... have used so far.
cpu_ticks() {
    local total=0 pid f
    for pid in "$@"; do
        f=$(cut -d')' -f2- "/proc/$pid/stat" 2>/dev/null) || continue
        read -r -a st <<<"$f"
        total=$((total + st[11] + st[12]))   # utime, stime (fields 14, 15)
    done
    echo "$total"
}
# Prints "req_per_s MB_per_s p99_ms errors server_us_per_req wrk_us_per_req" for one run against
# the server whose processes are SERVER_PIDS (the CPU columns are 0 without --cpu).
run_wrk() {   # URL CONNS SERVER_PIDS [LUA_SCRIPT]
    local url=$1 c=$2 pids=$3 t=$THREADS out script=() before=0 after=0
    ((c < t)) && t=$c
    [[ -n ${4:-} ]] && script=(-s "$4")
    # shellcheck disable=SC2086
    ((CPU)) && before=$(cpu_ticks $pids)
    out=$(python3 -c 'import resource, subprocess, sys
p = subprocess.run(sys.argv[1:], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
r = resource.getrusage(resource.RUSAGE_CHILDREN)
print(p.stdout)
print(f"wrk-cpu-seconds: {r.ru_utime + r.ru_stime:.3f}")' \
        wrk -t"$t" -c"$c" -d"${DURATION}s" --timeout 10s --latency "${script[@]}" "$url") || true
    # shellcheck disable=SC2086
    ((CPU)) && after=$(cpu_ticks $pids)
    echo "$out" >>"$TMP/wrk.log"
    python3 - "$out" "$((after - before))" "$(getconf CLK_TCK)" "$CPU" <<'PY'
import re, sys
out = sys.argv[1]
server_ticks, hz, cpu = int(sys.argv[2]), int(sys.argv[3]), sys.argv[4] == "1"
def num(pattern, default="0"):
    m = re.search(pattern, out)
    return m.group(1) if m else default
rps = float(num(r"Requests/sec:\s+([\d.]+)"))
m = re.search(r"Transfer/sec:\s+([\d.]+)([KMG]?B)", out)
mb = 0.0
if m:
    mb = float(m.group(1)) * {"B": 1 / 2**20, "KB": 1 / 2**10, "MB": 1, "GB": 2**10}[m.group(2)]
    mb *= 2**20 / 1e6   # wrk's MB are MiB; report MB (10^6)
p99 = "n/a"
m = re.search(r"99%\s+([\d.]+)(us|ms|s)\b", out)
if m:
    v = float(m.group(1)) * {"us": 1e-3, "ms": 1, "s": 1e3}[m.group(2)]
    p99 = f"{v:.2f}"
errs = 0
m = re.search(r"Non-2xx or 3xx responses:\s+(\d+)", out)
if m: errs += int(m.group(1))
m = re.search(r"Socket errors: connect (\d+), read (\d+), write (\d+), timeout (\d+)", out)
if m: errs += sum(int(x) for x in m.groups())
m = re.search(r"(\d+) requests in ([\d.]+)(m?s)", out)
requests = int(m.group(1)) if m else 0
wrk_cpu = float(num(r"wrk-cpu-seconds: ([\d.]+)"))
per = lambda seconds: f"{1e6 * seconds / requests:.0f}" if cpu and requests else "0"
print(f"{rps:.0f} {mb:.1f} {p99} {errs} {per(server_ticks / hz)} {per(wrk_cpu)}")
PY
}

# Every request its own seed: wrk thread t sends seeds 1000 + t + k * THREADS, k = 1, 2, ...
cat >"$TMP/seeds.lua" <<EOF
local threads = 0
function setup(thread) thread:set("tid", threads); threads = threads + 1 end
function init(args) n = 0 end
function request()
  n = n + 1
  return wrk.format(nil, string.format("/v1/textures/$TEXTURE/frames?n=$N&seed=%d", 1000 + tid + n * $THREADS))
end
EOF

echo "bench_serving: $TEXTURE, frames?n=$N&seed=$SEED = $BYTES bytes per response; wrk ${DURATION}s per run; $(nproc) CPUs" >&2
printf '\n`GET %s` (%s bytes) from motexd vs. the same bytes as a static file from nginx %s; wrk, %s s per run, %d threads, %s CPUs, loopback.\n' \
    "$PATH_Q" "$BYTES" "$("$NGINX" -v 2>&1 | sed 's/.*nginx\///')" "$DURATION" "$THREADS" "$(nproc)"
echo "The repeated-URL motexd columns are served from motexd's response cache (a body is cached from its second request; --response-cache-bytes)."
((DISTINCT)) && printf 'Distinct-seed columns: every request asks for its own seed (frames?n=%s&seed=1000+k): no two responses are the same bytes, none comes from the cache; ratio against the same nginx run.\n' "$N"
echo
HEAD="| concurrency | motexd req/s | motexd MB/s | motexd p99 ms | nginx req/s | nginx MB/s | nginx p99 ms | motexd/nginx (req/s) | errors (motexd/nginx) |"
RULE="|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
if ((DISTINCT)); then
    HEAD="$HEAD motexd req/s, distinct seeds | MB/s | p99 ms | errors | distinct/nginx (req/s) |"
    RULE="$RULE---:|---:|---:|---:|---:|"
fi
if ((CPU)); then
    HEAD="$HEAD CPU µs/request: motexd | nginx |"
    RULE="$RULE---:|---:|"
    ((DISTINCT)) && { HEAD="$HEAD motexd, distinct |"; RULE="$RULE---:|"; }
    HEAD="$HEAD wrk vs motexd | wrk vs nginx |"
    RULE="$RULE---:|---:|"
fi
echo "$HEAD"
echo "$RULE"
nginx_pids() { echo "$NGINX_PID $(pgrep -P "$NGINX_PID" | tr '\n' ' ')"; }
for c in $CONNS; do
    read -r m_rps m_mb m_p99 m_err m_us m_wrk < <(run_wrk "$MOTEXD_URL$PATH_Q" "$c" "$MOTEXD_PID")
    read -r n_rps n_mb n_p99 n_err n_us n_wrk < <(run_wrk "http://127.0.0.1:$NPORT/frames.bin" "$c" "$(nginx_pids)")
    ratio=$(python3 -c "print(f'{($m_rps / $n_rps) if $n_rps else 0:.2f}')")
    row="| $c | $m_rps | $m_mb | $m_p99 | $n_rps | $n_mb | $n_p99 | $ratio | $m_err / $n_err |"
    if ((DISTINCT)); then
        read -r d_rps d_mb d_p99 d_err d_us _ < <(run_wrk "$MOTEXD_URL$PATH_Q" "$c" "$MOTEXD_PID" "$TMP/seeds.lua")
        d_ratio=$(python3 -c "print(f'{($d_rps / $n_rps) if $n_rps else 0:.2f}')")
        row="$row $d_rps | $d_mb | $d_p99 | $d_err | $d_ratio |"
    fi
    if ((CPU)); then
        row="$row $m_us | $n_us |"
        ((DISTINCT)) && row="$row $d_us |"
        row="$row $m_wrk | $n_wrk |"
    fi
    echo "$row"
done
