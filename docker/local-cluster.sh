#!/usr/bin/env bash
# A local three-replica motexd cluster on loopback, for development and failover experiments:
# three motexd processes over ONE library directory, and Debian's nginx in front of them with
# the settings of docker/nginx.conf (rewritten for loopback ports and a private prefix).
#
#   docker/local-cluster.sh start [--library DIR] [--port 18080] [--motexd PATH]
#   docker/local-cluster.sh status
#   docker/local-cluster.sh reload      # SIGHUP every replica: rescan the shared library
#   docker/local-cluster.sh stop
#
# Ports: nginx on PORT (default 18080), replicas on PORT+1, PORT+2, PORT+3. State (pids, logs,
# the generated nginx.conf, the write token) lives in $MOTEX_CLUSTER_DIR (default
# /tmp/motex-local-cluster). The library defaults to $MOTEX_CLUSTER_DIR/library, seeded with
# the demo textures (flag, tree) by the first replica.
#
# How an upload reaches every replica: all three replicas serve the SAME directory. An upload
# through nginx (PUT /v1/textures/ID, with the bearer token in $MOTEX_CLUSTER_DIR/token) lands
# on one replica, which writes ID.mtex into the shared directory atomically (temp file +
# rename, so no replica ever maps a half-written file) and serves it at once. The other two
# watch the directory (inotify; server/library_watch.h) and serve it within ~2 s; a replace or
# delete the same (streams of a deleted texture end with END texture_removed on every replica).
# A build job's state is DIR/.jobs/ID.json, so its URL answers on every replica. `reload`
# (SIGHUP to every replica) is still there for a directory changed while watching was off.
# motexd flags come from the environment: e.g. MOTEXD_LIBRARY_WATCH=off MOTEXD_LIBRARY_POLL=0.5
# (polling, as on a network filesystem) apply to all three replicas.
set -euo pipefail

STATE=${MOTEX_CLUSTER_DIR:-/tmp/motex-local-cluster}
HERE=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
ROOT=$(cd "$HERE/.." && pwd)
NGINX=${NGINX:-/usr/sbin/nginx}

find_motexd() {
    if [[ -n "${MOTEXD:-}" ]]; then echo "$MOTEXD"; return; fi
    for d in build-client build build-server; do
        if [[ -x "$ROOT/$d/server/motexd" ]]; then echo "$ROOT/$d/server/motexd"; return; fi
    done
    echo "local-cluster: motexd not found; build it or set MOTEXD=/path/to/motexd" >&2
    exit 1
}

wait_ready() {   # URL SECONDS
    local url=$1 deadline=$((SECONDS + $2))
    while ((SECONDS < deadline)); do
        if curl -fsS -o /dev/null "$url" 2>/dev/null; then return 0; fi
        sleep 0.2
    done
    return 1
}

alive() { [[ -f "$1" ]] && kill -0 "$(cat "$1")" 2>/dev/null; }

cmd_start() {
    local port=18080 library="" motexd
    while (($#)); do
        case $1 in
            --library) library=$2; shift 2 ;;
            --port) port=$2; shift 2 ;;
            --motexd) MOTEXD=$2; shift 2 ;;
            *) echo "local-cluster: unknown option $1" >&2; exit 2 ;;
        esac
    done
    motexd=$(find_motexd)
    if alive "$STATE/nginx.pid" || alive "$STATE/motexd1.pid"; then
        echo "local-cluster: already running (state in $STATE); run '$0 stop' first" >&2
        exit 1
    fi
    [[ -x "$NGINX" ]] || { echo "local-cluster: nginx not found at $NGINX (apt-get install nginx)" >&2; exit 1; }
    mkdir -p "$STATE/nginx/logs"
    library=${library:-$STATE/library}
    mkdir -p "$library"
    library=$(cd "$library" && pwd)
    echo "$library" > "$STATE/library.path"
    [[ -s "$STATE/token" ]] || head -c 24 /dev/urandom | od -An -tx1 | tr -d ' \n' > "$STATE/token"
    # One cursor MAC key for all replicas: a cursor from one resumes on the others.
    [[ -s "$STATE/cursor_key" ]] || head -c 32 /dev/urandom | od -An -tx1 | tr -d ' \n' > "$STATE/cursor_key"
    echo "$port" > "$STATE/port"

    for i in 1 2 3; do
        local p=$((port + i)) extra=()
        [[ $i == 1 ]] && extra=(--demo)   # the first replica seeds the shared library
        "$motexd" --library "$library" --host 127.0.0.1 --port "$p" --token-file "$STATE/token" \
            --cursor-key-file "$STATE/cursor_key" \
            "${extra[@]}" >>"$STATE/motexd$i.log" 2>&1 &
        echo $! > "$STATE/motexd$i.pid"
        if [[ $i == 1 ]] && ! wait_ready "http://127.0.0.1:$p/readyz" 120; then
            echo "local-cluster: motexd1 did not become ready; see $STATE/motexd1.log" >&2
            cmd_stop; exit 1
        fi
    done
    for i in 2 3; do
        if ! wait_ready "http://127.0.0.1:$((port + i))/readyz" 60; then
            echo "local-cluster: motexd$i did not become ready; see $STATE/motexd$i.log" >&2
            cmd_stop; exit 1
        fi
    done

    # docker/nginx.conf, rewritten for loopback.
    sed -e "s|server motexd1:8080|server 127.0.0.1:$((port + 1))|" \
        -e "s|server motexd2:8080|server 127.0.0.1:$((port + 2))|" \
        -e "s|server motexd3:8080|server 127.0.0.1:$((port + 3))|" \
        -e "s|listen 80;|listen 127.0.0.1:$port;|" \
        -e "s|/tmp/nginx-run|$STATE/nginx|g" \
        -e "s|error_log /dev/stderr|error_log $STATE/nginx/logs/error.log|" \
        -e "s|access_log /dev/stdout|access_log $STATE/nginx/logs/access.log|" \
        "$HERE/nginx.conf" > "$STATE/nginx.conf"
    if [[ $(id -u) == 0 ]]; then sed -i "1i user root;" "$STATE/nginx.conf"; fi   # workers write $STATE
    "$NGINX" -p "$STATE/nginx" -c "$STATE/nginx.conf" -t -q
    "$NGINX" -p "$STATE/nginx" -c "$STATE/nginx.conf" -g 'daemon off;' >>"$STATE/nginx/logs/stderr.log" 2>&1 &
    echo $! > "$STATE/nginx.pid"
    if ! wait_ready "http://127.0.0.1:$port/readyz" 20; then
        echo "local-cluster: nginx did not come up; see $STATE/nginx/logs/" >&2
        cmd_stop; exit 1
    fi
    cat <<EOF
