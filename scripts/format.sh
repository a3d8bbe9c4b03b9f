#!/usr/bin/env bash
# Formats the C++ tree with .clang-format (Debian's clang-format 14).
#   scripts/format.sh           rewrite files in place
#   scripts/format.sh --check   list files that differ and exit 1 (CI)
set -euo pipefail
cd "$(dirname "$0")/.."
fmt=$(command -v clang-format-14 || command -v clang-format)
mapfile -t files < <(git ls-files '*.cpp' '*.h' '*.inl' | grep -v '^web/')
if [[ ${1:-} == --check ]]; then
    # One clang-format process for the whole tree (one per file took ~30 s); it names each
    # violation as FILE:LINE:COL: error: ...
    out=$("$fmt" --style=file --dry-run -Werror "${files[@]}" 2>&1) && status=0 || status=$?
    bad=$(sed -n 's/^\([^:]*\):[0-9]*:[0-9]*: error: .*clang-format-violations.*/\1/p' <<<"$out" | sort -u)
    if [[ -n $bad ]]; then
        sed 's/^/not formatted: /' <<<"$bad"
        exit 1
    fi
    if [[ $status != 0 ]]; then   # clang-format failed for another reason: say what it said
        echo "$out" | head -20
        exit 1
    fi
    echo "format: ${#files[@]} files formatted"
    exit 0
fi
"$fmt" --style=file -i "${files[@]}"
