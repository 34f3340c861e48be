#!/bin/sh
# What hoct surface writes into mesh files and says about them (issue 15): options that a
# format cannot hold are usage errors (STL with --normals or --polygons).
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

[ "$fails" -eq 0 ] || exit 1
echo "mesh_files: all checks passed"
