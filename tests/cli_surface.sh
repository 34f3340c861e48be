#!/bin/sh
# hoct surface through the command line: usage errors, an empty surface that is not an error,
# atomic outputs, a stored encoding reused and a damaged one refused, multiresolution surfaces
# from a focus (closed, smaller, bad foci refused), and on the shared scans
# the mesh is closed and its area within 10 % of VTK's marching cubes at the same isovalue.
# Usage: sh cli_surface.sh PATH/TO/hoct   (env: HOCT_DATA_DIR, HOCT_PYTHON, HOCT_REQUIRE_DATA)
NAME=surface
. "$(dirname "$0")/lib_cli.sh"

"$HOCT" phantom sphere -o "$T/s.nrrd" --dims 40,40,40 >/dev/null 2>&1 || fail "phantom"
expect 0 "$HOCT" surface --help
expect 2 "$HOCT" surface "$T/s.nrrd" -o "$T/m.ply"
expect 2 "$HOCT" surface "$T/s.nrrd" --iso nan -o "$T/m.ply"
expect 2 "$HOCT" surface "$T/s.nrrd" --iso abc -o "$T/m.ply"
expect 2 "$HOCT" surface "$T/s.nrrd" --iso 1000
expect 1 "$HOCT" surface "$T/missing.nrrd" --iso 1000 -o "$T/m.ply"
grep -q "missing.nrrd" "$T/err" || fail "the missing input is not named: $(cat "$T/err")"
[ -e "$T/m.ply" ] && fail "a failed surface left $T/m.ply"

# a closed sphere, in every format; JSON says so
for ext in ply obj stl; do
  expect 0 "$HOCT" surface "$T/s.nrrd" --iso 1000 -o "$T/m.$ext" --json
  json "j['triangles'] > 100 and j['boundary_edges'] == 0 and j['euler'] == 2"
  [ -s "$T/m.$ext" ] || fail "no $ext written"
done
# an isovalue above every sample: an empty mesh, not an error, and it says so
expect 0 "$HOCT" surface "$T/s.nrrd" --iso 1e9 -o "$T/empty.ply"
grep -q "^empty" "$T/out" || fail "an empty surface is not reported: $(cat "$T/out")"
# a failure leaves an existing file unchanged; a missing folder gets no file
cp "$T/m.ply" "$T/keep.ply"
expect 1 "$HOCT" surface "$T/missing.nrrd" --iso 1000 -o "$T/m.ply"
cmp -s "$T/m.ply" "$T/keep.ply" || fail "a failed surface changed the existing mesh"
expect 1 "$HOCT" surface "$T/s.nrrd" --iso 1000 -o "$T/no/such/dir/m.ply"
grep -q "no/such/dir" "$T/err" || fail "the unwritable output is not named: $(cat "$T/err")"

# stored in the .hoct with --store, reused the second time; a damaged file is refused
expect 0 "$HOCT" build "$T/s.nrrd" -u 0 -o "$T/s.hoct"
expect 0 "$HOCT" surface "$T/s.hoct" --iso 1000 -o "$T/h1.ply" --json --store
json "not j['reused_stored_encoding']"
expect 0 "$HOCT" surface "$T/s.hoct" --iso 1000 -o "$T/h2.ply" --json
json "j['reused_stored_encoding'] and j['boundary_edges'] == 0"
cmp -s "$T/h1.ply" "$T/h2.ply" || fail "the reused encoding gives another mesh"
"$PY" -c 'import sys; p=sys.argv[1]; b=bytearray(open(p,"rb").read()); b[-3]^=0x40; open(p,"wb").write(b)' "$T/s.hoct"
expect 1 "$HOCT" surface "$T/s.hoct" --iso 1000 -o "$T/h3.ply"
grep -q "s.hoct" "$T/err" || fail "the damaged .hoct is not named: $(cat "$T/err")"

# multiresolution (a focus): closed, fewer polygons, not stored; bad foci refused
expect 0 "$HOCT" build "$T/s.nrrd" -u 0 -o "$T/m.hoct"
expect 0 "$HOCT" surface "$T/m.hoct" --iso 1000 --box 20,0,0,39,39,39 -o "$T/mr.ply" --json --stats
json "j['mode'] == 'multires' and j['boundary_edges'] == 0 and j['euler'] == 2 and j['encoding']['approx_cells'] > 0 and j['encoding']['focus_cells'] > 0 and j['encoding']['polygons_after'] + j['encoding']['explicit_polygons'] < j['other_mode']['polygons_after'] and j['hausdorff_full_multires'] < 3"
expect 0 "$HOCT" surface "$T/m.hoct" --iso 1000 --range 999,1001 --u-surface 0.5 -o "$T/mr2.ply" --json
json "j['mode'] == 'multires' and j['boundary_edges'] == 0 and not j['reused_stored_encoding']"
expect 0 "$HOCT" surface "$T/m.hoct" --iso 1000 -o "$T/full.ply" --json
json "not j['reused_stored_encoding']"
printf '{"box": [0, 0, 0, 10, 10, 10], "floor": 0.25}' >"$T/focus.json"
expect 0 "$HOCT" surface "$T/m.hoct" --iso 1000 --focus "$T/focus.json" -o "$T/mr3.ply" --json
json "j['boundary_edges'] == 0"
cp "$T/mr.ply" "$T/keep.ply"
expect 2 "$HOCT" surface "$T/m.hoct" --iso 1000 --box 30,0,0,10,39,39 -o "$T/mr.ply"
grep -q "inverted" "$T/err" || fail "an inverted box is not said: $(cat "$T/err")"
expect 1 "$HOCT" surface "$T/m.hoct" --iso 1000 --box 100,100,100,120,120,120 -o "$T/mr.ply"
grep -q "outside" "$T/err" || fail "a box outside the volume is not said: $(cat "$T/err")"
expect 2 "$HOCT" surface "$T/m.hoct" --iso 1000 --range 5,1 -o "$T/mr.ply"
expect 2 "$HOCT" surface "$T/m.hoct" --iso 1000 --box 0,0,0,1 -o "$T/mr.ply"
expect 2 "$HOCT" surface "$T/m.hoct" --iso 1000 --box 0,0,0,9,9,9 --adaptive -o "$T/mr.ply"
expect 2 "$HOCT" surface "$T/m.hoct" --iso 1000 --u-surface 2 -o "$T/mr.ply"
expect 2 "$HOCT" surface "$T/m.hoct" --iso 1000 --box 0,0,0,9,9,9 --u-surface -1 -o "$T/mr.ply"
cmp -s "$T/mr.ply" "$T/keep.ply" || fail "a refused focus changed the existing mesh"
expect 0 "$HOCT" surface "$T/m.hoct" --iso 1000 --box -10,0,0,20,39,39 -o "$T/mr4.ply"
grep -q "clamped" "$T/err" || fail "a clamped box is not said: $(cat "$T/err")"

