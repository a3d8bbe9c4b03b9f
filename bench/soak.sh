#!/usr/bin/env bash
# Soak test: mixed load against a real motexd on loopback for --minutes (default 30), sampling
# the daemon's RSS, threads and open fds every --every seconds (default 10) into a Markdown table.
#
#   bench/soak.sh [--minutes M] [--every S] [--build DIR] [--out FILE]
#
# Load, all at once, each a loop until the end: 2 live streams (reconnecting every 20 s),
# frames requests (draco, delta, pc2, glb), sessions (create, frames, transition, delete),
# uploads of a .mtex, replaced by a second version while a stream of it runs, then deleted,
# and a build job from a .glb upload every minute. Counts answers per status class; any 5xx
# or a connection failure is counted at the end. Needs curl. Under an ASan build (--build
# build-asan) it doubles as a leak / memory-error check of motexd under mixed load.
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=30 every=10 build=build out=""
. bench/lib.sh
bench_options "minutes=minutes every=every build=build out=out" "$@"
motexd=$build/server/motexd motex=$build/cli/motex
[[ -x $motexd && -x $motex ]] || { echo "soak: build $build first (motexd, motex)" >&2; exit 2; }

tmp=$(mktemp -d /tmp/motex-soak.XXXXXX)
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    [[ -n ${MOTEXD_PID:-} ]] && kill -TERM "$MOTEXD_PID" 2>/dev/null && wait "$MOTEXD_PID" 2>/dev/null
    rm -rf "$tmp"
}
trap cleanup EXIT

# Inputs: two versions of one upload, and a glb to build.
mkdir -p "$tmp/lib"
echo "soak-token-$$" >"$tmp/token"
"$motex" demo flag --frames 40 -o "$tmp/flag40" >/dev/null
"$motex" demo flag --frames 50 -o "$tmp/flag50" >/dev/null
"$motex" build "$tmp/flag40" -o "$tmp/v1.mtex" -q
"$motex" build "$tmp/flag50" -o "$tmp/v2.mtex" -q
"$motex" demo tree --frames 30 -o "$tmp/tree.glb" >/dev/null

start_motexd "$motexd" "$tmp" --library "$tmp/lib" --demo --token-file "$tmp/token"
base=$MOTEXD_URL
auth=(-H "Authorization: Bearer $(cat "$tmp/token")")
end=$((SECONDS + minutes * 60))

# req NAME CURL-ARGS...: one request; appends "NAME STATUS" to the tally (000 = no answer).
req() {
    local name=$1
    shift
    local code
    code=$(curl -s -o /dev/null -w '%{http_code}' --max-time 60 "$@" || true)
    echo "$name ${code:-000}" >>"$tmp/tally"
}
loop() { while ((SECONDS < end)); do "$@"; done; }

streams() { req stream -N --max-time 20 "$base/v1/textures/flag/stream?fps=30&encoding=${1:-draco}"; }
frames() {
    local f
    for f in draco delta pc2 glb; do
        case $f in
            draco | delta) req frames "$base/v1/textures/flag/frames?n=300&seed=$RANDOM&encoding=$f" ;;
            *) req frames "$base/v1/textures/tree/frames?n=100&seed=$RANDOM&format=$f" ;;
        esac
    done
}
sessions() {
    local sid
    sid=$(curl -s --max-time 10 -X POST -H 'Content-Type: application/json' \
        -d "{\"texture\":\"flag\",\"seed\":$RANDOM}" "$base/v1/sessions" | sed -n 's/.*"session" *: *"\([^"]*\)".*/\1/p')
    if [[ -z $sid ]]; then echo "session 000" >>"$tmp/tally"; sleep 1; return; fi
    req session "$base/v1/sessions/$sid/frames?n=30"
    req session -X POST -H 'Content-Type: application/json' -d "{\"to\":$((RANDOM % 40))}" "$base/v1/sessions/$sid/transition"
    req session "$base/v1/sessions/$sid/frames?n=60&encoding=delta"
    req session -X DELETE "$base/v1/sessions/$sid"
}
uploads() {
    local id=soak-$((RANDOM % 4))
    req upload "${auth[@]}" -X PUT --data-binary @"$tmp/v1.mtex" "$base/v1/textures/$id"
    curl -s -N --max-time 8 "$base/v1/textures/$id/stream?fps=30" >/dev/null &
    local s=$!
    sleep 2
    req replace "${auth[@]}" -X PUT --data-binary @"$tmp/v2.mtex" "$base/v1/textures/$id"
    sleep 2
    req delete "${auth[@]}" -X DELETE "$base/v1/textures/$id"
    wait "$s" 2>/dev/null || true
}
builds() {
    req build "${auth[@]}" -X PUT --data-binary @"$tmp/tree.glb" "$base/v1/textures/soak-built"
    sleep 60
}

: >"$tmp/tally"
for w in "streams draco" "streams delta" frames sessions sessions uploads builds; do
    # shellcheck disable=SC2086
    loop $w &
    pids+=($!)
done

sample() {   # t rss_mib threads fds requests
    local rss threads fds
    rss=$(awk '/^VmRSS/ {print int($2 / 1024)}' "/proc/$MOTEXD_PID/status")
    threads=$(awk '/^Threads/ {print $2}' "/proc/$MOTEXD_PID/status")
    fds=$(ls "/proc/$MOTEXD_PID/fd" | wc -l)
    printf '| %5d | %7d | %7d | %5d | %8d |\n' $(((SECONDS - start))) "$rss" "$threads" "$fds" "$(wc -l <"$tmp/tally")"
}
start=$SECONDS
{
    echo "soak: $minutes min against $base ($(nproc) cores), sampled every $every s"
    echo
    echo "|   t s | RSS MiB | threads |   fds | requests |"
    echo "|------:|--------:|--------:|------:|---------:|"
    while ((SECONDS < end)); do
        kill -0 "$MOTEXD_PID" 2>/dev/null || { echo "soak: motexd died"; tail -20 "$tmp/motexd.log"; exit 1; }
        sample
        sleep "$every"
    done
    for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
    pids=()
    sleep 3
    sample
    echo
    echo "answers (name status count):"
    sort "$tmp/tally" | uniq -c | awk '{printf "  %-8s %s %d\n", $2, $3, $1}'
    bad=$(awk '$2 ~ /^(5|000)/' "$tmp/tally" | wc -l)
    echo "5xx or no answer: $bad"
} | tee ${out:+"$out"}
