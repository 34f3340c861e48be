#!/bin/sh
# hoct compare compares the geometry too (issue 15): spacing, origin, direction and space
# differences are named, in text and JSON, and "identical" needs both the samples and the
# geometry to agree; LPS against RAS is compared as the same points.
# Usage: sh cli_compare_geometry.sh PATH/TO/hoct
NAME=compare_geometry
. "$(dirname "$0")/lib_cli.sh"

expect 0 "$HOCT" phantom sphere -o "$T/s.nhdr" --dims 12,10,8   # s.nhdr + s.raw
# the same samples (s.raw) under other headers
hdr() { # NAME SPACE-LINE DIRECTIONS ORIGIN
  printf 'NRRD0004\ntype: uint16\ndimension: 3\n%bsizes: 12 10 8\nspace directions: %s\nkinds: domain domain domain\nendian: little\nencoding: raw\nspace origin: %s\ndata file: s.raw\n\n' \
    "$2" "$3" "$4" >"$T/$1.nhdr"
}
hdr lps 'space: left-posterior-superior\n' '(1,0,0) (0,1,0) (0,0,1)' '(0,0,0)'
hdr lps2 'space: left-posterior-superior\n' '(1,0,0) (0,1,0) (0,0,2)' '(0,0,0)'
hdr lps3 'space: left-posterior-superior\n' '(0,1,0) (1,0,0) (0,0,1)' '(0,0,0)'
hdr lps4 'space: left-posterior-superior\n' '(1,0,0) (0,1,0) (0,0,1)' '(5,0,-2.5)'
hdr ras 'space: right-anterior-superior\n' '(-1,0,0) (0,-1,0) (0,0,1)' '(-0,-0,0)'
hdr ras2 'space: right-anterior-superior\n' '(1,0,0) (0,1,0) (0,0,1)' '(0,0,0)'

check() { # A B SAME DIFFERS...
  a=$1 b=$2 same=$3; shift 3
  dl=$(printf "'%s'," "$@"); [ $# -gt 0 ] || dl=""
  expect 0 "$HOCT" compare "$T/$a" "$T/$b" --json
  json "j['samples_identical'] and j['max_abs_diff'] == 0 and j['geometry']['same'] == $same and j['identical'] == $same and j['geometry']['differs'] == [$dl]"
  expect 0 "$HOCT" compare "$T/$a" "$T/$b"
  if [ "$same" = True ]; then
    grep -q '^geometry *same' "$W/out" || fail "$a vs $b: no 'geometry same' line: $(cat "$W/out")"
    grep -q '^identical *yes' "$W/out" || fail "$a vs $b: not identical: $(cat "$W/out")"
  else
    grep -q "^geometry *differs: $*\$" "$W/out" || fail "$a vs $b: the geometry line does not name $*: $(cat "$W/out")"
    grep -q '^identical *no' "$W/out" || fail "$a vs $b: said identical: $(cat "$W/out")"
    for what in "$@"; do
      grep -q "^  $what " "$W/out" || fail "$a vs $b: both values of $what are not shown: $(cat "$W/out")"
    done
  fi
}
check lps.nhdr lps.nhdr True
check lps.nhdr lps2.nhdr False spacing
check lps.nhdr lps3.nhdr False direction
check lps.nhdr lps4.nhdr False origin
check lps.nhdr ras.nhdr True                    # the same points, named in RAS
check lps.nhdr ras2.nhdr False direction        # x and y mirrored
check s.nhdr lps.nhdr False space               # unknown against LPS
expect 0 "$HOCT" compare "$T/s.nhdr" "$T/s.raw" --raw-dims 12,10,8 --raw-type uint16 --raw-spacing 1,1,3 --json
json "j['samples_identical'] and not j['identical'] and j['geometry']['differs'] == ['spacing'] and j['geometry']['spacing'] == [[1, 1, 1], [1, 1, 3]]"
# a lossless .hoct and a NIfTI written from it keep the geometry (NIfTI: float32, RAS)
expect 0 "$HOCT" build "$T/lps4.nhdr" -u 0 -o "$T/l.hoct"
expect 0 "$HOCT" decode "$T/l.hoct" -o "$T/l.nii.gz"
expect 0 "$HOCT" compare "$T/lps4.nhdr" "$T/l.hoct" --json
json "j['identical']"
expect 0 "$HOCT" compare "$T/lps4.nhdr" "$T/l.nii.gz" --json
json "j['identical'] and j['geometry']['space'] == ['LPS', 'RAS']"

[ "$fails" -eq 0 ] || exit 1
echo "compare_geometry: all checks passed"
