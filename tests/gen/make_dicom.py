#!/usr/bin/python3
"""Writes DICOM series for tests/test_io_dicom.c and tests/cli_dicom.sh (pydicom, numpy).

    make_dicom.py DATA_DIR OUT_DIR

Good series, each OUT_DIR/NAME/ with the slices, and OUT_DIR/NAME.expect (the geometry and
value mapping the reader must give, one "key values..." per line) and OUT_DIR/NAME.f64 (the
expected samples, float64, x fastest):
  cthead  64 slices of a 192 x 160 crop of shared cthead, uint16 with BitsStored 12 and junk in
          the bits above it, intercept -1024 (so int16 out), rotated about two axes, pixel
          spacing 0.8\\0.6, slices 1.7 apart, shuffled file names and InstanceNumbers
  stent   64 slices of a 128 x 100 crop of shared stent, int16, slope 0.5 and intercept -100
          (so float32 out), sagittal (normal -x), slices 2.5 apart, written in reverse order
  synth   random uint16 with intercept -1024, axial, beside files to skip (README.txt, a
          DICOMDIR, a hidden file, a subfolder, a non-image DICOM file)
  uint8x2 random uint8 with slope 2 (integers beyond uint8: int16 out), implicit VR
  bigend  random int16, explicit VR big endian
  rle     random int16, RLE Lossless (a compressed transfer syntax GDCM decodes)
  twoser  two series in one folder (series A, series B), read with a chosen series
  mono1   random uint16 MONOCHROME1, BitsStored 12 with junk above it, no rescale: inverted
          to MONOCHROME2, 4095 - v
  mono1s  random int16 MONOCHROME1, BitsStored 12, slope 1 and intercept 0 given: -1 - v
  mono1r  random uint16 MONOCHROME1 with intercept -1024: rescaled values, kept (int16)
Bad series, OUT_DIR/bad_NAME/: tilt, missing, uneven, twoser (no choice), empty, truncated,
mixed, nondicom, duplicate, codec (MPEG-2, which GDCM cannot decode), rle (RLE over bytes
that are not RLE), multiframe, mono (one MONOCHROME2 slice among MONOCHROME1 ones), palette
(PALETTE COLOR). The cases whose shared scan is absent are left out (the tests
skip them)."""
import os
import random
import sys

import numpy as np
import pydicom
from pydicom.dataset import Dataset, FileDataset, FileMetaDataset
from pydicom.uid import (ExplicitVRLittleEndian, ImplicitVRLittleEndian, ExplicitVRBigEndian,
                         RLELossless)

CT_STORAGE = "1.2.840.10008.5.1.4.1.1.2"
UID_ROOT = "1.2.826.0.1.3680043.8.498."  # pydicom's example root, numbered by hand below


def read_nhdr(path):
    """The shared scans' detached NRRD headers: sizes, type, data file (little-endian raw)."""
    fields = {}
    for line in open(path):
        line = line.strip()
        if not line or line.startswith("#") or ":" not in line:
            continue
        k, v = line.split(":", 1)
        fields[k.strip()] = v.strip()
    sizes = [int(x) for x in fields["sizes"].split()]
    dt = {"ushort": "<u2", "uint16": "<u2", "short": "<i2", "int16": "<i2", "uchar": "u1",
          "uint8": "u1", "unsigned short": "<u2"}[fields["type"]]
    raw = os.path.join(os.path.dirname(path), fields["data file"])
    return np.fromfile(raw, dtype=dt).reshape(sizes[2], sizes[1], sizes[0])  # [z, y, x]


def fmt(v):
    return "%.10g" % v


