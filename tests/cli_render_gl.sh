#!/bin/sh
# hoct render --renderer gl|auto|cpu: the OpenGL renderer's PNG reads back at the requested
# size; with no EGL device (simulated: __EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent leaves
# glvnd no vendor, as on a machine without Mesa's EGL) --renderer gl is an error with no PNG
# and the default (auto) falls back to the CPU renderer with a one-line notice.
# Skips the GL half (exit 77 when nothing else ran) where this machine has no EGL device.
# Usage: sh cli_render_gl.sh PATH/TO/hoct
NAME=render_gl
. "$(dirname "$0")/lib_cli.sh"
err_has() { grep -F -q -- "$1" "$W/err" || fail "stderr lacks '$1': $(head -c 300 "$W/err")"; }
no_file() { [ ! -e "$1" ] || fail "$1 was left behind"; }
# png_size FILE W H: a PNG whose header says W x H
png_size() {
  "$PY" - "$@" <<'PYEOF' || fail "$1 is not a ${2}x${3} PNG"
import struct, sys
b = open(sys.argv[1], 'rb').read()
assert b[:8] == b'\x89PNG\r\n\x1a\n' and b[12:16] == b'IHDR'
w, h = struct.unpack('>II', b[16:24])
assert (w, h) == (int(sys.argv[2]), int(sys.argv[3])), (w, h)
PYEOF
}
expect 0 "$HOCT" phantom sphere -o "$T/s.nrrd" --dims 24,24,24 --type float32 --radius 6
expect 0 "$HOCT" build "$T/s.nrrd" -u 0 -o "$T/s.hoct"
NOEGL="__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent"

# no EGL: gl is an error, no file; auto falls back with one notice line; cpu says nothing
env $NOEGL "$HOCT" render "$T/s.hoct" --iso 1000 --size 24x20 --renderer gl -o "$T/x.png" \
  >"$W/out" 2>"$W/err"
[ $? -eq 1 ] || fail "--renderer gl without EGL: want exit 1"
grep -E -q "EGL|OpenGL" "$W/err" || fail "--renderer gl without EGL: no reason: $(cat "$W/err")"
no_file "$T/x.png"
env $NOEGL "$HOCT" render "$T/s.hoct" --iso 1000 --size 24x20 -o "$T/fb.png" >"$W/out" 2>"$W/err" ||
  fail "auto without EGL: exit $?"
err_has "using the CPU renderer"
[ "$(wc -l <"$W/err")" -eq 1 ] || fail "auto without EGL: want one notice line, got: $(cat "$W/err")"
grep -q "cpu renderer" "$W/out" || fail "auto without EGL: the summary does not say cpu"
png_size "$T/fb.png" 24 20
env $NOEGL "$HOCT" render "$T/s.hoct" --iso 1000 --size 24x20 --renderer cpu -o "$T/c.png" \
  >"$W/out" 2>"$W/err" || fail "cpu without EGL: exit $?"
[ ! -s "$W/err" ] || fail "--renderer cpu printed: $(cat "$W/err")"

# with the machine's EGL (skipped where it has none)
"$HOCT" render "$T/s.hoct" --iso 1000 --size 8x8 --renderer gl -o "$T/probe.png" >"$W/out" 2>"$W/err"
if [ $? -ne 0 ]; then
  echo "cli_render_gl: no OpenGL here ($(head -n 1 "$W/err")): the gl half skipped"
  [ "${HOCT_REQUIRE_GL:-0}" = 1 ] && fail "HOCT_REQUIRE_GL=1 and no OpenGL"
else
  expect 0 "$HOCT" render "$T/s.hoct" --iso 1000 --size 70x45 --renderer gl -o "$T/g.png" --json
  png_size "$T/g.png" 70 45
  json 'j["renderer"] == "gl" and j["width"] == 70 and j["height"] == 45'
  expect 0 "$HOCT" render "$T/s.nrrd" --mode volume --tf mri --size 33x17 --renderer gl -o "$T/v.png"
  png_size "$T/v.png" 33 17
  expect 0 "$HOCT" render "$T/s.hoct" --iso 1000 --size 16x16 --orbit 3 --renderer gl -o "$T/o.png"
  for f in 000 001 002; do png_size "$T/o_$f.png" 16 16; done
  expect 0 "$HOCT" render "$T/s.hoct" --iso 1000 --size 20x20 --renderer gl --depth "$T/d.png" -o "$T/dc.png"
  png_size "$T/d.png" 20 20
  # auto picks gl here, silently
  expect 0 "$HOCT" render "$T/s.hoct" --iso 1000 --size 24x20 -o "$T/a.png"
  grep -q "gl renderer" "$W/out" || fail "auto with EGL did not use gl: $(cat "$W/out")"
  [ ! -s "$W/err" ] || fail "auto with EGL printed: $(cat "$W/err")"
fi

[ "$fails" -eq 0 ] || { echo "cli_render_gl: $fails failure(s)" >&2; exit 1; }
echo "cli_render_gl: ok"
