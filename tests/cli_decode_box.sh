#!/bin/sh
# hoct decode --box and --threads: a box written alone equals the same box of the whole
# decode, with its origin at the box's first sample; builds on 1 and 2 threads write the same
# file, decodes on 1 and 2 threads the same samples; a box outside the volume or malformed is
# a usage error naming the option; a damaged corner chunk is refused naming the chunk.
# Usage: sh cli_decode_box.sh PATH/TO/hoct   (env: HOCT_PYTHON)
NAME=decode_box
. "$(dirname "$0")/lib_cli.sh"

expect 0 "$HOCT" phantom random -o "$T/r.nhdr" --dims 150,131,97 --type uint16
sed 's/^spacings: .*/spacings: 0.5 0.7 1.25/' "$T/r.nhdr" >"$T/r2.nhdr" && mv "$T/r2.nhdr" "$T/r.nhdr"
expect 0 "$HOCT" build "$T/r.nhdr" -u 4 -o "$T/r1.hoct" --threads 1
expect 0 "$HOCT" build "$T/r.nhdr" -u 4 -o "$T/r2.hoct" --threads 2
cmp -s "$T/r1.hoct" "$T/r2.hoct" || fail "builds on 1 and 2 threads wrote different files"
expect 0 "$HOCT" decode "$T/r1.hoct" -o "$T/all1.nhdr" --threads 1
expect 0 "$HOCT" decode "$T/r1.hoct" -o "$T/all2.nhdr" --threads 2
cmp -s "$T/all1.raw" "$T/all2.raw" || fail "decodes on 1 and 2 threads differ"

# boxes: across chunk faces, one chunk's inside, the last corner, a thin slab
for box in 60,60,60,70,70,70 64,0,0,127,63,63 148,129,95,149,130,96 0,0,40,149,130,41; do
  expect 0 "$HOCT" decode "$T/r1.hoct" --box "$box" -o "$T/box.nhdr" --threads 2
  "$PY" - "$T/all1.nhdr" "$T/box.nhdr" "$box" <<'EOF' 2>"$T/pyerr" || fail "box $box: $(tail -n 3 "$T/pyerr")"
import sys, os
import numpy as np

def read(nhdr):
    h = {}
    for line in open(nhdr):
        if ':' in line and not line.startswith('#'):
            k, v = line.split(':', 1)
            h[k.strip()] = v.strip().lstrip('=').strip()
    sizes = [int(x) for x in h['sizes'].split()]
    raw = os.path.join(os.path.dirname(nhdr), h['data file'])
    a = np.fromfile(raw, dtype='<u2').reshape(sizes[::-1])
    origin = [float(x) for x in h['space origin'].strip('()').split(',')] \
        if 'space origin' in h else [0.0, 0.0, 0.0]
    return a, origin

a, o = read(sys.argv[1])
b, ob = read(sys.argv[2])
x0, y0, z0, x1, y1, z1 = [int(v) for v in sys.argv[3].split(',')]
want = a[z0:z1 + 1, y0:y1 + 1, x0:x1 + 1]
assert b.shape == want.shape, (b.shape, want.shape)
assert np.array_equal(b, want), 'samples differ from the whole decode'
spacing = (0.5, 0.7, 1.25)
for ax, lo in enumerate((x0, y0, z0)):
    assert abs(ob[ax] - (o[ax] + spacing[ax] * lo)) < 1e-9, ('origin', ob, o)
EOF
done

# bad boxes: usage errors (2) that name --box; nothing written
rm -f "$T/bad.nhdr"
for box in 0,0,0,150,10,10 5,5,5,5,9,9 1,2,3 a,b,c,d,e,f -1,0,0,4,4,4 0,,0,0,5,5,5 0,0,0,5,5,5, ,0,0,0,5,5,5 0,0,0,5,5,5,5; do
  expect 2 "$HOCT" decode "$T/r1.hoct" --box "$box" -o "$T/bad.nhdr"
  grep -q -- "--box" "$W/err" || fail "--box $box: the message does not name --box: $(cat "$W/err")"
  [ -e "$T/bad.nhdr" ] && fail "--box $box: an output was written"
done
expect 2 "$HOCT" decode "$T/r1.hoct" --threads 0 -o "$T/bad.nhdr"

# a damaged chunk record, the section's checksum made good again: refused naming the chunk
"$PY" - "$T/r1.hoct" "$T/bad.hoct" <<'EOF' 2>"$T/pyerr" || fail "damaging a chunk: $(tail -n 3 "$T/pyerr")"
import sys, struct, zlib
b = bytearray(open(sys.argv[1], 'rb').read())
# the container: a 32-byte header, then 32-byte entries (tag, flags, offset, size, crc, ...)
count = struct.unpack_from('<I', b, 12)[0]
for i in range(count):
    e = 32 + 32 * i
    tag = bytes(b[e:e + 4])
    if tag == b'CORN':
        off, size = struct.unpack_from('<QQ', b, e + 8)
        b[off + size - 100] ^= 0x10          # inside the last chunk's record
        crc = zlib.crc32(bytes(b[off:off + size])) & 0xffffffff
        struct.pack_into('<I', b, e + 24, crc)
struct.pack_into('<I', b, 24, zlib.crc32(bytes(b[32:32 + 32 * count])) & 0xffffffff)
struct.pack_into('<I', b, 28, zlib.crc32(bytes(b[0:28])) & 0xffffffff)
open(sys.argv[2], 'wb').write(bytes(b))
EOF
expect 1 "$HOCT" decode "$T/bad.hoct" -o "$T/bad.nhdr"
grep -q "corner chunk" "$W/err" || fail "damaged chunk: $(cat "$W/err")"

[ "$fails" = 0 ] || exit 1
echo "cli_decode_box: all checks passed"
