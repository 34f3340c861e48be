#!/bin/sh
# Output formats follow the name's extension or are a usage error listing the accepted ones
# (issue 15): meshes as .ply, .obj, .stl, .vtk (VTK legacy) and .vtp (VTK XML), read back by
# VTK's own readers with the counts, area and volume hoct reports; build writes only .hoct;
# decode and phantom write the same volume formats, NIfTI-1 included, read back by hoct and
# by nibabel with the samples and the geometry (LPS turned into NIfTI's RAS).
# Usage: sh cli_formats.sh PATH/TO/hoct
NAME=formats
. "$(dirname "$0")/lib_cli.sh"

expect 0 "$HOCT" phantom sphere -o "$T/s.nrrd" --dims 30,34,38
# ---- meshes ----------------------------------------------------------------------------
for bad in m.txt m.nrrd m mesh.vtu; do
  expect 2 "$HOCT" surface "$T/s.nrrd" --iso 1000 -o "$T/$bad"
  grep -q ".ply, .obj, .stl, .vtk (VTK legacy) or .vtp" "$W/err" || fail "-o $bad: the accepted extensions are not listed: $(cat "$W/err")"
  [ -e "$T/$bad" ] && fail "-o $bad: a file was written"
done
if "$PY" -c 'import vtk' 2>/dev/null; then
  n=0
  : >"$T/list"
  for opts in "" "--polygons" "--normals" "--polygons --normals --relocate"; do
    for ext in vtk vtp VTP; do
      n=$((n + 1))
      expect 0 "$HOCT" surface "$T/s.nrrd" --iso 1000 -o "$T/m$n.$ext" --json $opts
      cp "$W/out" "$T/m$n.json"
      printf '%s\t%s\t%s\n' "$T/m$n.$ext" "$T/m$n.json" "$opts" >>"$T/list"
    done
  done
  "$PY" - "$T/list" <<'PY' || fail "VTK reads another mesh than hoct wrote"
import json, sys, vtk
bad = 0
for line in open(sys.argv[1]):
    path, rep, opts = line.rstrip("\n").split("\t")
    rep = json.load(open(rep))
    if path.lower().endswith(".vtp"):
        r = vtk.vtkXMLPolyDataReader()
        r.SetFileName(path)
    else:
        r = vtk.vtkPolyDataReader()
        r.SetFileName(path)
        assert r.IsFilePolyData(), path + ": not a polydata file"
    r.Update()
    o = r.GetOutput()
    want_faces = rep["polygons"] if "--polygons" in opts else rep["triangles"]
    t = vtk.vtkTriangleFilter(); t.SetInputData(o)
    m = vtk.vtkMassProperties(); m.SetInputConnection(t.GetOutputPort()); m.Update()
    got = (o.GetNumberOfPoints(), o.GetNumberOfPolys(), o.GetPointData().GetNormals() is not None)
    want = (rep["vertices"], want_faces, "--normals" in opts)
    ok = got == want
    # planar polygons (no --relocate): triangulating them changes neither area nor volume
    if "--relocate" not in opts:
        ok = ok and abs(m.GetSurfaceArea() / rep["area_world"] - 1) < 1e-5
        ok = ok and abs(m.GetVolume() / rep["volume_world"] - 1) < 1e-5
    if not ok:
        bad += 1
        print("FAIL:", path, opts, got, want, m.GetSurfaceArea(), rep["area_world"], m.GetVolume(), rep["volume_world"])
sys.exit(1 if bad else 0)
PY
else
  [ "${HOCT_REQUIRE_DATA:-}" = 1 ] && fail "python3-vtk9 is missing and HOCT_REQUIRE_DATA=1"
  echo "skip: python3-vtk9 is absent, VTK meshes not read back"
fi
expect 0 "$HOCT" surface "$T/s.nrrd" --iso 1000 -o /dev/null   # a device: PLY, as before

# ---- build writes .hoct only -------------------------------------------------------------
for bad in x.nrrd x.nii x; do
  expect 2 "$HOCT" build "$T/s.nrrd" -u 1 -o "$T/$bad"
  grep -q "build writes a .hoct file" "$W/err" || fail "build -o $bad: $(cat "$W/err")"
  [ -e "$T/$bad" ] && fail "build -o $bad wrote a file"
done
expect 0 "$HOCT" build "$T/s.nrrd" -u 1 -o "$T/S.HOCT"
expect 0 "$HOCT" build "$T/s.nrrd" -u 0 -o "$T/s.hoct"

# ---- decode and phantom: the same volume outputs -----------------------------------------
for cmd in "decode $T/s.hoct" "phantom sphere --dims 30,34,38"; do
  for bad in x.mha x.vtk x.raw x; do
    expect 2 "$HOCT" $cmd -o "$T/$bad"
    grep -q "must end in .nrrd, .nhdr, .nii or .nii.gz" "$W/err" || fail "$cmd -o $bad: $(cat "$W/err")"
    [ -e "$T/$bad" ] && fail "$cmd -o $bad wrote a file"
  done
  expect 2 "$HOCT" $cmd -o "$T/x.nii" --gzip
  for ok in a.nrrd a.nhdr a.nii a.nii.gz; do
    rm -f "$T/$ok"
    expect 0 "$HOCT" $cmd -o "$T/$ok"
    expect 0 "$HOCT" compare "$T/$ok" "$T/s.nrrd" --json
    json "j['identical'] and j['max_abs_diff'] == 0"
  done
