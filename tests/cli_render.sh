#!/bin/sh
# hoct render: the PNG reads back at the requested size; bad scenes, transfer functions, sizes
# and budgets are refused by name, with a non-zero exit and no output file left.
# Usage: sh cli_render.sh PATH/TO/hoct
NAME=render
. "$(dirname "$0")/lib_cli.sh"
err_has() { grep -F -q -- "$1" "$W/err" || fail "stderr lacks '$1': $(head -c 300 "$W/err")"; }
no_file() { [ ! -e "$1" ] || fail "$1 was left behind"; }
# png_is FILE W H CHANNELS BITS: a valid PNG (chunk CRCs, inflated size) of that shape
png_is() {
  "$PY" - "$@" <<'EOF' || fail "$1 is not a ${2}x${3} PNG: $(cat "$W/pyerr" 2>/dev/null)"
import struct, sys, zlib
path, w, h, ch, bits = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
b = open(path, 'rb').read()
assert b[:8] == b'\x89PNG\r\n\x1a\n', 'signature'
p, idat, ihdr = 8, b'', None
while p < len(b):
    n, = struct.unpack('>I', b[p:p + 4]); t = b[p + 4:p + 8]; d = b[p + 8:p + 8 + n]
    crc, = struct.unpack('>I', b[p + 8 + n:p + 12 + n])
    assert zlib.crc32(t + d) & 0xffffffff == crc, 'crc of ' + t.decode()
    if t == b'IHDR': ihdr = struct.unpack('>IIBBBBB', d)
    if t == b'IDAT': idat += d
    p += 12 + n
    if t == b'IEND': break
assert ihdr[0] == w and ihdr[1] == h, 'size %dx%d' % ihdr[:2]
assert ihdr[2] == bits, 'bit depth %d' % ihdr[2]
assert ihdr[3] == {1: 0, 4: 6}[ch], 'colour type %d' % ihdr[3]
raw = zlib.decompress(idat)
assert len(raw) == h * (1 + w * ch * bits // 8), 'inflated %d bytes' % len(raw)
EOF
}

expect 0 "$HOCT" phantom sphere -o "$T/s.nrrd" --dims 24,24,24 --type float32 --radius 6
expect 0 "$HOCT" build "$T/s.nrrd" -u 0 -o "$T/s.hoct"

# help
expect 0 "$HOCT" render --help
grep -q '^Usage: hoct render' "$W/out" || fail "render --help: no usage line"
grep -q '^  hoct render' "$W/out" || fail "render --help: no worked example"

# a good render, from the .hoct and from the volume; the PNG reads back at the size asked
expect 0 "$HOCT" render "$T/s.hoct" --iso 1000 --size 40x30 -o "$T/a.png" --threads 1 --renderer cpu
png_is "$T/a.png" 40 30 4 8
expect 0 "$HOCT" render "$T/s.hoct" --iso 1000 --size 40x30 -o "$T/b.png" --threads 2 --renderer cpu
cmp -s "$T/a.png" "$T/b.png" || fail "1 and 2 threads wrote different images"
expect 0 "$HOCT" render "$T/s.nrrd" --mode volume --tf mri --size 33x17 -o "$T/v.png" --json
png_is "$T/v.png" 33 17 4 8
json 'j["width"] == 33 and j["height"] == 17 and j["mode"] == "volume"'
expect 0 "$HOCT" render "$T/s.hoct" --iso 1000 --size 20x20 --depth "$T/d.png" -o "$T/c.png"
png_is "$T/d.png" 20 20 1 16
expect 0 "$HOCT" render "$T/s.hoct" --iso 1000 --size 16x16 --orbit 3 -o "$T/orbit.png"
for i in 000 001 002; do png_is "$T/orbit_$i.png" 16 16 4 8; done
no_file "$T/orbit.png"
cat >"$T/good.json" <<'EOF'
{"camera": {"azimuth": 60, "elevation": -10, "projection": "orthographic"},
 "image": {"width": 24, "height": 12}, "iso": 1000, "transfer_function": "ct-skin",
 "lights": [{"direction": [0, 0, 1]}, {"direction": [1, 1, 0], "intensity": 0.4}]}
EOF
expect 0 "$HOCT" render "$T/s.hoct" --scene "$T/good.json" -o "$T/g.png"
png_is "$T/g.png" 24 12 4 8

# the multiresolution surface (needs a focus) through a budgeted cut
expect 0 "$HOCT" render "$T/s.hoct" --iso 1000 --box 6,6,6,12,12,12 --budget 64KiB --surface multires --size 20x20 -o "$T/m.png"
png_is "$T/m.png" 20 20 4 8
expect 2 "$HOCT" render "$T/s.hoct" --iso 1000 --surface multires -o "$T/x.png"
err_has "needs a focus"
no_file "$T/x.png"

# a failure leaves an existing file as it was
printf 'old' >"$T/keep.png"

# bad scene members, named
bad_scene() { # JSON WANT
  printf '%s\n' "$1" >"$T/bad.json"
  expect 1 "$HOCT" render "$T/s.hoct" --iso 1000 --scene "$T/bad.json" -o "$T/x.png"
  err_has "$2"
  err_has "bad.json"
  no_file "$T/x.png"
}
bad_scene '{"camera": {"fov": 200}}' "camera.fov"
bad_scene '{"camera": {"azimut": 10}}' "camera.azimut: unknown member"
bad_scene '{"image": {"width": 64}}' "image.height: missing"
bad_scene '{"image": {"width": 0, "height": 8}}' "image.width"
bad_scene '{"image": {"width": 100000, "height": 100000}}' "image.width"
bad_scene '{"lights": [{"intensity": 1}]}' "lights[0].direction: missing"
bad_scene '{"mode": 3}' "mode"
bad_scene '{"transfer_function": {"points": []}}' "no points"
bad_scene '{"transfer_function": {"points": [[5, 1, 1, 1, 1], [1, 0, 0, 0, 0]]}}' "out of order"
bad_scene '{"camera": ' "not valid JSON"
expect 1 "$HOCT" render "$T/s.hoct" --iso 1000 --scene "$T/bad.json" -o "$T/keep.png"
[ "$(cat "$T/keep.png")" = old ] || fail "a failed render changed an existing file"

# bad transfer functions
printf '{"points": [[1, 0, 0, 0, 0], [1, 1, 1, 1, 1]]}\n' >"$T/tf.json"
expect 1 "$HOCT" render "$T/s.hoct" --iso 1000 --tf "$T/tf.json" -o "$T/x.png"
err_has "out of order"
err_has "tf.json"
no_file "$T/x.png"
printf '[{"Name": "x", "RGBPoints": []}]\n' >"$T/pv.json"
expect 1 "$HOCT" render "$T/s.hoct" --iso 1000 --tf "$T/pv.json" -o "$T/x.png"
err_has "RGBPoints: no points"
no_file "$T/x.png"
expect 1 "$HOCT" render "$T/s.hoct" --iso 1000 --tf "$T/none.json" -o "$T/x.png"
err_has "none.json"
no_file "$T/x.png"

# sizes: zero and enormous refused before anything is allocated
for s in 0x10 10x0 100000x100000 16384x16384 x10 10; do
  expect 2 "$HOCT" render "$T/s.hoct" --iso 1000 --size "$s" -o "$T/x.png"
  err_has "--size"
  no_file "$T/x.png"
done

# a budget too small: the smallest that works
expect 1 "$HOCT" render "$T/s.hoct" --iso 1000 --budget 100 -o "$T/x.png"
err_has "at least"
no_file "$T/x.png"

# other usage errors
expect 2 "$HOCT" render "$T/s.hoct" -o "$T/x.png"
err_has "needs an isovalue"
expect 2 "$HOCT" render "$T/s.hoct" --iso 1000
err_has "missing -o"
expect 2 "$HOCT" render "$T/s.hoct" --iso 1000 --mode xray -o "$T/x.png"
expect 2 "$HOCT" render "$T/s.hoct" --iso 1000 --view 10,100 -o "$T/x.png"
expect 2 "$HOCT" render "$T/s.hoct" --iso 1000 --renderer vulkan -o "$T/x.png"
expect 1 "$HOCT" render "$T/missing.hoct" --iso 1000 -o "$T/x.png"
no_file "$T/x.png"

[ "$fails" -eq 0 ] || { echo "cli_render: $fails failure(s)" >&2; exit 1; }
echo "cli_render: ok"
