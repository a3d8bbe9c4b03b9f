#!/usr/bin/env bash
# bench_quality.sh: the README's quality tables. Builds the demos and the shared animations with
# each transition mode and runs `motex analyze` (2,000 frames, seeds 1-4) on them.
#
#   bench/bench_quality.sh [--build DIR] [--data DIR]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=$here/build
data=$here/../shared/data
while (($#)); do
  case $1 in
    --build) build=$2; shift 2;;
    --data) data=$2; shift 2;;
    *) echo "usage: $0 [--build DIR] [--data DIR]" >&2; exit 2;;
  esac
done
motex=$build/cli/motex
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

declare -A source=(
  [flag]=demo [tree]=demo
  [horse-gallop]=$data/horse-gallop [pdance]=$data/pdance
  [morph-sphere]=$data/morph-sphere/gltf/AnimatedMorphSphere.gltf
)
names=()
for n in flag tree horse-gallop pdance morph-sphere; do
  src=${source[$n]}
  if [[ $src == demo ]]; then "$motex" demo "$n" -o "$work/$n" 2>/dev/null; src=$work/$n
  elif [[ ! -e $src ]]; then echo "($n: $src absent, skipped)" >&2; continue; fi
  names+=("$n")
  for mode in auto spline blend; do
    "$motex" build "$src" -o "$work/$n-$mode.mtex" -q --transition "$mode"
    "$motex" analyze "$work/$n-$mode.mtex" --frames 2000 --seed 1,2,3,4 --loop --json > "$work/$n-$mode.json"
  done
done

python3 - "$work" "${names[@]}" <<'PY'
import json, sys
work, names = sys.argv[1], sys.argv[2:]
load = lambda n, m: json.load(open(f"{work}/{n}-{m}.json"))
print("| animation | transitions per 2000 frames | accel ratio (max of 4 seeds) | naive loop accel | flips: output / source | coverage (min) | fixed period | NaN |")
print("|---|---|---|---|---|---|---|---|")
for n in names:
    d = load(n, "auto"); r = d["runs"]
    print(f"| {n} | {sum(x['transitions'] for x in r)//len(r)} | {max(x['accel']['ratio'] for x in r):.3f} "
          f"| {d['loop']['accel']['ratio']:.2f} | {max(x['flips']['output'] for x in r):.3f} / {r[0]['flips']['source']:.3f} "
          f"| {100*min(x['coverage'] for x in r):.1f}% | {'none' if all(x['fixed_period']==0 for x in r) else 'YES'} "
          f"| {'none' if all(x['finite'] for x in r) else 'YES'} |")
print()
print("| animation | mode | accel ratio | flips excess | synthesized share of output |")
print("|---|---|---|---|---|")
for n in names:
    for m in ["auto", "spline", "blend"]:
        r = load(n, m)["runs"]
        print(f"| {n} | {m} | {max(x['accel']['ratio'] for x in r):.3f} | {max(x['flips']['excess'] for x in r):+.3f} "
              f"| {100*sum(x['synthesized_frames'] for x in r)/sum(x['frames'] for x in r):.1f}% |")
PY