def slice_ds(path, pixels, pos, orient, spacing, series, inst, syntax=ExplicitVRLittleEndian,
             slope=None, inter=None, bits_stored=None, signed=False, frames=None, rle=False,
             photometric="MONOCHROME2"):
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID = CT_STORAGE
    meta.MediaStorageSOPInstanceUID = series + ".%d" % (1000 + inst)
    meta.TransferSyntaxUID = syntax
    ds = FileDataset(path, {}, file_meta=meta, preamble=b"\0" * 128)
    ds.SOPClassUID = CT_STORAGE
    ds.SOPInstanceUID = meta.MediaStorageSOPInstanceUID
    ds.Modality = "CT"
    ds.SeriesInstanceUID = series
    ds.StudyInstanceUID = UID_ROOT + "1"
    ds.SeriesDescription = "hoct test " + series.split(".")[-1]
    ds.SeriesNumber = int(series.split(".")[-1])
    ds.InstanceNumber = inst
    ds.ImagePositionPatient = [fmt(x) for x in pos]
    ds.ImageOrientationPatient = [fmt(x) for x in orient]
    ds.PixelSpacing = [fmt(x) for x in spacing]
    ds.SliceThickness = "1"  # deliberately not the spacing: the reader must use the positions
    ds.Rows, ds.Columns = pixels.shape[-2], pixels.shape[-1]
    ds.SamplesPerPixel = 1
    ds.PhotometricInterpretation = photometric
    bits = pixels.dtype.itemsize * 8
    ds.BitsAllocated = bits
    ds.BitsStored = bits_stored or bits
    ds.HighBit = ds.BitsStored - 1
    ds.PixelRepresentation = 1 if signed else 0
    if frames:
        ds.NumberOfFrames = frames
    if slope is not None:
        ds.RescaleSlope = fmt(slope)
    if inter is not None:
        ds.RescaleIntercept = fmt(inter)
    big = syntax == ExplicitVRBigEndian
    ds.is_little_endian = not big
    ds.is_implicit_VR = syntax == ImplicitVRLittleEndian
    arr = pixels.astype(pixels.dtype.newbyteorder(">" if big else "<"))
    ds.PixelData = arr.tobytes()
    if rle:
        ds.compress(RLELossless)
    ds.save_as(path, write_like_original=False)


def rotation(ax, ay, az):
    cx, sx, cy, sy, cz, sz = (np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az),
                              np.sin(az))
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def write_series(folder, vol, origin, r, c, dz, spacing, series, rng, names="shuffle",
                 reverse=False, expect=None, values=None, **kw):
    """vol[z, y, x] stored values; slice k at origin + k dz n. Writes the expect files when
    expect (a dict) is given, with the expected output values."""
    os.makedirs(folder, exist_ok=True)
    r, c = np.asarray(r, float), np.asarray(c, float)
    n = np.cross(r, c)
    nz = vol.shape[0]
    order = list(range(nz))
    if reverse:
        order.reverse()
    insts = list(range(1, nz + 1))
    rng.shuffle(insts)
    for w, k in enumerate(order):
        pos = np.asarray(origin, float) + k * dz * n
        name = ("%08x.dcm" % rng.getrandbits(32)) if names == "shuffle" else "IM%04d" % w
        slice_ds(os.path.join(folder, name), vol[k], pos, list(r) + list(c), spacing, series,
                 insts[w], **kw)
    if expect is not None:
        with open(folder.rstrip("/") + ".expect", "w") as f:
            for k, v in expect.items():
                f.write("%s %s\n" % (k, " ".join(str(x) for x in np.ravel(v))))
        # the origin and directions as written (the strings' values), row-major D
        o = [float(fmt(x)) for x in origin]
        rr = np.array([float(fmt(x)) for x in r])
        cc = np.array([float(fmt(x)) for x in c])
        nn = np.cross(rr, cc)
        D = np.column_stack([rr / np.linalg.norm(rr), cc / np.linalg.norm(cc),
                             nn / np.linalg.norm(nn)])
        with open(folder.rstrip("/") + ".expect", "a") as f:
            f.write("dims %d %d %d\n" % (vol.shape[2], vol.shape[1], vol.shape[0]))
            f.write("spacing %s %s %s\n" % (fmt(spacing[1]), fmt(spacing[0]), repr(dz)))
            f.write("origin %s\n" % " ".join(repr(x) for x in o))
            f.write("direction %s\n" % " ".join(repr(float(x)) for x in D.ravel()))
        values.astype("<f8").tofile(folder.rstrip("/") + ".f64")


