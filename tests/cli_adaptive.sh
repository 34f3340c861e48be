#!/bin/sh
# hoct surface --adaptive says when it changes nothing (issue 15): when no crossed cell lies
# above the leaves, the adaptive mesh is byte for byte the full-resolution one, and a note on
# stderr says why (all of u went to quantization, or no coarse terminal node is crossed);
# when coarse cells are crossed, no note, and the mesh differs.
# Usage: sh cli_adaptive.sh PATH/TO/hoct   (env: HOCT_DATA_DIR, HOCT_REQUIRE_DATA)
NAME=adaptive
. "$(dirname "$0")/lib_cli.sh"

# run HOCT ISO NOTE-OR-EMPTY: adaptive and full meshes of HOCT at ISO; NOTE given: the note
# says it and the meshes are identical; empty: no note and they differ
run() {
  expect 0 "$HOCT" surface "$1" --iso "$2" -o "$T/full.ply"
  expect 0 "$HOCT" surface "$1" --iso "$2" -o "$T/adapt.ply" --adaptive --json
  if [ -n "$3" ]; then
    grep -q "note: --adaptive changes nothing here: $3" "$W/err" || fail "$1 at $2: no note '$3': $(cat "$W/err")"
    json "j['adaptive_coarse_cells'] == 0"
    cmp -s "$T/full.ply" "$T/adapt.ply" || fail "$1 at $2: the note says nothing changes, but the meshes differ"
  else
    grep -q "changes nothing" "$W/err" && fail "$1 at $2: a note, but coarse cells are crossed: $(cat "$W/err")"
    json "j['adaptive_coarse_cells'] > 0"
    cmp -s "$T/full.ply" "$T/adapt.ply" && fail "$1 at $2: coarse cells, yet the same mesh"
  fi
}
# noise at the default split: all of u to quantization, no exactly trilinear region crossed
expect 0 "$HOCT" phantom random -o "$T/r.nrrd" --dims 33,33,33 --seed 3
expect 0 "$HOCT" build "$T/r.nrrd" -u 4 -o "$T/r.hoct"
run "$T/r.hoct" 500 "all of u = 4 went to quantization (nodal part 0)"
grep -q "rebuild the .hoct with --q 0" "$W/err" || fail "the note does not say how to get adaptivity: $(cat "$W/err")"
expect 0 "$HOCT" surface "$T/r.nrrd" --iso 500 -u 4 -o "$T/v.ply" --adaptive
grep -q "encode it with 'hoct build'" "$W/err" || fail "a volume input: the note does not say how: $(cat "$W/err")"
# Shepp-Logan with all of u in the octree: the octree keeps leaves where the surface is
expect 0 "$HOCT" phantom shepp-logan -o "$T/sl.nrrd" --dims 48,48,48
expect 0 "$HOCT" build "$T/sl.nrrd" -u 16 --q 0 -o "$T/slq.hoct"
run "$T/slq.hoct" 0 "no terminal node above the leaves is crossed by iso 0"
# a smooth field with all of u in the octree: coarse cells, another mesh, no note
expect 0 "$HOCT" phantom sphere -o "$T/s.nrrd" --dims 64,64,64
expect 0 "$HOCT" build "$T/s.nrrd" -u 4 --q 0 -o "$T/sq.hoct"
run "$T/sq.hoct" 1000 ""
# the case of the issue: cthead at -u 16 --q 0, iso 1500
ct="$DATA/cthead/cthead.nhdr"
if [ -r "$ct" ]; then
  expect 0 "$HOCT" build "$ct" -u 16 --q 0 -o "$T/ct.hoct"
  run "$T/ct.hoct" 1500 "no terminal node above the leaves is crossed by iso 1500"
elif [ "${HOCT_REQUIRE_DATA:-}" = 1 ]; then fail "shared scan $ct is missing"
else echo "skip: shared scan $ct is absent"; fi

[ "$fails" -eq 0 ] || exit 1
echo "adaptive: all checks passed"