# the shared scans: closed (off the border), area within 10 % of VTK marching cubes; the
# comparison uses --relocate (vertices at the interpolated crossings, as marching cubes puts
# them), and the midpoint surface's own difference is printed beside it
vtk_area() { # volume iso -> world area of vtkMarchingCubes with the header's spacing
  "$PY" - "$1" "$2" <<'PYEOF'
import sys, re, os, numpy as np, vtk
from vtk.util import numpy_support
h = open(sys.argv[1]).read()
f = dict((k.strip(), v.strip()) for k, v in (l.split(':', 1) for l in h.splitlines() if ':' in l and not l.startswith('#')))
dims = [int(x) for x in f['sizes'].split()]
sp = [float(x) for x in f['spacings'].split()]
dt = {'uint16': '<u2', 'unsigned short': '<u2', 'uint8': 'u1', 'unsigned char': 'u1', 'uchar': 'u1',
      'int16': '<i2', 'short': '<i2', 'ushort': '<u2'}[f['type']]
raw = os.path.join(os.path.dirname(sys.argv[1]), f['data file'])
a = np.fromfile(raw, dtype=dt).astype(np.float32)
img = vtk.vtkImageData(); img.SetDimensions(*dims); img.SetSpacing(*sp)
img.GetPointData().SetScalars(numpy_support.numpy_to_vtk(a, deep=1))
mc = vtk.vtkMarchingCubes(); mc.SetInputData(img); mc.SetValue(0, float(sys.argv[2])); mc.Update()
m = vtk.vtkMassProperties(); m.SetInputData(mc.GetOutput()); m.Update()
print(m.GetSurfaceArea())
PYEOF
}
if ! "$PY" -c 'import vtk, numpy' 2>/dev/null; then
  if [ "${HOCT_REQUIRE_DATA:-}" = 1 ]; then fail "python3-vtk9 is missing and HOCT_REQUIRE_DATA=1"
  else echo "skip: python3-vtk9 is absent, no VTK comparison"; fi
else
  for pair in cthead:600 cthead:1500 tooth:600 tooth:1000 engine:70 engine:190 stent:156 stent:656; do
    scan=${pair%%:*}; iso=${pair#*:}; vol="$DATA/$scan/$scan.nhdr"
    if [ ! -r "$vol" ]; then
      if [ "${HOCT_REQUIRE_DATA:-}" = 1 ]; then fail "shared scan $vol is missing"
      else echo "skip: shared scan $vol is absent"; fi
      continue
    fi
    expect 0 "$HOCT" surface "$vol" --iso "$iso" -o "$T/scan.ply" --json
    json "j['boundary_edges_off_border'] == 0 and j['triangles'] > 0"
    mid=$("$PY" -c 'import json,sys; print(json.load(open(sys.argv[1]))["area_world"])' "$T/out")
    expect 0 "$HOCT" surface "$vol" --iso "$iso" -o "$T/scan.ply" --json --relocate
    json "j['boundary_edges_off_border'] == 0 and j['triangles'] > 0"
    ours=$("$PY" -c 'import json,sys; print(json.load(open(sys.argv[1]))["area_world"])' "$T/out")
    theirs=$(vtk_area "$vol" "$iso")
    "$PY" -c 'import sys; a,b=float(sys.argv[1]),float(sys.argv[2]); print("%s at %s: area %.0f relocated, VTK marching cubes %.0f (%+.1f %%; midpoints %+.1f %%)" % (sys.argv[3], sys.argv[4], a, b, 100*(a/b-1), 100*(float(sys.argv[5])/b-1))); sys.exit(0 if abs(a/b-1) <= 0.10 else 1)' \
      "$ours" "$theirs" "$scan" "$iso" "$mid" || fail "$scan at $iso: area $ours vs VTK $theirs, more than 10 % apart"
  done
fi
[ "$fails" -eq 0 ] || { echo "cli_surface: $fails failure(s)" >&2; exit 1; }
echo "cli_surface: all checks passed"
