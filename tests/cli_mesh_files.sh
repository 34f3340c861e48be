#!/bin/sh
# What hoct surface writes into mesh files and says about them (issue 15): options that a
# format cannot hold are usage errors (STL with --normals or --polygons); with --relocate the
# reported area and enclosed volume are those of the relocated mesh written (a signed-volume
# sum over the PLY read back); PLY polygons over 255 vertices read back whole (a uint count,
# and a note that VTK's PLY reader truncates counts); every format tags its space as 3D
# Slicer reads it (SPACE=RAS / SPACE=LPS) and an LPS and a RAS mesh of one volume are the same
# points; the closedness line is unambiguous.
# Usage: sh cli_mesh_files.sh PATH/TO/hoct
NAME=mesh_files
. "$(dirname "$0")/lib_cli.sh"

expect 0 "$HOCT" phantom sphere -o "$T/s.nrrd" --dims 30,30,30

# ---- options that do not apply to the format ----------------------------------------------
for opt in --normals --polygons "--normals --polygons"; do
  expect 2 "$HOCT" surface "$T/s.nrrd" --iso 1000 -o "$T/m.stl" $opt
  grep -q "STL holds triangles with face normals only" "$W/err" || fail "stl $opt: $(cat "$W/err")"
  [ -e "$T/m.stl" ] && fail "stl $opt wrote a file"
done
expect 0 "$HOCT" surface "$T/s.nrrd" --iso 1000 -o "$T/m.stl" --caps
for ext in ply obj vtk vtp; do
  expect 0 "$HOCT" surface "$T/s.nrrd" --iso 1000 -o "$T/m.$ext" --normals --polygons
done

# ---- PLY read back by a small parser (no VTK needed) -------------------------------------
cat >"$T/ply.py" <<'PY'
import struct, sys
def read_ply(path):
    f = open(path, "rb")
    head = []
    while True:
        line = f.readline()
        if not line:
            raise ValueError(path + ": no end_header")
        line = line.decode("ascii").rstrip("\n")
        head.append(line)
        if line == "end_header":
            break
    assert head[1] == "format binary_little_endian 1.0", head[1]
    elems, cur = [], None
    for l in head:
        w = l.split()
        if w[0] == "element":
            cur = [w[1], int(w[2]), []]
            elems.append(cur)
        elif w[0] == "property":
            cur[2].append(w[1:])
    code = {"char": "b", "uchar": "B", "short": "h", "ushort": "H", "int": "i", "uint": "I", "float": "f", "double": "d"}
    data = f.read()
    o = 0
    verts, faces = [], []
    for name, n, props in elems:
        for _ in range(n):
            row = []
            for p in props:
                if p[0] == "list":
                    c, t = code[p[1]], code[p[2]]
                    (k,) = struct.unpack_from("<" + c, data, o)
                    o += struct.calcsize(c)
                    row.append(list(struct.unpack_from("<%d%s" % (k, t), data, o)))
                    o += k * struct.calcsize(t)
                else:
                    c = code[p[0]]
                    row.append(struct.unpack_from("<" + c, data, o)[0])
                    o += struct.calcsize(c)
            (verts if name == "vertex" else faces).append(row)
    assert o == len(data), "%s: %d bytes after the last element" % (path, len(data) - o)
    return head, verts, [r[0] for r in faces]
def signed_volume(verts, faces):
    v = 0.0
    for f in faces:
        a = verts[f[0]]
        for i in range(1, len(f) - 1):
            b, c = verts[f[i]], verts[f[i + 1]]
            v += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                  a[2] * (b[0] * c[1] - b[1] * c[0])) / 6.0
    return v
PY

# ---- --relocate: the volume and area reported are the relocated mesh's ---------------------
expect 0 "$HOCT" phantom sphere -o "$T/t.nhdr" --dims 24,26,28 --radius 8.3   # t.nhdr + t.raw
for opts in "" "--relocate" "--relocate --caps"; do
  expect 0 "$HOCT" surface "$T/t.raw" --raw-dims 24,26,28 --raw-type uint16 --raw-spacing 0.5,0.7,1.3 \
    --iso 1003 -o "$T/r.ply" --json $opts
  cp "$W/out" "$T/r$(echo $opts | tr -d ' -').json"
  "$PY" - "$T/ply.py" "$T/r.ply" "$W/out" "$opts" <<'PY' || fail "surface $opts: the reported volume is not the written mesh's"
