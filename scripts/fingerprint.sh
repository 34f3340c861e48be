#!/bin/sh
# Prints the md5 of a broad set of hoct outputs (volumes, meshes, cuts, bricks) on every shared
# scan, one "md5  name" line each. A change that must not change behaviour (a refactor) keeps
# this list identical: run it before and after with the same hoct and diff the two.
#   sh scripts/fingerprint.sh build/hoct ../shared/data > before.txt
set -eu
HOCT=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
DATA=$(cd "${2:-../shared/data}" && pwd)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
cd "$out"
run() { "$HOCT" "$@" >/dev/null 2>&1 || { echo "failed: hoct $*" >&2; exit 1; }; }
sum() { for f in "$@"; do printf '%s  %s\n' "$(md5sum < "$f" | cut -d' ' -f1)" "$f"; done; }
for scan in cthead:600:1500 tooth:600:1000 engine:70:190 stent:156:656; do
  name=${scan%%:*}; rest=${scan#*:}; iso1=${rest%%:*}; iso2=${rest#*:}
  in="$DATA/$name/$name.nhdr"
  for u in 0 4; do
    run build "$in" -u $u -o $name-u$u.hoct
    run decode $name-u$u.hoct -o $name-u$u.nrrd
    sum $name-u$u.hoct $name-u$u.nrrd
  done
  # All of u in the nodal part, so that adaptive extraction differs from full resolution.
  run build "$in" -u 4 --q 0 -o $name-q0.hoct
  run surface $name-q0.hoct --iso $iso1 -o $name-q0-adapt.ply --adaptive --no-store
  run surface $name-q0.hoct --iso $iso2 -o $name-q0-adapt-caps.ply --adaptive --caps --no-store
  run cut $name-q0.hoct --budget 4MiB -o $name-q0-cut.json
  sum $name-q0.hoct $name-q0-adapt.ply $name-q0-adapt-caps.ply $name-q0-cut.json
  h=$name-u4.hoct
  for t in 1 2; do
    run surface $h --iso $iso1 -o $name-full-t$t.ply --no-store --threads $t
    run surface $h --iso $iso1 -o $name-adapt-t$t.ply --adaptive --no-store --threads $t
    sum $name-full-t$t.ply $name-adapt-t$t.ply
  done
  run surface $h --iso $iso2 -o $name-unmerged.ply --unmerged --no-store
  run surface $h --iso $iso2 -o $name-poly.obj --polygons --no-store
  run surface $h --iso $iso2 -o $name-caps.stl --caps --no-store
  run surface $h --iso $iso2 -o $name-normals.ply --normals --no-store
  run surface $h --iso $iso2 -o $name-relocate.ply --relocate --no-store
  run surface "$in" --iso $iso1 -u 0 -o $name-vol.ply --adaptive
  run surface $h --iso $iso1 -o $name-ms.ply --box 10,10,10,60,60,60 --no-store
  cp $h $name-stored.hoct
  run surface $name-stored.hoct --iso $iso2 -o $name-stored.ply --store
  run surface $name-stored.hoct --iso $iso2 -o $name-reused.ply
  sum $name-unmerged.ply $name-poly.obj $name-caps.stl $name-normals.ply $name-relocate.ply \
      $name-vol.ply $name-ms.ply $name-stored.hoct $name-stored.ply $name-reused.ply
  run cut $h -o $name-cut-rule.json
  run cut $h --box 10,10,10,60,60,60 --budget 2MiB --brick 64 -o $name-cut-2m.json --bricks $name-b2m
  run cut $h --range $iso1,$iso2 --budget 8MiB -o $name-cut-8m.json --bricks $name-b8m
  sum $name-cut-rule.json $name-cut-2m.json $name-cut-8m.json
  printf '%s  %s\n' "$(cat $name-b2m/* | md5sum | cut -d' ' -f1)" "$name-b2m/* ($(ls $name-b2m | wc -l) files)"
  printf '%s  %s\n' "$(cat $name-b8m/* | md5sum | cut -d' ' -f1)" "$name-b8m/* ($(ls $name-b8m | wc -l) files)"
done
