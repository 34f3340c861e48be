#!/bin/sh
# build + info + decode + compare through the command line, on a phantom written as NRRD and
# on the shared tooth CT: u = 0 decodes to the input exactly, u = 4 within 4; geometry kept;
# every --json output parses.
# Usage: sh cli_roundtrip.sh PATH/TO/hoct   (env: HOCT_DATA_DIR, HOCT_PYTHON, HOCT_REQUIRE_DATA)
NAME=roundtrip
. "$(dirname "$0")/lib_cli.sh"
json_parses() {
  "$PY" -c 'import json,sys; json.load(sys.stdin)' <"$T/out" 2>"$T/pyerr" ||
    fail "$1: --json output does not parse: $(tail -n 1 "$T/pyerr")"
}

# Skip while the pipeline is not built yet.
"$HOCT" phantom sphere -o "$T/probe.nrrd" --dims 9,9,9 >/dev/null 2>"$T/err" &&
  "$HOCT" build "$T/probe.nrrd" -u 0 -o "$T/probe.hoct" >/dev/null 2>>"$T/err"
if [ $? -ne 0 ]; then
  if grep -q 'not built yet' "$T/err"; then
    echo "cli_roundtrip: skipped, not built yet: $(head -n 1 "$T/err")"
    exit 77
  fi
  fail "a 9^3 sphere does not build: $(cat "$T/err")"
fi

# roundtrip NAME INPUT: build at u = 0 and 4, check info, decode, compare, geometry
roundtrip() {
  name=$1 in=$2
  expect 0 "$HOCT" info "$in" --json
  json_parses "info $in"
  cp "$T/out" "$T/$name-in.json"
  for u in 0 4; do
    h="$T/$name-u$u.hoct"
    expect 0 "$HOCT" build "$in" -u $u -o "$h"
    [ -s "$T/err" ] && fail "build wrote to stderr without a terminal: $(head -c 300 "$T/err")"
    grep -q '^output .*[0-9] \(B\|KiB\|MiB\)$' "$T/out" || fail "build report: no size in binary units: $(cat "$T/out")"
    grep -q '^ratio' "$T/out" || fail "build report lacks the ratio: $(cat "$T/out")"
    grep -q '^error *max' "$T/out" || fail "build report lacks the error: $(cat "$T/out")"
    expect 0 "$HOCT" build "$in" -u $u -o "$h" --json
    json_parses "build --json"
    json "j['u'] == $u and j['max_error'] <= $u and j['within_u'] and j['compressed_bytes'] > 0"
    expect 0 "$HOCT" info "$h"
    grep -q '^kind *hoct' "$T/out" || fail "info $h: not recognised as .hoct"
    grep -q '^depth' "$T/out" || fail "info $h: no depth"
    expect 0 "$HOCT" info "$h" --json
    json_parses "info $h --json"
    json "j['kind'] == 'hoct' and j['u'] == $u and j['depth'] >= 1"
    json "len(j['levels']) == j['depth'] + 1 and j['levels'][0]['nodes'] == 1"
    json "j['compressed_bytes'] > 0 and abs(j['u_nodal'] + j['u_quant'] - j['u']) < 1e-9"
    json "0 <= j['samples_from_nonleaf'] <= j['samples']"
    cp "$T/out" "$T/$name-u$u.json"
    # the same file without its extension is still recognised by its magic
    cp "$h" "$T/$name-u$u.bin"
    expect 0 "$HOCT" info "$T/$name-u$u.bin" --json
    json "j['kind'] == 'hoct'"
    for out in "$T/$name-u$u.nrrd" "$T/$name-u$u.nhdr"; do
      expect 0 "$HOCT" decode "$h" -o "$out"
      expect 0 "$HOCT" compare "$in" "$out" --tolerance $u --json
      json_parses "compare --json"
      json "j['max_abs_diff'] <= $u and (j['identical'] or $u > 0)"
      expect 0 "$HOCT" info "$out" --json
      json_parses "info $out"
      "$PY" -c '
import json, sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
keys = ["dims", "type", "spacing", "origin", "direction", "space"]
bad = [k for k in keys if a[k] != b[k]]
sys.exit("geometry differs: " + ", ".join("%s %s vs %s" % (k, a[k], b[k]) for k in bad) if bad else 0)
' "$T/$name-in.json" "$T/out" || fail "$out: decoded geometry differs from $in"
    done
    expect 0 "$HOCT" decode "$h" -o "$T/$name-u$u-gz.nrrd" --gzip
    expect 0 "$HOCT" compare "$in" "$T/$name-u$u-gz.nrrd" --tolerance $u
    # compare reads a .hoct directly too
    expect 0 "$HOCT" compare "$in" "$h" --tolerance $u
    grep -q '^max_abs_diff' "$T/out" || fail "compare prints no max_abs_diff"
  done
  # lossless really is lossless
  expect 0 "$HOCT" compare "$in" "$T/$name-u0.nrrd" --tolerance 0
  grep -q '^max_abs_diff 0$' "$T/out" || fail "$name at u = 0 is not exact: $(cat "$T/out")"
}

