#!/usr/bin/env bash
# Formats the C++ tree with .clang-format (Debian's clang-format 14).
#   scripts/format.sh           rewrite files in place
#   scripts/format.sh --check   list files that differ and exit 1 (CI)
set -euo pipefail
cd "$(dirname "$0")/.."
fmt=$(command -v clang-format-14 || command -v clang-format)
mapfile -t files < <(git ls-files '*.cpp' '*.h' | grep -v '^web/')
if [[ ${1:-} == --check ]]; then
    bad=0
    for f in "${files[@]}"; do
        if ! "$fmt" --style=file "$f" | cmp -s - "$f"; then echo "not formatted: $f"; bad=1; fi
    done
    [[ $bad == 0 ]] && echo "format: ${#files[@]} files formatted"
    exit $bad
fi
"$fmt" --style=file -i "${files[@]}"
