#!/usr/bin/env bash
# bench_quality.sh: the README's quality table. Builds every demo and the shared animations with
# default settings and runs `motex analyze` (2,000 frames, seeds 1-2 unless --seeds) on them.
# Figures and targets: README "Quality"; definitions: core/tools/analysis.h.
#
#   bench/bench_quality.sh [--build DIR] [--data DIR] [--seeds 1,2] [--only NAME]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=$here/build
data=$here/../shared/data
seeds=1,2
only=
. "$here/bench/lib.sh"
bench_options "build=build data=data seeds=seeds only=only" "$@"
motex=$build/cli/motex
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# name -> source: demo[:frames] or a path under the shared data
declare -A source=(
  [flag]=demo [tree]=demo [tree-300]=demo:300 [collapse]=demo [performer]=demo [drape]=demo
  [drape-45]=demo:45 [flag-40]=demo:40
  [horse-gallop]=$data/horse-gallop [pdance]=$data/pdance
  [morph-sphere]=$data/morph-sphere/gltf/AnimatedMorphSphere.gltf
  [morph-cube]=$data/morph-cube/gltf/AnimatedMorphCube.gltf
)
names=()
for n in flag tree tree-300 collapse performer drape drape-45 flag-40 horse-gallop pdance morph-sphere morph-cube; do
  [[ -n $only && $n != "$only" ]] && continue
  src=${source[$n]}
  if [[ $src == demo* ]]; then
    frames=${src#demo}; frames=${frames#:}
    "$motex" demo "${n%-*}" ${frames:+--frames $frames} -o "$work/$n" 2>/dev/null; src=$work/$n
  elif [[ ! -e $src ]]; then echo "($n: $src absent, skipped)" >&2; continue; fi
  names+=("$n")
  "$motex" build "$src" -o "$work/$n.mtex" -q
  "$motex" info "$work/$n.mtex" --json > "$work/$n.info.json"
  "$motex" analyze "$work/$n.mtex" --frames 2000 --seed "$seeds" --json > "$work/$n.json"
done

python3 - "$work" "${names[@]}" <<'PY'
import json, sys
work, names = sys.argv[1], sys.argv[2:]
print("| clip | frames × verts | kind | accel ratio | reversals out / src | coverage (min) | speed ratio | synthesized | KS accel | KS speed | worst stretch | fixed period | build s |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for n in names:
    d = json.load(open(f"{work}/{n}.json")); r = d["runs"]; info = json.load(open(f"{work}/{n}.info.json"))
    st = info["metadata"]["stats"]
    sp = [x["speed"]["ratio"] for x in r]
    print(f"| {n} | {info['frames']} × {info['vertices']} | {'loop' if r[0]['source_loop'] else 'one-shot'} "
          f"| {max(x['accel']['ratio'] for x in r):.3f} "
          f"| {max(x['flips']['output'] for x in r):.3f} / {r[0]['flips']['source']:.3f} "
          f"| {100*min(x['coverage'] for x in r):.1f}% | {min(sp):.2f}–{max(sp):.2f} "
          f"| {100*max(x['synthesized_share'] for x in r):.1f}% "
          f"| {max(x['ks']['accel'] for x in r):.3f} | {max(x['ks']['speed'] for x in r):.3f} "
          f"| {max(x.get('worst_stretch', 0) for x in r):.2f} "
          f"| {'none' if all(x['fixed_period']==0 for x in r) else 'YES'} | {st.get('build_seconds', 0):.2f} |")
PY
