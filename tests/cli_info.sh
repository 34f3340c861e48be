#!/bin/sh
# hoct info on the shared scans gives the value statistics that shared/data/README.md states
# (found there with independent tools), and the geometry of their headers.
# Usage: sh cli_info.sh PATH/TO/hoct   (env: HOCT_DATA_DIR, HOCT_PYTHON, HOCT_REQUIRE_DATA)
NAME=info
. "$(dirname "$0")/lib_cli.sh"
checked=0

# scan NAME PYTHON-CONDITION: info --json of NAME/NAME.nhdr satisfies the condition (j)
scan() {
  f="$DATA/$1/$1.nhdr"
  if [ ! -r "$f" ]; then
    if [ "$HOCT_REQUIRE_DATA" = 1 ]; then fail "shared scan $f is missing and HOCT_REQUIRE_DATA=1"
    else echo "skip: shared scan $f is absent"; fi
    return
  fi
  if ! "$HOCT" info "$f" --json >"$T/out" 2>"$T/err"; then
    grep -q 'not built yet' "$T/err" && { echo "skip: $(cat "$T/err")"; return; }
    fail "info $f: $(cat "$T/err")"; return
  fi
  checked=$((checked + 1))
  "$PY" -c 'import json,sys; j=json.load(open(sys.argv[1])); p=j["percentiles"]; sys.exit(0 if eval(sys.argv[2]) else 1)' \
    "$T/out" "$2" 2>"$T/pyerr" || fail "$1: '$2' does not hold: $(tail -n 1 "$T/pyerr") $(tr -d '\n' <"$T/out" | head -c 600)"
  "$HOCT" info "$f" >"$T/txt" 2>&1 || fail "info $f (text) failed"
  grep -q '^histogram *\[' "$T/txt" || fail "$1: no histogram line"
}

# README: cthead uint16 256 256 113, spacings 1 1 2, 0 .. 3272, mean 379.5, 1% 0, 50% 52, 99% 2294
scan cthead "j['dims'] == [256, 256, 113] and j['type'] == 'uint16' and j['spacing'] == [1, 1, 2] \
  and j['min'] == 0 and j['max'] == 3272 and abs(j['mean'] - 379.5) < 0.05 \
  and p['p1'] == 0 and p['p50'] == 52 and p['p99'] == 2294 and p['exact']"
# tooth uint16 103 94 161, 0 .. 1300, mean 526.9, 1% 360, 50% 405, 99% 1218
scan tooth "j['dims'] == [103, 94, 161] and j['type'] == 'uint16' and j['min'] == 0 \
  and j['max'] == 1300 and abs(j['mean'] - 526.9) < 0.05 \
  and p['p1'] == 360 and p['p50'] == 405 and p['p99'] == 1218"
# engine uint8 256 256 128, 0 .. 255, mean 20.7, 50% 0, 99% 163
scan engine "j['dims'] == [256, 256, 128] and j['type'] == 'uint8' and j['min'] == 0 \
  and j['max'] == 255 and abs(j['mean'] - 20.7) < 0.05 and p['p50'] == 0 and p['p99'] == 163"
# stent int16 128 128 256, 0 .. 2000, mean 35; 74% of the voxels are 0
scan stent "j['dims'] == [128, 128, 256] and j['type'] == 'int16' and j['min'] == 0 \
  and j['max'] == 2000 and abs(j['mean'] - 35) < 0.5 and p['p50'] == 0 \
  and j['histogram']['counts'][0] >= 0.74 * j['samples']"

# the raw options: the tooth's samples read as raw, big-endian and behind a 100-byte header
raw="$DATA/tooth/tooth.raw"
if [ -r "$raw" ] && "$HOCT" info "$DATA/tooth/tooth.nhdr" >/dev/null 2>&1; then
  R="--raw-dims 103,94,161 --raw-type uint16"
  # shellcheck disable=SC2086
  "$HOCT" compare "$DATA/tooth/tooth.nhdr" "$raw" $R --tolerance 0 >"$T/out" 2>"$T/err" ||
    fail "tooth.raw read as raw differs from tooth.nhdr: $(cat "$T/err" "$T/out")"
  "$PY" -c '
import sys
d = open(sys.argv[1], "rb").read()
sw = bytearray(len(d)); sw[0::2] = d[1::2]; sw[1::2] = d[0::2]
open(sys.argv[2], "wb").write(bytes(sw))
open(sys.argv[3], "wb").write(b"\xab" * 100 + d)
' "$raw" "$T/tooth-be.bin" "$T/tooth-off.bin" || fail "could not write the raw variants"
  # shellcheck disable=SC2086
  "$HOCT" compare "$DATA/tooth/tooth.nhdr" "$T/tooth-be.bin" $R --raw-big-endian --tolerance 0 \
    >"$T/out" 2>"$T/err" || fail "big-endian raw: $(cat "$T/err" "$T/out")"
  # shellcheck disable=SC2086
  "$HOCT" compare "$DATA/tooth/tooth.nhdr" "$T/tooth-be.bin" $R --tolerance 0 >"$T/out" 2>&1 &&
    fail "big-endian data read as little-endian compared equal"
  # shellcheck disable=SC2086
  "$HOCT" compare "$DATA/tooth/tooth.nhdr" "$T/tooth-off.bin" $R --raw-offset 100 --tolerance 0 \
    >"$T/out" 2>"$T/err" || fail "raw with offset: $(cat "$T/err" "$T/out")"
  # shellcheck disable=SC2086
  "$HOCT" info "$T/tooth-off.bin" $R --raw-offset 100 --raw-spacing 0.5,0.5,2 --json >"$T/out" 2>"$T/err" ||
    fail "info raw: $(cat "$T/err")"
  "$PY" -c 'import json,sys; j=json.load(open(sys.argv[1])); sys.exit(0 if j["spacing"] == [0.5, 0.5, 2] and j["percentiles"]["p50"] == 405 else 1)' \
    "$T/out" || fail "info of the raw tooth: $(tr -d '\n' <"$T/out" | head -c 400)"
fi

if [ "$fails" -ne 0 ]; then
  echo "cli_info: $fails check(s) failed" >&2
  exit 1
fi
[ "$checked" -eq 0 ] && { echo "cli_info: no shared scan could be read; skipped"; exit 77; }
echo "cli_info: all checks passed ($checked scans)"