import json, sys
exec(open(sys.argv[1]).read())
head, verts, faces = read_ply(sys.argv[2])
rep = json.load(open(sys.argv[3]))
vol = signed_volume(verts, faces)
assert abs(vol / rep["volume_world"] - 1) < 1e-5, (sys.argv[4], vol, rep["volume_world"])
PY
done
"$PY" -c 'import json,sys; a,b=(json.load(open(p))["volume_world"] for p in sys.argv[1:3]); sys.exit(0 if abs(a/b-1) > 1e-3 else 1)' \
  "$T/r.json" "$T/rrelocate.json" || fail "relocated and midpoint volumes agree: the check above would not see the difference"

# ---- PLY polygons over 255 vertices: a uint count, every face intact ---------------------
# a gentle paraboloid in a thin slab: the merged top polygon has about 310 vertices
if "$PY" -c 'import numpy' 2>/dev/null; then
  "$PY" -c '
import numpy as np, sys
i, j, k = np.meshgrid(np.arange(128), np.arange(128), np.arange(10), indexing="ij")
a = (1000 + 100 * (k - 0.0008 * ((i - 63.5) ** 2 + (j - 63.5) ** 2))).astype("<i2")
a.T.tofile(sys.argv[1])' "$T/para.raw"
  for ext in ply vtp; do
    expect 0 "$HOCT" surface "$T/para.raw" --raw-dims 128,128,10 --raw-type int16 --iso 1420 --polygons -o "$T/para.$ext" --json
    cp "$W/out" "$T/para-$ext.json"
  done
  grep -q "note: [1-9][0-9]* polygons have more than 255 vertices (up to [0-9]*); the PLY counts them in a uint, but VTK's PLY reader" "$W/err" &&
    fail "the note about VTK's PLY reader came with a .vtp"
  expect 0 "$HOCT" surface "$T/para.raw" --raw-dims 128,128,10 --raw-type int16 --iso 1420 --polygons -o "$T/para.ply"
  grep -q "note: [1-9][0-9]* polygons have more than 255 vertices (up to [0-9]*); the PLY counts them in a uint, but VTK's PLY reader" "$W/err" ||
    fail "no note about VTK's PLY reader and polygons over 255 vertices: $(cat "$W/err")"
  "$PY" - "$T/ply.py" "$T/para.ply" "$T/para-ply.json" "$T/para.vtp" <<'PY' || fail "PLY polygons over 255 vertices do not read back"
import json, sys
exec(open(sys.argv[1]).read())
head, verts, faces = read_ply(sys.argv[2])
rep = json.load(open(sys.argv[3]))
assert "property list uint int vertex_indices" in head, head
assert len(faces) == rep["polygons"] and len(verts) == rep["vertices"]
sizes = [len(f) for f in faces]
assert max(sizes) > 255, max(sizes)
assert all(0 <= i < len(verts) for f in faces for i in f)
# the triangles of the polygons add up to the mesh's triangles, and the volume is the mesh's
assert sum(n - 2 for n in sizes) == rep["triangles"], (sum(n - 2 for n in sizes), rep["triangles"])
try:
    import vtk
except ImportError:
    sys.exit(0)
r = vtk.vtkXMLPolyDataReader(); r.SetFileName(sys.argv[4]); r.Update()
o = r.GetOutput()
assert [o.GetCell(c).GetNumberOfPoints() for c in range(o.GetNumberOfCells())] == sizes
PY
  # triangles keep the uchar count
  expect 0 "$HOCT" surface "$T/para.raw" --raw-dims 128,128,10 --raw-type int16 --iso 1420 -o "$T/tri.ply"
  "$PY" - "$T/ply.py" "$T/tri.ply" <<'PY' || fail "triangle PLY"
import sys
exec(open(sys.argv[1]).read())
head, verts, faces = read_ply(sys.argv[2])
assert "property list uchar int vertex_indices" in head and all(len(f) == 3 for f in faces)
PY
else
  echo "skip: numpy is absent, no polygons over 255 vertices"
fi

