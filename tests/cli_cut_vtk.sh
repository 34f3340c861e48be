#!/bin/sh
# hoct cut --vtk DIR: the cut as a VTK multiblock (DIR/cut.vtm of .vti bricks), read back by
# VTK's XML readers in tests/check_cut_vtk.py and compared with the NRRD bricks (--bricks),
# the decoded volume and the cut JSON, brick by brick and texel by texel, with world
# placement: on a rotated, shifted int16 phantom (LPS, non-unit spacing), a uint8 phantom with
# border 2 and the JSON in another folder, a float32 sphere, and the shared tooth CT (skipped with a message
# where it is absent, unless HOCT_REQUIRE_DATA=1). Then: a second cut replaces the folder
# whole (no stale brick, no temporary), and the usage and I/O errors.
# Usage: sh cli_cut_vtk.sh PATH/TO/hoct   (env: HOCT_DATA_DIR, HOCT_PYTHON, HOCT_REQUIRE_DATA)
NAME=cut_vtk
APART=1
. "$(dirname "$0")/lib_cli.sh"
CHECK="$(dirname "$0")/check_cut_vtk.py"
err_has() { grep -F -q -- "$1" "$W/err" || fail "stderr lacks '$1': $(head -c 300 "$W/err")"; }
# check JSON DECODED: the VTK read-back of a cut
check() {
  "$PY" "$CHECK" "$1" "$2" >"$W/chk" 2>&1 || fail "check_cut_vtk $1: $(tail -n 3 "$W/chk")"
  cat "$W/chk"
}

# 1. int16 Shepp-Logan with a rotated direction, an origin and anisotropic spacing
expect 0 "$HOCT" phantom shepp-logan --dims 37,30,25 -o "$T/p0.nhdr"
cat >"$T/p.nhdr" <<EOF
NRRD0004
type: int16
dimension: 3
sizes: 37 30 25
space: left-posterior-superior
space directions: (0,1.5,0) (-0.8,0,0) (0,0,2.5)
space origin: (10.5,-20.25,3)
endian: little
encoding: raw
data file: p0.raw
EOF
expect 0 "$HOCT" build "$T/p.nhdr" -u 2 -o "$T/p.hoct"
expect 0 "$HOCT" decode "$T/p.hoct" -o "$T/p_dec.nrrd"
expect 0 "$HOCT" cut "$T/p.hoct" --brick 8 --budget 20KiB --vtk "$T/pv" --bricks "$T/pb" -o "$T/p.json"
grep -q "pv/cut.vtm" "$W/out" || fail "the summary does not name the .vtm: $(cat "$W/out")"
check "$T/p.json" "$T/p_dec.nrrd"

# 2. uint8, the paper's rule, border 2, the JSON in a sub-folder (paths relative to it)
mkdir -p "$T/sub"
expect 0 "$HOCT" phantom marschner-lobb --dims 33,20,17 -o "$T/m.nrrd"
expect 0 "$HOCT" build "$T/m.nrrd" -u 3 -o "$T/m.hoct"
expect 0 "$HOCT" decode "$T/m.hoct" -o "$T/m_dec.nrrd"
expect 0 "$HOCT" cut "$T/m.hoct" --brick 16 --border 2 --vtk "$T/mv" --bricks "$T/mb" -o "$T/sub/m.json" --json
json 'j["vtk"].endswith("mv") and j["nodes"] > 1'
"$PY" -c 'import json,sys; j=json.load(open(sys.argv[1])); sys.exit(0 if j["vtk"] == "../mv/cut.vtm" and j["bricks_dir"] == "../mb" else 1)' \
  "$T/sub/m.json" || fail "the JSON's paths are not relative to its folder: $(head -c 900 "$T/sub/m.json")"
check "$T/sub/m.json" "$T/m_dec.nrrd"

# float32 samples (a sphere's distance field), the paper's rule at a small capacity
expect 0 "$HOCT" phantom sphere --dims 20,18,16 --type float32 --radius 5 -o "$T/s.nrrd"
expect 0 "$HOCT" build "$T/s.nrrd" -u 0.5 -o "$T/s.hoct"
expect 0 "$HOCT" decode "$T/s.hoct" -o "$T/s_dec.nrrd"
expect 0 "$HOCT" cut "$T/s.hoct" --brick 8 --vtk "$T/sv" --bricks "$T/sb" -o "$T/s.json"
check "$T/s.json" "$T/s_dec.nrrd"

# 3. the shared tooth CT, with a focus box and a budget: several levels, clipped nodes
tooth="$DATA/tooth/tooth.nhdr"
if [ -f "$tooth" ]; then
  expect 0 "$HOCT" build "$tooth" -u 0 -o "$T/t.hoct"
  expect 0 "$HOCT" decode "$T/t.hoct" -o "$T/t_dec.nrrd"
  expect 0 "$HOCT" cut "$T/t.hoct" --box 30,30,60,70,60,110 --budget 1MiB --brick 32 \
    --vtk "$T/tv" --bricks "$T/tb" -o "$T/t.json"
  check "$T/t.json" "$T/t_dec.nrrd"
elif [ "$HOCT_REQUIRE_DATA" = 1 ]; then
  fail "shared scan $tooth is missing and HOCT_REQUIRE_DATA=1"
else
  echo "skip: shared scan $tooth is absent"
fi

# 4. a smaller cut into the same folder replaces it whole: its own bricks only, no leftovers
expect 0 "$HOCT" cut "$T/p.hoct" --brick 64 --vtk "$T/pv" -o "$T/p2.json"
n=$(ls "$T/pv" | grep -c '\.vti$')
want=$("$PY" -c 'import json,sys; print(json.load(open(sys.argv[1]))["nodes"])' "$T/p2.json")
[ "$n" = "$want" ] || fail "after the second cut $T/pv holds $n .vti, the cut has $want nodes"
ls -a "$T" | grep -q 'hoct-' && fail "temporaries left in $T: $(ls -a "$T")"
grep -q '"file"' "$T/p2.json" && fail "the JSON names NRRD bricks that --vtk alone did not write"
grep -q '"vtk_file"' "$T/p2.json" || fail "the JSON does not name the .vti bricks"

# 5. errors: usage (2) and a folder that cannot be written (1, named, nothing left)
expect 2 "$HOCT" cut "$T/p.hoct" --vtk "$T/same" --bricks "$T/same/"
err_has "same folder"
expect 2 "$HOCT" cut "$T/p.hoct" --vtk ""
err_has "--vtk"
expect 1 "$HOCT" cut "$T/p.hoct" --vtk "$T/missing/dir"
err_has "$T/missing/dir"
[ -e "$T/missing" ] && fail "a failed --vtk created $T/missing"
echo keep >"$T/afile"
expect 1 "$HOCT" cut "$T/p.hoct" --vtk "$T/afile"
err_has "not a folder"
[ "$(cat "$T/afile")" = keep ] || fail "a failed --vtk changed $T/afile"

if [ "$fails" -ne 0 ]; then
  echo "cli_cut_vtk: $fails check(s) failed" >&2
  exit 1
fi
echo "cli_cut_vtk: all checks passed"