expect 0 "$HOCT" phantom shepp-logan -o "$T/sl.nrrd" --dims 41,37,33 --type int16
roundtrip shepp-logan "$T/sl.nrrd"
# a piecewise-constant phantom compresses even losslessly
expect 0 "$HOCT" build "$T/sl.nrrd" -u 0 -o "$T/sl.hoct" --json
json "j['ratio'] > 2 and j['compressed_bytes'] < j['raw_bytes']"
expect 0 "$HOCT" phantom sphere -o "$T/ball.nhdr" --dims 20,21,22 --type float32 --radius 6
roundtrip sphere-float "$T/ball.nhdr"

# a .hoct is not an input to build
expect 2 "$HOCT" build "$T/shepp-logan-u0.hoct" -u 1 -o "$T/again.hoct"
grep -q 'already a .hoct' "$T/err" || fail "build from a .hoct: $(cat "$T/err")"

# the progress bar appears on a terminal (script(1) gives one), and only there
if command -v script >/dev/null 2>&1 && script -qec true /dev/null >/dev/null 2>&1; then
  script -qec "$HOCT build $T/sl.nrrd -u 1 -o $T/tty.hoct" /dev/null >"$T/tty.out" 2>&1 ||
    fail "build under script(1) failed: $(tail -c 300 "$T/tty.out")"
  grep -q '\[#*\.*\] *[0-9.]*%' "$T/tty.out" || fail "no progress bar on a terminal: $(head -c 300 "$T/tty.out")"
else
  echo "skip: script(1) unavailable; progress bar on a terminal not checked"
fi

# a decoded volume differs from a shifted one: compare fails over tolerance
expect 0 "$HOCT" phantom random -o "$T/r1.nrrd" --dims 9,9,9 --seed 1
expect 0 "$HOCT" phantom random -o "$T/r2.nrrd" --dims 9,9,9 --seed 2
expect 1 "$HOCT" compare "$T/r1.nrrd" "$T/r2.nrrd" --tolerance 0
expect 0 "$HOCT" phantom random -o "$T/r3.nrrd" --dims 9,9,8 --seed 2
expect 1 "$HOCT" compare "$T/r1.nrrd" "$T/r3.nrrd"

tooth="${HOCT_DATA_DIR:-../shared/data}/tooth/tooth.nhdr"
if [ -r "$tooth" ]; then
  roundtrip tooth "$tooth"
  # the same data read as raw
  raw="${HOCT_DATA_DIR:-../shared/data}/tooth/tooth.raw"
  expect 0 "$HOCT" build "$raw" --raw-dims 103,94,161 --raw-type uint16 -u 0 -o "$T/raw.hoct"
  expect 0 "$HOCT" compare "$tooth" "$T/raw.hoct" --tolerance 0
elif [ "$HOCT_REQUIRE_DATA" = 1 ]; then
  fail "shared scan $tooth is missing and HOCT_REQUIRE_DATA=1"
else
  echo "skip: shared scan $tooth is absent"
fi

if [ "$fails" -ne 0 ]; then
  echo "cli_roundtrip: $fails check(s) failed" >&2
  exit 1
fi
echo "cli_roundtrip: all checks passed"
