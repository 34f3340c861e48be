#!/usr/bin/env python3
"""fuzz/make_seeds.py HOCT_CLI OUT: writes seed inputs for every fuzz target into OUT/TARGET/,
from the good and hostile files of tests/bad/ and small volumes generated with the CLI
(hoct phantom --dims 5,6,7 ..., hoct build, hoct surface). Nothing from ../shared/data.
The seeds are not checked in: fuzz/run.sh merge minimises them into fuzz/corpus/ (-merge=1)."""
import glob, gzip, json, os, struct, subprocess, sys, tempfile

cli, out = sys.argv[1], sys.argv[2]
here = os.path.dirname(os.path.abspath(__file__))
bad = os.path.join(os.path.dirname(here), "tests", "bad")
tmp = tempfile.mkdtemp(prefix="hoct-seeds-")


def put(target, name, data):
    d = os.path.join(out, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def rd(p):
    with open(p, "rb") as f:
        return f.read()


def run(*args):
    subprocess.run([cli, *args], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


# generated volumes
phantoms = [
    ("sphere", "uint16", "5,6,7", []), ("shepp-logan", "int16", "6,5,7", []),
    ("marschner-lobb", "float32", "7,6,5", []), ("random", "uint8", "5,6,7", []),
    ("torus", "int16", "8,8,5", []), ("random", "float32", "4,4,4", ["--lo", "-5", "--hi", "5"]),
]
vols = []
for i, (kind, typ, dims, extra) in enumerate(phantoms):
    base = os.path.join(tmp, f"p{i}")
    run("phantom", kind, "-o", base + ".nrrd", "--dims", dims, "--type", typ, *extra)
    run("phantom", kind, "-o", base + "z.nrrd", "--dims", dims, "--type", typ, "--gzip", *extra)
    run("phantom", kind, "-o", base + ".nhdr", "--dims", dims, "--type", typ, *extra)
    vols.append((base, typ, dims))
    put("nrrd", f"gen{i}.nrrd", rd(base + ".nrrd"))
    put("nrrd", f"gen{i}z.nrrd", rd(base + "z.nrrd"))
    hdr = rd(base + ".nhdr").replace(os.path.basename(base).encode() + b".raw", b"in.raw")
    put("nhdr", f"gen{i}.nhdr", struct.pack("<H", len(hdr)) + hdr + rd(base + ".raw"))

# tests/bad: every file to the target of its extension
for p in sorted(glob.glob(os.path.join(bad, "*"))):
    n = os.path.basename(p)
    b = rd(p)
    if n.endswith(".nrrd"):
        put("nrrd", n, b)
    elif n.endswith(".nhdr"):
        stem = n[:-5]
        hdr = b
        data = b""
        for line in b.split(b"\n"):
            if line.startswith(b"data file:"):
                df = line.split(b":", 1)[1].strip().decode()
                hdr = b.replace(line, b"data file: in.raw")
                if os.path.exists(os.path.join(bad, df)):
                    data = rd(os.path.join(bad, df))
        put("nhdr", n, struct.pack("<H", len(hdr)) + hdr + data)
    elif n.endswith(".nii.gz"):
        put("nifti_gz", n + ".asis", b"\x01" + b)
        try:
            put("nifti_gz", n + ".plain", b"\x00" + gzip.decompress(b))
        except Exception:
            pass
    elif n.endswith(".nii"):
        put("nifti", n, b)
        put("nifti_gz", n, b"\x00" + b)
    elif n.endswith(".mha") or n.endswith(".mhd"):
        put("mha", n, b)
    elif n.endswith(".vtk"):
        put("vtk", n, b)
    elif n.endswith(".hoct"):
        for m in range(3):
            put("hoct", f"{n}.m{m}", bytes([m]) + b)

# raw: description bytes + samples of the generated volumes
types = {"uint8": 0, "int8": 1, "uint16": 2, "int16": 3, "int32": 4, "float32": 5}
for i, (base, typ, dims) in enumerate(vols):
    d = [int(x) for x in dims.split(",")]
    desc = bytes([d[0] - 2, d[1] - 2, d[2] - 2, types[typ], 0, 0, 0, 0])
    put("raw", f"gen{i}.raw", desc + rd(base + ".raw"))
put("raw", "nan_as_min.raw", bytes([0, 0, 0, 5, 2, 0, 0, 0]) + struct.pack("<8f", *[float("nan")] * 2, *range(6)))
put("raw", "offset_be.raw", bytes([0, 0, 0, 3, 1, 3, 0x15, 0]) + b"xyz" + struct.pack(">8h", *range(-4, 4)))

# .hoct: built at u = 0 and u > 0, with stored surfaces (full and adaptive), in all 3 modes
for i, (base, typ, dims) in enumerate(vols[:5]):
    for u in ("0", "3"):
        h = os.path.join(tmp, f"t{i}_{u}.hoct")
        run("build", base + ".nrrd", "-u", u, "-o", h)
        plain = rd(h)
        isos = {"uint16": "1000", "int16": "500", "float32": "0.5", "uint8": "500"}
        run("surface", h, "--iso", isos.get(typ, "500"), "-o", os.path.join(tmp, "m.ply"))
        run("surface", h, "--iso", isos.get(typ, "500"), "--adaptive", "-o", os.path.join(tmp, "m.ply"))
        with_surf = rd(h)
        for m in range(3):
            put("hoct", f"t{i}_{u}.m{m}", bytes([m]) + plain)
            put("hoct", f"t{i}_{u}s.m{m}", bytes([m]) + with_surf)

# .hoct of several corner chunks (a dimension over 65 samples: the chunk level is below the
# root), so that hoct_tree_decode_box decodes some chunks and not others; byte 0 also asks
# for two boxes (bits 3..4) and, in mode 1, a decode on 2 threads (bit 2)
for i, (kind, typ, dims, u) in enumerate([("sphere", "uint8", "70,5,4", "0"),
                                          ("marschner-lobb", "int16", "67,9,66", "40"),
                                          ("torus", "uint16", "5,130,3", "0")]):
    base = os.path.join(tmp, f"c{i}")
    run("phantom", kind, "-o", base + ".nrrd", "--dims", dims, "--type", typ)
    run("build", base + ".nrrd", "-u", u, "-o", base + ".hoct")
    for m in range(3):
        put("hoct", f"c{i}.m{m}", bytes([m | 0x10 | (4 if m == 1 else 0)]) + rd(base + ".hoct"))

# NIfTI, MetaImage, VTK: the good files of tests/bad are the seeds (above), plus variants
ok = rd(os.path.join(bad, "ok.mha"))
put("mha", "ok_z.mha", ok)  # the reader's own good case; zlib seeds come from mha_z*.mha

# focus JSON
focus = [
    {"box": [0, 0, 0, 4, 5, 6]}, {"box": [1.5, 2, 3, 4, 5, 6.25], "world": True},
    {"range": [100, 2000]}, {"falloff": 3, "floor": 0.25},
    {"u_focus": 0, "u_context": 8, "box": [0, 0, 0, 1, 1, 1], "range": [-1e3, 1e3]},
]
for i, f in enumerate(focus):
    put("focus", f"f{i}.json", json.dumps(f).encode())
for i, s in enumerate([b"{}", b'{"box": [1e308, 0, 0, 1, 1, 1]}', b'{"world": false, "world": true}',
                       b'{"range": [1, 0]}', b'{"box": [0,0,0,1,1,1]} x', b"0,0,0,4,4,4", b"-1,1",
                       b'{"floor": -0.0e-5, "falloff": 1E+2}', b'{"range": ["a", 1]}']):
    put("focus", f"s{i}.json", s)

# round trip: type, dims, u, q, iso, flags, samples
import random
rng = random.Random(1)
for t in range(6):
    for k in range(4):
        head = bytes([t | (8 if k == 3 and t == 5 else 0), rng.randrange(11), rng.randrange(11),
                      rng.randrange(11)]) + struct.pack("<H", [0, 1, 4, 40][k]) + bytes(
                          [255 if k < 2 else rng.randrange(255), rng.randrange(256), k])
        put("roundtrip", f"t{t}_{k}", head + bytes(rng.randrange(256) for _ in range(64 * (k + 1))))
print(out)