done
expect 0 "$HOCT" phantom sphere --dims 9,9,9 -o - 
head -c 4 "$W/out" | grep -q NRRD || fail "phantom -o - is not NRRD"

# an LPS volume with an oblique direction and an origin: NIfTI holds it in RAS
"$PY" - "$T/lps.nrrd" <<'PY' || fail "cannot write the LPS test volume"
import sys, struct, math
c, s = math.cos(0.3), math.sin(0.3)
hdr = ("NRRD0004\ntype: int16\ndimension: 3\nspace: left-posterior-superior\nsizes: 12 10 8\n"
       "space directions: (%r,%r,0) (%r,%r,0) (0,0,2.5)\nkinds: domain domain domain\n"
       "endian: little\nencoding: raw\nspace origin: (-10.5,20.25,-7)\n\n"
       % (0.5 * c, 0.5 * s, -0.75 * s, 0.75 * c))
data = b"".join(struct.pack("<h", (i * 7 + j * 13 + k * 29) % 2000 - 1000)
                for k in range(8) for j in range(10) for i in range(12))
open(sys.argv[1], "wb").write(hdr.encode() + data)
PY
expect 0 "$HOCT" build "$T/lps.nrrd" -u 0 -o "$T/lps.hoct"
expect 0 "$HOCT" decode "$T/lps.hoct" -o "$T/lps.nii.gz"
expect 0 "$HOCT" info "$T/lps.nii.gz" --json
json "j['space'] == 'RAS' and j['dims'] == [12, 10, 8]"
expect 0 "$HOCT" compare "$T/lps.nii.gz" "$T/lps.nrrd" --json
json "j['max_abs_diff'] == 0"
if "$PY" -c 'import nibabel' 2>/dev/null; then
  "$PY" - "$T/lps.nii.gz" "$T/a.nii" "$T/s.nrrd" <<'PY' || fail "nibabel reads another volume or geometry"
import sys, math, numpy as np, nibabel as nib
img = nib.load(sys.argv[1])
c, s = math.cos(0.3), math.sin(0.3)
lps = np.array([[0.5 * c, -0.75 * s, 0, -10.5], [0.5 * s, 0.75 * c, 0, 20.25], [0, 0, 2.5, -7], [0, 0, 0, 1]])
ras = np.diag([-1, -1, 1, 1]) @ lps
for aff in (img.affine, img.get_qform()):
    assert np.allclose(aff, ras, atol=1e-5), (aff, ras)
a = np.asarray(img.dataobj)
assert a.shape == (12, 10, 8) and a.dtype == np.int16
i, j, k = np.meshgrid(np.arange(12), np.arange(10), np.arange(8), indexing="ij")
assert (a == (i * 7 + j * 13 + k * 29) % 2000 - 1000).all()
b = nib.load(sys.argv[2])
assert b.shape == (30, 34, 38) and b.header.get_data_dtype() == np.uint16
PY
else
  echo "skip: python3-nibabel is absent, NIfTI not read by another reader"
fi

# a sheared grid: the sform holds it exactly; a qform (a rotation) cannot, so it is left out
"$PY" - "$T/shear.nrrd" <<'PY' || fail "cannot write the sheared test volume"
import sys, struct
hdr = ("NRRD0004\ntype: uint8\ndimension: 3\nspace: left-posterior-superior\nsizes: 6 5 4\n"
       "space directions: (0,1.5,0) (-2,0,0) (0,0.3,3)\nkinds: domain domain domain\n"
       "encoding: raw\nspace origin: (1,2,3)\n\n")
open(sys.argv[1], "wb").write(hdr.encode() + bytes((i * 37) % 251 for i in range(120)))
PY
expect 0 "$HOCT" build "$T/shear.nrrd" -u 0 -o "$T/shear.hoct"
expect 0 "$HOCT" decode "$T/shear.hoct" -o "$T/shear.nii"
"$PY" - "$T/shear.nii" <<'PY' || fail "a sheared NIfTI has a qform, or a wrong sform"
import sys, struct
h = open(sys.argv[1], "rb").read(348)
qcode, scode = struct.unpack_from("<hh", h, 252)
srow = struct.unpack_from("<12f", h, 280)
want = (0, 2, 0, -1, -1.5, 0, -0.3, -2, 0, 0, 3, 3)  # LPS to RAS: rows x and y negated
assert qcode == 0 and scode == 1, (qcode, scode)
assert all(abs(a - b) < 1e-5 for a, b in zip(srow, want)), srow
PY

[ "$fails" -eq 0 ] || exit 1
echo "formats: all checks passed"
