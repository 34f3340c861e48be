#!/bin/sh
# Spacings that are not finite positive numbers the tools can use are refused by every reader,
# naming the file and the spacing: NaN and Inf (a NRRD "spacings: nan" is not "unknown"), and
# huge ones with the right reason (1e308 is not "zero"); a large but usable one is read.
# Usage: sh cli_spacing.sh PATH/TO/hoct
NAME=spacing
. "$(dirname "$0")/lib_cli.sh"
# refused FILE WORD: hoct info FILE fails, naming the file and saying WORD
refused() {
  expect 1 "$HOCT" info "$1"
  grep -q "$(basename "$1")" "$W/err" || fail "$1: the message does not name the file: $(cat "$W/err")"
  grep -qi "$2" "$W/err" || fail "$1: the message does not say '$2': $(cat "$W/err")"
}
head -c 8 /dev/zero >"$T/d.raw"
nrrd() { # NAME SPACINGS
  printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nspacings: %s\nencoding: raw\ndata file: d.raw\n' "$2" >"$T/$1.nhdr"
}
mha() { # NAME SPACING
  printf 'ObjectType = Image\nNDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementSpacing = %s\nElementDataFile = d.raw\n' "$2" >"$T/$1.mhd"
}
vtk() { # NAME SPACING
  { printf '# vtk DataFile Version 3.0\nhoct\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 2 2 2\nSPACING %s\nORIGIN 0 0 0\nPOINT_DATA 8\nSCALARS v unsigned_char 1\nLOOKUP_TABLE default\n' "$2"; head -c 8 /dev/zero; } >"$T/$1.vtk"
}
nii() { # NAME PIXDIM1
  "$PY" - "$T/$1.nii" "$2" <<'PYEOF'
import struct, sys
h = bytearray(348)
struct.pack_into('<i', h, 0, 348)
struct.pack_into('<8h', h, 40, 3, 2, 2, 2, 1, 1, 1, 1)
struct.pack_into('<hh', h, 70, 2, 8)            # datatype uint8, bitpix
struct.pack_into('<8f', h, 76, 1, float(sys.argv[2]), 1, 1, 1, 1, 1, 1)
struct.pack_into('<f', h, 108, 352)              # vox_offset
struct.pack_into('<f', h, 112, 1)                # scl_slope
h[344:348] = b'n+1\0'
open(sys.argv[1], 'wb').write(bytes(h) + b'\0' * 4 + b'\0' * 8)
PYEOF
}

nrrd nan 'nan 1 1';     refused "$T/nan.nhdr" spacing
nrrd inf '1 inf 1';     refused "$T/inf.nhdr" spacing
nrrd huge '1 1 1e308';  refused "$T/huge.nhdr" 'larger than'
grep -qi zero "$W/err" && fail "a spacing of 1e308 is called zero: $(cat "$W/err")"
mha nan 'nan 1 1';      refused "$T/nan.mhd" spacing
mha inf '1 inf 1';      refused "$T/inf.mhd" spacing
mha huge '1 1e308 1';   refused "$T/huge.mhd" 'larger than'
vtk nan 'nan 1 1';      refused "$T/nan.vtk" spacing
vtk inf '1 1 inf';      refused "$T/inf.vtk" spacing
vtk huge '1e308 1 1';   refused "$T/huge.vtk" 'larger than'
nii nan nan;            refused "$T/nan.nii" spacing
nii inf inf;            refused "$T/inf.nii" spacing
# usable: no spacings at all (unknown: 1), and a large finite one
printf 'NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\ndata file: d.raw\n' >"$T/none.nhdr"
expect 0 "$HOCT" info "$T/none.nhdr"
nrrd big '1 1 1e15';    expect 0 "$HOCT" info "$T/big.nhdr"

[ "$fails" -eq 0 ] || exit 1
echo "cli_spacing: all checks passed"
