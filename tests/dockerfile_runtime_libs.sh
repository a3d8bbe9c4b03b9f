#!/usr/bin/env bash
# ctest dockerfile_runtime_libs: the runtime stage of docker/Dockerfile installs exactly the
# shared libraries the built motexd and motex link. Every library ldd resolves must come from a
# package the stage installs, one of their dependencies, or the debian:12-slim base; and every
# lib* package the stage installs must provide a library one of the binaries links.
#   dockerfile_runtime_libs.sh SOURCE_DIR BINARY...
set -euo pipefail
src=$1
shift
dockerfile=$src/docker/Dockerfile
base="libc6 libgcc-s1 libstdc++6 zlib1g libzstd1 liblzma5"   # in debian:12-slim already
# The runtime stage's `apt-get install` list (from FROM ... AS runtime to the next FROM or end).
listed=$(awk '/^FROM .* AS runtime/ {r = 1; next} /^FROM / {r = 0} r' "$dockerfile" |
    sed -n '/apt-get install/,/rm -rf/p' | tr ' \\' '\n\n' | grep -E '^lib[a-z0-9.+-]+$' | sort -u)
linked=$(for b in "$@"; do ldd "$b"; done | awk '/=>/ {print $3}' | sort -u |
    while read -r so; do
        f=$(readlink -f "$so")   # dpkg knows a file under /usr/lib or /lib (merged /usr), not both
        { dpkg -S "$f" 2>/dev/null || dpkg -S "${f#/usr}" 2>/dev/null || echo "unowned:$f"; } | sed -n 1p | cut -d: -f1
    done | sort -u)
closure=$( (echo "$listed"; for p in $listed; do apt-cache depends --recurse --no-recommends --no-suggests \
    --no-conflicts --no-breaks --no-replaces --no-enhances "$p" 2>/dev/null | grep -E '^[a-z]' || true; done) |
    sed 's/:.*//' | sort -u)
rc=0
for p in $linked; do
    if ! grep -qx "$p" <<<"$closure" && ! grep -qw "$p" <<<"$base"; then
        echo "linked but not installed by the runtime stage: $p"; rc=1
    fi
done
for p in $listed; do
    grep -qx "$p" <<<"$linked" || { echo "installed by the runtime stage but not linked: $p"; rc=1; }
done
echo "runtime stage installs: $(echo $listed); the binaries link: $(echo $linked)"
exit $rc
