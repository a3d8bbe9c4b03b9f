# shellcheck shell=bash
# bench/lib.sh: what the bench scripts share (sourced, not run): their option parsing and how
# they start a motexd on loopback.
#   . "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

# bench_options "SPEC ..." "$@": parses the command line into the caller's variables. Each SPEC is
# NAME=VAR (`--NAME VALUE` sets VAR) or NAME!VAR (the flag `--NAME` sets VAR=1). -h/--help
# prints the script's header comment and exits 0; anything else exits 2 naming it.
bench_options() {
    local spec=$1 s
    shift
    local -A value=() flag=()
    for s in $spec; do
        if [[ $s == *=* ]]; then value[${s%%=*}]=${s#*=}; else flag[${s%%!*}]=${s#*!}; fi
    done
    while (($#)); do
        local name=${1#--}
        if [[ $1 == -h || $1 == --help ]]; then
            sed -n '2,/^[^#]/{/^#/s/^# \{0,1\}//p}' "$0"
            exit 0
        elif [[ $1 == --* && -n ${value[$name]:-} ]]; then
            (($# >= 2)) || { echo "$(basename "$0"): $1 needs a value" >&2; exit 2; }
            printf -v "${value[$name]}" '%s' "$2"
            shift 2
        elif [[ $1 == --* && -n ${flag[$name]:-} ]]; then
            printf -v "${flag[$name]}" '%s' 1
            shift
        else
            echo "$(basename "$0"): unknown option $1 (see --help)" >&2
            exit 2
        fi
    done
}

# wait_http URL: 0 once URL answers 2xx, 1 after 60 s.
wait_http() {
    for _ in $(seq 1 600); do curl -fsS -o /dev/null "$1" 2>/dev/null && return 0; sleep 0.1; done
    return 1
}

# start_motexd MOTEXD DIR ARGS...: starts MOTEXD on an ephemeral loopback port with ARGS, its
# output in DIR/motexd.log, and waits (60 s at most) until it is ready. Sets MOTEXD_PID and
# MOTEXD_URL (http://127.0.0.1:PORT); on failure prints the log and returns 1.
# shellcheck disable=SC2034  # MOTEXD_PID and MOTEXD_URL are for the caller
start_motexd() {
    local bin=$1 dir=$2
    shift 2
    rm -f "$dir/motexd.port"
    "$bin" --host 127.0.0.1 --port 0 --port-file "$dir/motexd.port" "$@" >"$dir/motexd.log" 2>&1 &
    MOTEXD_PID=$!
    for _ in $(seq 1 600); do
        [[ -s $dir/motexd.port ]] && break
        kill -0 "$MOTEXD_PID" 2>/dev/null || break   # exited at start: its log says why
        sleep 0.1
    done
    MOTEXD_URL="http://127.0.0.1:$(cat "$dir/motexd.port" 2>/dev/null || true)"
    if ! [[ -s $dir/motexd.port ]] || ! wait_http "$MOTEXD_URL/readyz"; then
        echo "$(basename "$0"): motexd did not start:" >&2
        cat "$dir/motexd.log" >&2
        return 1
    fi
}