local cluster up (state: $STATE, library: $library)
  nginx:    http://127.0.0.1:$port/          (least-connections over the 3 replicas)
  motexd1:  http://127.0.0.1:$((port + 1))/   pid $(cat "$STATE/motexd1.pid")
  motexd2:  http://127.0.0.1:$((port + 2))/   pid $(cat "$STATE/motexd2.pid")
  motexd3:  http://127.0.0.1:$((port + 3))/   pid $(cat "$STATE/motexd3.pid")
  write token: $STATE/token  (Authorization: Bearer \$(cat $STATE/token))
try:  motex play http://127.0.0.1:$port/v1/textures/flag
      kill -9 \$(cat $STATE/motexd1.pid)   # play reconnects through nginx with its cursor
stop: $0 stop
EOF
}

cmd_stop() {
    local any=0
    for name in nginx motexd1 motexd2 motexd3; do
        local f="$STATE/$name.pid"
        if alive "$f"; then
            kill -TERM "$(cat "$f")" 2>/dev/null || true
            any=1
        fi
    done
    # motexd gives live streams up to --shutdown-grace (5 s) to receive END "shutdown".
    for _ in $(seq 1 100); do
        local left=0
        for name in nginx motexd1 motexd2 motexd3; do alive "$STATE/$name.pid" && left=1; done
        ((left)) || break
        sleep 0.1
    done
    for name in nginx motexd1 motexd2 motexd3; do
        if alive "$STATE/$name.pid"; then kill -KILL "$(cat "$STATE/$name.pid")" 2>/dev/null || true; fi
        rm -f "$STATE/$name.pid"
    done
    ((any)) && echo "local cluster stopped (logs kept in $STATE)" || echo "local cluster is not running"
}

cmd_reload() {
    local n=0
    for i in 1 2 3; do
        if alive "$STATE/motexd$i.pid"; then
            kill -HUP "$(cat "$STATE/motexd$i.pid")"
            n=$((n + 1))
        fi
    done
    echo "sent SIGHUP to $n replica(s): each rescans $(cat "$STATE/library.path" 2>/dev/null || echo 'the library')"
}

cmd_status() {
    local port
    port=$(cat "$STATE/port" 2>/dev/null || echo 18080)
    for name in nginx motexd1 motexd2 motexd3; do
        local p=$port
        case $name in motexd1) p=$((port + 1)) ;; motexd2) p=$((port + 2)) ;; motexd3) p=$((port + 3)) ;; esac
        if alive "$STATE/$name.pid"; then
            local ready
            ready=$(curl -fsS "http://127.0.0.1:$p/readyz" 2>/dev/null || echo "not ready")
            printf '%-8s pid %-7s http://127.0.0.1:%s  %s\n' "$name" "$(cat "$STATE/$name.pid")" "$p" "$ready"
        else
            printf '%-8s stopped\n' "$name"
        fi
    done
}

case ${1:-start} in
    start) shift || true; cmd_start "$@" ;;
    stop) cmd_stop ;;
    reload) cmd_reload ;;
    status) cmd_status ;;
    -h|--help|help) sed -n '2,25p' "$0" ;;
    *) echo "usage: $0 start|stop|reload|status" >&2; exit 2 ;;
esac
