#!/bin/sh
# DICOM through the CLI (series written by tests/gen/make_dicom.py): hoct info DIR (text and
# JSON geometry), hoct build DIR -u 4 and the .hoct within 4 of the series, a .dcm file as the
# input, --series on a folder of two series (and the refusal without it), and a bad series
# refused by build, which writes nothing.
# Usage: sh cli_dicom.sh PATH/TO/hoct
NAME=dicom
. "$(dirname "$0")/lib_cli.sh"
SRC=${HOCT_TEST_SRC:-$(dirname "$0")}
req=${HOCT_REQUIRE_DATA:-0}
mkdir "$T/empty"
if "$HOCT" info "$T/empty" 2>&1 | grep -q "built without DICOM"; then
  echo "skip: hoct is built without DICOM"; exit 77
fi
if ! "$PY" -c 'import pydicom, numpy' 2>/dev/null; then
  echo "skip: $PY has no pydicom (apt install python3-pydicom)"; [ "$req" = 1 ] && exit 1; exit 77
fi
"$PY" "$SRC/gen/make_dicom.py" "$DATA" "$T/dcm" || { echo "FAIL: make_dicom.py"; exit 1; }
S=$T/dcm/synth

expect 0 "$HOCT" info "$S"
grep -q '^space *LPS' "$W/out" || fail "info $S: no 'space LPS' line: $(cat "$W/out")"
expect 0 "$HOCT" info "$S" --json
json 'j["dims"] == [20, 14, 10] and j["type"] == "int16" and j["space"] == "LPS"'
json 'j["min"] >= -1024 and j["max"] <= 4000 - 1024'

expect 0 "$HOCT" build "$S" -u 4 -o "$T/s.hoct"
expect 0 "$HOCT" info "$T/s.hoct" --json
json 'j["dims"] == [20, 14, 10] and j["type"] == "int16" and j["space"] == "LPS"'
expect 0 "$HOCT" compare "$S" "$T/s.hoct" --tolerance 4
# one file of the series stands for it
f=$(ls "$S" | grep '\.dcm$' | grep -v report | head -n 1)
expect 0 "$HOCT" compare "$S/$f" "$S" --tolerance 0

if [ -d "$T/dcm/cthead" ]; then
  expect 0 "$HOCT" build "$T/dcm/cthead" -u 4 -o "$T/c.hoct"
  expect 0 "$HOCT" compare "$T/dcm/cthead" "$T/c.hoct" --tolerance 4 --json
  json 'j["max_abs_diff"] <= 4 and j["samples"] == 192 * 160 * 64'
  expect 0 "$HOCT" info "$T/c.hoct" --json
  json 'j["dims"] == [192, 160, 64] and abs(j["spacing"][2] - 1.7) < 1e-6'
elif [ "$req" = 1 ]; then
  fail "shared cthead is missing and HOCT_REQUIRE_DATA=1"
fi

# two series: refused naming both, read with --series
expect 1 "$HOCT" info "$T/dcm/twoser"
grep -q "2 series" "$W/err" && grep -q -- "--series" "$W/err" &&
  grep -q "1.2.826.0.1.3680043.8.498.107" "$W/err" || fail "two series: $(cat "$W/err")"
expect 0 "$HOCT" info "$T/dcm/twoser" --series 1.2.826.0.1.3680043.8.498.107 --json
json 'j["dims"] == [12, 10, 5] and j["spacing"][2] == 2'

# a bad series: build refuses and writes nothing
expect 1 "$HOCT" build "$T/dcm/bad_tilt" -u 0 -o "$T/tilt.hoct"
grep -q "gantry tilt" "$W/err" || fail "tilt: $(cat "$W/err")"
[ ! -e "$T/tilt.hoct" ] || fail "build of a refused series wrote $T/tilt.hoct"
expect 1 "$HOCT" info "$T/empty"
grep -q "empty folder" "$W/err" || fail "empty: $(cat "$W/err")"

[ "$fails" = 0 ] || exit 1
echo "cli_dicom: all checks passed"