def main():
    data, out = sys.argv[1], sys.argv[2]
    os.makedirs(out, exist_ok=True)
    rng = random.Random(15)
    nrng = np.random.default_rng(15)
    uid = lambda k: UID_ROOT + str(k)

    hdr = os.path.join(data, "cthead", "cthead.nhdr")
    if os.path.exists(hdr):
        src = read_nhdr(hdr)
        x0, y0, z0, nx, ny, nz = 32, 48, 24, 192, 160, 64
        crop = src[z0:z0 + nz, y0:y0 + ny, x0:x0 + nx].astype(np.uint16)
        stored = crop.copy()
        stored.reshape(-1)[::7] |= 0xB000  # junk above BitsStored 12: not part of the value
        R = rotation(np.radians(20), np.radians(-10), np.radians(30))
        write_series(os.path.join(out, "cthead"), stored, [-80.5, 41.25, 12.0], R[:, 0],
                     R[:, 1], 1.7, [0.8, 0.6], uid(101), rng, inter=-1024, bits_stored=12,
                     expect={"source": "cthead/cthead.nhdr", "crop": [x0, y0, z0, nx, ny, nz],
                             "slope": 1, "inter": -1024, "type": "int16"},
                     values=crop.astype(np.float64) - 1024)

    hdr = os.path.join(data, "stent", "stent.nhdr")
    if os.path.exists(hdr):
        src = read_nhdr(hdr)
        x0, y0, z0, nx, ny, nz = 0, 14, 96, 128, 100, 64
        crop = src[z0:z0 + nz, y0:y0 + ny, x0:x0 + nx].astype(np.int16)
        write_series(os.path.join(out, "stent"), crop, [10, -20.5, 30.25], [0, 1, 0],
                     [0, 0, -1], 2.5, [0.75, 1.25], uid(102), rng, reverse=True, slope=0.5,
                     inter=-100, signed=True,
                     expect={"source": "stent/stent.nhdr", "crop": [x0, y0, z0, nx, ny, nz],
                             "slope": 0.5, "inter": -100, "type": "float32"},
                     values=crop.astype(np.float64) * 0.5 - 100)

    # synthetic good series (no shared data needed)
    small = nrng.integers(0, 4001, size=(10, 14, 20)).astype(np.uint16)
    d = os.path.join(out, "synth")
    write_series(d, small, [0, 0, 0], [1, 0, 0], [0, 1, 0], 1.0, [1, 1], uid(103), rng,
                 inter=-1024, expect={"slope": 1, "inter": -1024, "type": "int16"},
                 values=small.astype(np.float64) - 1024)
    open(os.path.join(d, "README.txt"), "w").write("not DICOM\n")
    open(os.path.join(d, ".hidden"), "w").write("hidden\n")
    os.makedirs(os.path.join(d, "sub"), exist_ok=True)
    for name, sop in (("DICOMDIR", "1.2.840.10008.1.3.10"),
                      ("report.dcm", "1.2.840.10008.5.1.4.1.1.88.11")):
        meta = FileMetaDataset()
        meta.MediaStorageSOPClassUID = sop
        meta.MediaStorageSOPInstanceUID = uid(9000 + len(name))
        meta.TransferSyntaxUID = ExplicitVRLittleEndian
        ds = FileDataset(name, {}, file_meta=meta, preamble=b"\0" * 128)
        ds.SOPClassUID = sop
        ds.SeriesInstanceUID = uid(199)
        ds.is_little_endian, ds.is_implicit_VR = True, False
        ds.save_as(os.path.join(d, name), write_like_original=False)

    u8 = nrng.integers(0, 256, size=(6, 9, 11)).astype(np.uint8)
    write_series(os.path.join(out, "uint8x2"), u8, [5, 6, 7], [0, 1, 0], [1, 0, 0], 0.5,
                 [0.3, 0.4], uid(104), rng, syntax=ImplicitVRLittleEndian, slope=2, inter=0,
                 expect={"slope": 2, "inter": 0, "type": "int16"},
                 values=u8.astype(np.float64) * 2)

    be = nrng.integers(-3000, 3001, size=(5, 7, 9)).astype(np.int16)
    write_series(os.path.join(out, "bigend"), be, [0, 0, 0], [1, 0, 0], [0, 0, -1], 3.0,
                 [1, 2], uid(105), rng, syntax=ExplicitVRBigEndian, signed=True,
                 expect={"slope": 1, "inter": 0, "type": "int16"}, values=be.astype(np.float64))

    rl = nrng.integers(-1000, 3001, size=(6, 16, 13)).astype(np.int16)
    write_series(os.path.join(out, "rle"), rl, [1, 2, 3], [1, 0, 0], [0, 1, 0], 1.25, [0.5, 0.5],
                 uid(108), rng, signed=True, rle=True,
                 expect={"slope": 1, "inter": 0, "type": "int16"}, values=rl.astype(np.float64))

    two = os.path.join(out, "twoser")
    a = nrng.integers(0, 1000, size=(8, 10, 12)).astype(np.uint16)
    b = nrng.integers(0, 1000, size=(5, 10, 12)).astype(np.uint16)
    write_series(two, a, [0, 0, 0], [1, 0, 0], [0, 1, 0], 1.0, [1, 1], uid(106), rng,
                 expect={"series": uid(106), "slope": 1, "inter": 0, "type": "uint16"},
                 values=a.astype(np.float64))
    write_series(two, b, [0, 0, 0], [1, 0, 0], [0, 1, 0], 2.0, [1, 1], uid(107), rng)

    # MONOCHROME1: grey levels inverted over the stored range, rescaled values kept
    m1 = nrng.integers(0, 4096, size=(6, 11, 13)).astype(np.uint16)
    stored = m1.copy()
    stored.reshape(-1)[::5] |= 0x7000  # junk above BitsStored 12
    write_series(os.path.join(out, "mono1"), stored, [0, 0, 0], [1, 0, 0], [0, 1, 0], 1.5,
                 [0.5, 0.5], uid(109), rng, bits_stored=12, photometric="MONOCHROME1",
                 expect={"slope": 1, "inter": 0, "type": "uint16"},
                 values=4095 - m1.astype(np.float64))
    ms = nrng.integers(-2048, 2048, size=(5, 9, 7)).astype(np.int16)
    write_series(os.path.join(out, "mono1s"), ms, [0, 0, 0], [0, 1, 0], [0, 0, -1], 2.0,
                 [1, 1], uid(110), rng, bits_stored=12, signed=True, slope=1, inter=0,
                 photometric="MONOCHROME1", expect={"slope": 1, "inter": 0, "type": "int16"},
                 values=-1 - ms.astype(np.float64))
    mr = nrng.integers(0, 4096, size=(5, 8, 10)).astype(np.uint16)
    write_series(os.path.join(out, "mono1r"), mr, [0, 0, 0], [1, 0, 0], [0, 1, 0], 1.0,
                 [1, 1], uid(111), rng, bits_stored=12, inter=-1024, photometric="MONOCHROME1",
                 expect={"slope": 1, "inter": -1024, "type": "int16"},
                 values=mr.astype(np.float64) - 1024)

    # bad series: 12 x 10 x 8 uint16
    base = nrng.integers(0, 1000, size=(8, 10, 12)).astype(np.uint16)
    ax = dict(r=[1, 0, 0], c=[0, 1, 0])

    def bad(name):
        p = os.path.join(out, "bad_" + name)
        os.makedirs(p, exist_ok=True)
        return p

    def put(folder, k, pos, pixels=None, **kw):
        slice_ds(os.path.join(folder, "s%02d.dcm" % k), base[k] if pixels is None else pixels,
                 pos, [1, 0, 0, 0, 1, 0], [1, 1], uid(200), k + 1, **kw)

    d = bad("tilt")  # each slice 0.25 mm further along x: a 14 degree tilt
    for k in range(8):
        put(d, k, [0.25 * k, 0, k])
    d = bad("missing")
    for k in range(8):
        if k != 4:
            put(d, k, [0, 0, 2.0 * k])
    d = bad("uneven")
    for k in range(8):
        put(d, k, [0, 0, k + (0.5 if k >= 4 else 0)])
    d = bad("twoser")
    write_series(d, base, [0, 0, 0], ax["r"], ax["c"], 1.0, [1, 1], uid(201), rng)
    write_series(d, base[:4], [0, 0, 0], ax["r"], ax["c"], 1.0, [1, 1], uid(202), rng)
    bad("empty")
    d = bad("truncated")
    for k in range(8):
        put(d, k, [0, 0, k])
    p = os.path.join(d, "s05.dcm")
    size = os.path.getsize(p)
    with open(p, "r+b") as f:
        f.truncate(size - 100)  # cut inside the pixel data
    d = bad("mixed")
    for k in range(8):
        put(d, k, [0, 0, k], pixels=base[k, :9] if k == 6 else None)
    d = bad("nondicom")
    for k in range(3):
        open(os.path.join(d, "notes%d.txt" % k), "w").write("x" * 300)
    d = bad("duplicate")
    for k in range(8):
        put(d, k, [0, 0, min(k, 6)])
    # MPEG-2 (GDCM has no codec for it) and RLE over bytes that are not RLE. (A damaged
    # JPEG-LS or JPEG 2000 stream is refused as well, but GDCM 3.0.21 leaks 192 bytes on it.)
    for name, syntax in (("codec", "1.2.840.10008.1.2.4.100"), ("rle", RLELossless)):
        d = bad(name)
        for k in range(8):
            put(d, k, [0, 0, k])
        p = os.path.join(d, "s03.dcm")
        ds = pydicom.dcmread(p)
        ds.file_meta.TransferSyntaxUID = syntax
        ds.PixelData = pydicom.encaps.encapsulate([b"\x01\x00\x00\x00 not a stream " * 8])
        ds["PixelData"].is_undefined_length = True
        ds["PixelData"].VR = "OB"
        ds.save_as(p, write_like_original=False)
    d = bad("mono")
    for k in range(8):
        put(d, k, [0, 0, k], photometric="MONOCHROME2" if k == 5 else "MONOCHROME1")
    d = bad("palette")
    for k in range(8):
        put(d, k, [0, 0, k], photometric="PALETTE COLOR")
    d = bad("multiframe")
    for k in range(4):
        put(d, k, [0, 0, k], pixels=np.stack([base[k], base[k]]), frames=2)


if __name__ == "__main__":
    main()