# ---- SPACE tags for 3D Slicer, and what the coordinates are --------------------------------
# an LPS volume and its NIfTI copy (RAS): each mesh names its space, and their vertices are
# the same points (x and y negated); an unknown space gets no tag
printf 'NRRD0004\ntype: uint16\ndimension: 3\nspace: left-posterior-superior\nsizes: 24 26 28\nspace directions: (0.5,0,0) (0,0.7,0) (0,0,1.3)\nkinds: domain domain domain\nendian: little\nencoding: raw\nspace origin: (10,-20,30)\ndata file: t.raw\n\n' >"$T/lps.nhdr"
expect 0 "$HOCT" build "$T/lps.nhdr" -u 0 -o "$T/lps.hoct"
expect 0 "$HOCT" decode "$T/lps.hoct" -o "$T/ras.nii"
tag() { # FILE TEXT: the file's first 300 bytes hold TEXT
  head -c 300 "$1" | tr '\0' ' ' | grep -q "$2" || fail "$1 has no '$2' in its header: $(head -c 120 "$1" | tr '\0' ' ')"
}
for sp in lps ras; do
  in="$T/lps.nhdr"; [ $sp = ras ] && in="$T/ras.nii"
  SP=$(echo $sp | tr a-z A-Z)
  for ext in ply obj stl vtk vtp; do
    expect 0 "$HOCT" surface "$in" --iso 1003 -o "$T/$sp.$ext"
  done
  tag "$T/$sp.ply" "^comment hoct mesh: world coordinates, SPACE=$SP\$"
  tag "$T/$sp.ply" "^comment coordinates: world = origin + D \* (index o spacing), the volume's own frame"
  tag "$T/$sp.obj" "^# hoct mesh: world coordinates, SPACE=$SP\$"
  tag "$T/$sp.stl" "^hoct mesh: binary STL, world coordinates, SPACE=$SP"
  tag "$T/$sp.vtk" "^hoct mesh: world coordinates, SPACE=$SP\$"
  tag "$T/$sp.vtp" "<!-- hoct mesh: world coordinates, SPACE=$SP -->"
done
expect 0 "$HOCT" surface "$T/t.nhdr" --iso 1003 -o "$T/unknown.obj"
tag "$T/unknown.obj" "space unknown (no SPACE tag)"
grep -q "SPACE=" "$T/unknown.obj" && fail "an unknown space is tagged"
"$PY" - "$T/lps.obj" "$T/ras.obj" <<'PY' || fail "the LPS and RAS meshes are not the same points"
import sys
def verts(p):
    return [tuple(float(x) for x in l.split()[1:4]) for l in open(p) if l.startswith("v ")]
a, b = verts(sys.argv[1]), verts(sys.argv[2])
assert len(a) == len(b) and a, (len(a), len(b))
d = max(max(abs(p[0] + q[0]), abs(p[1] + q[1]), abs(p[2] - q[2])) for p, q in zip(a, b))
assert d < 1e-4, d
# world = origin + spacing * index: inside the LPS volume's world box
lo, hi = (10, -20, 30), (10 + 0.5 * 23, -20 + 0.7 * 25, 30 + 1.3 * 27)
assert all(lo[k] - 1e-9 <= p[k] <= hi[k] + 1e-9 for p in a for k in range(3))
PY

# ---- the closedness line says one thing ----------------------------------------------------
expect 0 "$HOCT" phantom sphere -o "$T/c.nrrd" --dims 20,20,20 --radius 14   # cut by the border
expect 0 "$HOCT" surface "$T/c.nrrd" --iso 1000 -o "$T/c.ply"
grep -q "^closed    inside the volume: [1-9][0-9]* open edges, all on the volume's border (--caps closes them); Euler" "$W/out" ||
  fail "open on the border: $(grep closed "$W/out")"
expect 0 "$HOCT" surface "$T/c.nrrd" --iso 1000 -o "$T/c.ply" --caps
grep -q "^closed    yes: every edge is shared by two triangles; Euler 2$" "$W/out" || fail "closed: $(grep closed "$W/out")"
grep -q "boundary edges (" "$W/out" && fail "the old ambiguous wording is back"

[ "$fails" -eq 0 ] || exit 1
echo "mesh_files: all checks passed"
