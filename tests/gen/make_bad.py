#!/usr/bin/env python3
"""Writes the small bad input files of tests/bad/ and their README.md table.

usage: make_bad.py [OUTDIR]   (default: the tests/bad folder beside this script)

Only the standard library is used. Every file is tiny and wrong in exactly one way; the
table gives the word that hoct's message must contain (test_io_bad.c reads the table).
The files are committed: this script documents how they were made and regenerates them.
"""
import gzip
import os
import struct
import sys
import zlib

OUT = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "bad")
os.makedirs(OUT, exist_ok=True)
TABLE = []


def GZ(data):
    """gzip with a fixed time stamp, so that the files do not change from run to run"""
    return gzip.compress(data, mtime=0)


def put(name, data, reason, what):
    with open(os.path.join(OUT, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())
    if reason:
        TABLE.append((name, reason, what))


# ---- NRRD -------------------------------------------------------------------------------
def nrrd(fields, data=b"", ver="NRRD0004"):
    return (ver + "\n" + "".join("%s: %s\n" % kv for kv in fields) + "\n").encode() + data


U16 = [("type", "uint16"), ("dimension", "3"), ("sizes", "3 3 3"), ("endian", "little")]
put("nrrd_truncated.nrrd", nrrd(U16 + [("encoding", "raw")], bytes(10)), "truncated",
    "attached raw data: 10 of 54 bytes")
put("nrrd_truncated_gzip.nrrd", nrrd(U16 + [("encoding", "gzip")], GZ(bytes(range(54)))[:30]),
    "truncated", "gzip stream cut after 30 bytes")
put("nrrd_corrupt_gzip.nrrd", nrrd(U16 + [("encoding", "gzip")], b"\x1f\x8b\x08\x00" + bytes(30)),
    "corrupt", "gzip header followed by garbage")
put("nrrd_short.nhdr", nrrd(U16 + [("encoding", "raw"), ("data file", "nrrd_short.raw")]),
    "truncated", "detached data file holds 20 of 54 bytes")
put("nrrd_short.raw", bytes(20), None, None)
put("nrrd_long.nhdr", nrrd(U16 + [("encoding", "raw"), ("data file", "nrrd_long.raw")]),
    "mismatch", "detached data file holds 60 bytes, header needs 54")
put("nrrd_long.raw", bytes(60), None, None)
put("nrrd_nodata.nhdr", nrrd(U16 + [("encoding", "raw"), ("data file", "nrrd_absent.raw")]),
    "open", "the data file does not exist")
put("nrrd_huge.nrrd", nrrd([("type", "uint8"), ("dimension", "3"),
                            ("sizes", "100000 100000 100000"), ("encoding", "raw")], bytes(8)),
    "too many samples", "10^15 samples declared, 8 bytes present")
put("nrrd_overflow.nrrd", nrrd([("type", "uint8"), ("dimension", "3"),
                                ("sizes", "18446744073709551615 4 4"), ("encoding", "raw")],
                               bytes(8)), "too large", "sizes overflow size_t")
put("nrrd_dim1.nrrd", nrrd([("type", "uint8"), ("dimension", "3"), ("sizes", "1 4 4"),
                            ("encoding", "raw")], bytes(16)), "at least 2", "an axis of size 1")
put("nrrd_2d.nrrd", nrrd([("type", "uint8"), ("dimension", "2"), ("sizes", "4 4"),
                          ("encoding", "raw")], bytes(16)), "dimension", "a 2-D image")
put("nrrd_double.nrrd", nrrd([("type", "double"), ("dimension", "3"), ("sizes", "2 2 2"),
                              ("endian", "little"), ("encoding", "raw")], bytes(64)),
    "type", "double samples")
put("nrrd_badtype.nrrd", nrrd([("type", "quaternion"), ("dimension", "3"), ("sizes", "2 2 2"),
                               ("encoding", "raw")], bytes(8)), "type", "a type that does not exist")
put("nrrd_bzip2.nrrd", nrrd([("type", "uint8"), ("dimension", "3"), ("sizes", "2 2 2"),
                             ("encoding", "bzip2")], bytes(8)), "encoding", "bzip2 encoding")
put("nrrd_badenc.nrrd", nrrd([("type", "uint8"), ("dimension", "3"), ("sizes", "2 2 2"),
                              ("encoding", "morse")], bytes(8)), "encoding",
    "an encoding that does not exist")
F32 = [("type", "float"), ("dimension", "3"), ("sizes", "2 2 2"), ("endian", "little"),
       ("encoding", "raw")]
put("nrrd_nan.nrrd", nrrd(F32, struct.pack("<8f", 0, 1, 2, float("nan"), 4, float("nan"), 6, 7)),
    "NaN", "two NaN samples, the first at (1, 1, 0)")
put("nrrd_inf.nrrd", nrrd(F32, struct.pack("<8f", 0, 1, 2, 3, 4, 5, float("inf"), 7)), "Inf",
    "an Inf sample at (0, 1, 1)")
put("nrrd_magic.nrrd", "P2\n2 2\n255\n0 1 2 3\n", "magic", "a PGM image under a .nrrd name")
put("nrrd_nodirs.nrrd", nrrd([("type", "uint8"), ("dimension", "3"), ("space", "RAS"),
                              ("sizes", "2 2 2"), ("space directions", "(1,0,0) (0,1,0) none"),
                              ("encoding", "raw")], bytes(8)), "space direction",
    "a spatial axis without a direction")
put("nrrd_degenerate.nrrd", nrrd([("type", "uint8"), ("dimension", "3"), ("space", "RAS"),
                                  ("sizes", "2 2 2"),
                                  ("space directions", "(1,0,0) (2,0,0) (0,0,1)"),
                                  ("encoding", "raw")], bytes(8)), "degenerate",
    "two parallel axes")

# Teem formats its error messages into a 1025-byte stack buffer and quotes the line: from
# 955 bytes it overflows (glibc: "buffer overflow detected"). hoct refuses such lines first.
put("nrrd_longline.nrrd", "NRRD0004\n" + "A" * 1000 + "\n\n", "longer than",
    "a header line of 1000 bytes (no field)")
put("nrrd_longtype.nrrd", nrrd([("type", "A" * 1000)]), "longer than",
    "a type of 1000 bytes")
put("nrrd_longkey.nrrd", nrrd([("A" * 1000, "x")]), "longer than",
    "a key of 1000 bytes that is not a field")
put("nrrd_crline.nrrd", "NRRD0004\n# comment\rtype: " + "A" * 1000 + "\n\n", "longer than",
    "a long type line after a comment ended by CR (Teem ends lines at CR too)")
put("nrrd_nul.nrrd", b"NRRD0004\ntype: uint8\0 junk\ndimension: 3\nsizes: 2 2 2\n"
    b"encoding: raw\n\n" + bytes(8), "NUL byte", "a NUL byte inside the header")
# Teem's kinds and centers parsers leak their copy of the line when no dimension came before
put("nrrd_kindsfirst.nrrd", nrrd([("kinds", "domain domain domain"), ("type", "uint8")]),
    "before 'dimension'", "kinds before dimension")
put("nrrd_centersfirst.nrrd", nrrd([("type", "uint8"), ("centers", "cell cell cell"),
                                    ("dimension", "3")]), "before 'dimension'",
    "centers before dimension")
put("nrrd_sizesfirst.nrrd", nrrd([("type", "uint8"), ("sizes", "2 2 2"), ("dimension", "3"),
                                  ("encoding", "raw")], bytes(8)), "before 'dimension'",
    "sizes before dimension")
put("nrrd_originfirst.nrrd", nrrd([("type", "uint8"), ("dimension", "3"), ("sizes", "2 2 2"),
                                   ("space origin", "(0,0,0)"), ("space", "RAS"),
                                   ("encoding", "raw")], bytes(8)), "before 'space'",
    "space origin before space")


# ---- NIfTI-1 ----------------------------------------------------------------------------
def nii(dims=(3, 3, 3), datatype=4, bitpix=16, vox_offset=352.0, magic=b"n+1\0", data=None,
        dim0=3, extra_dims=(), endian="<"):
    h = bytearray(348)
    struct.pack_into(endian + "i", h, 0, 348)
    d = [dim0] + list(dims) + list(extra_dims)
    d += [1] * (8 - len(d))
    struct.pack_into(endian + "8h", h, 40, *d)
    struct.pack_into(endian + "hh", h, 70, datatype, bitpix)
    struct.pack_into(endian + "8f", h, 76, 1, 1, 1, 1, 1, 1, 1, 1)
    struct.pack_into(endian + "fff", h, 108, vox_offset, 0, 0)
    h[344:348] = magic
    if data is None:
        n = 1
        for x in dims:
            n *= max(x, 0)
        data = bytes(n * bitpix // 8)
    return bytes(h) + bytes(4) + data


put("nii_truncated.nii", nii(data=bytes(30)), "truncated", "data: 30 of 54 bytes")
put("nii_header.nii", nii()[:200], "truncated", "cut inside the 348-byte header")
put("nii_truncated.nii.gz", GZ(nii(data=bytes(30))), "truncated",
    "gzip: data 30 of 54 bytes")
put("nii_cut.nii.gz", GZ(nii())[:40], "truncated", "gzip stream cut after 40 bytes")
put("nii_long.nii", nii(data=bytes(80)), "mismatch", "data: 80 bytes, header needs 54")
put("nii_huge.nii", nii(dims=(32767, 32767, 32767), data=bytes(16)), "too many samples",
    "32767^3 samples declared")
put("nii_negdim.nii", nii(dims=(-5, 3, 3), data=bytes(16)), "at least 2", "a negative dim")
put("nii_dim1.nii", nii(dims=(1, 3, 3)), "at least 2", "an axis of size 1")
put("nii_4d.nii", nii(dim0=4, extra_dims=(2,), data=bytes(108)), "dimension",
    "a 4-D series of two volumes")
put("nii_float64.nii", nii(datatype=64, bitpix=64), "type", "FLOAT64 samples")
put("nii_badtype.nii", nii(datatype=999), "type", "a datatype that does not exist")
put("nii_bitpix.nii", nii(bitpix=8), "bitpix", "bitpix 8 for INT16")
put("nii_voxoffset.nii", nii(vox_offset=1e9), "vox_offset", "vox_offset of 10^9 bytes")
put("nii_voxoffset_small.nii", nii(vox_offset=100), "vox_offset", "vox_offset inside the header")
put("nii_magic.nii", nii(magic=b"xyz\0"), "magic", "bad magic")
put("nii_sizeof.nii", b"\x01\x02\x03\x04" + nii()[4:], "sizeof_hdr", "sizeof_hdr is garbage")
put("nii_nan.nii", nii(dims=(2, 2, 2), datatype=16, bitpix=32,
                       data=struct.pack("<8f", 0, float("nan"), 2, 3, 4, 5, 6, 7)), "NaN",
    "a NaN at (1, 0, 0)")
put("nii_inf.nii", nii(dims=(2, 2, 2), datatype=16, bitpix=32,
                       data=struct.pack("<8f", 0, 1, 2, 3, 4, 5, 6, float("-inf"))), "Inf",
    "-Inf at (1, 1, 1)")


# ---- MetaImage --------------------------------------------------------------------------
def mha(fields, data=b""):
    return "".join("%s = %s\n" % kv for kv in fields).encode() + data


M16 = [("ObjectType", "Image"), ("NDims", "3"), ("DimSize", "3 3 3"),
       ("ElementType", "MET_SHORT")]
put("mha_truncated.mha", mha(M16 + [("ElementDataFile", "LOCAL")], bytes(20)), "truncated",
    "data: 20 of 54 bytes")
put("mha_long.mha", mha(M16 + [("ElementDataFile", "LOCAL")], bytes(70)), "mismatch",
    "data: 70 bytes, header needs 54")
put("mha_nodata.mhd", mha(M16 + [("ElementDataFile", "mha_absent.raw")]), "open",
    "the data file does not exist")
put("mha_noend.mha", mha(M16), "ElementDataFile", "the header never ends")
put("mha_huge.mha", mha([("NDims", "3"), ("DimSize", "100000 100000 100000"),
                         ("ElementType", "MET_UCHAR"), ("ElementDataFile", "LOCAL")], bytes(8)),
    "too many samples", "10^15 samples declared")
put("mha_overflow.mha", mha([("NDims", "3"), ("DimSize", "99999999999999999999 4 4"),
                             ("ElementType", "MET_UCHAR"), ("ElementDataFile", "LOCAL")],
                            bytes(8)), "DimSize", "a size beyond int64")
put("mha_headersize_big.mha", mha(M16 + [("HeaderSize", "9223372036854775000"),
                                         ("ElementDataFile", "LOCAL")], bytes(54)),
    "HeaderSize", "HeaderSize near 2^63 (added to the header's length, it once overflowed)")
put("mha_headersize_range.mha", mha(M16 + [("HeaderSize", "99999999999999999999999"),
                                           ("ElementDataFile", "LOCAL")], bytes(54)),
    "HeaderSize", "HeaderSize beyond int64")
put("mha_dim1.mha", mha([("NDims", "3"), ("DimSize", "4 1 4"), ("ElementType", "MET_UCHAR"),
                         ("ElementDataFile", "LOCAL")], bytes(16)), "at least 2",
    "an axis of size 1")
put("mha_2d.mha", mha([("NDims", "2"), ("DimSize", "4 4"), ("ElementType", "MET_UCHAR"),
                       ("ElementDataFile", "LOCAL")], bytes(16)), "dimension", "a 2-D image")
put("mha_double.mha", mha([("NDims", "3"), ("DimSize", "2 2 2"), ("ElementType", "MET_DOUBLE"),
                           ("ElementDataFile", "LOCAL")], bytes(64)), "type", "double samples")
put("mha_ascii.mha", mha([("NDims", "3"), ("DimSize", "2 2 2"), ("ElementType", "MET_UCHAR"),
                          ("BinaryData", "False"), ("ElementDataFile", "LOCAL")],
                         b"0 1 2 3 4 5 6 7\n"), "encoding", "ASCII data")
put("mha_zcorrupt.mha", mha(M16 + [("CompressedData", "True"), ("ElementDataFile", "LOCAL")],
                            b"\x78\x9c" + bytes(range(40, 80))), "corrupt",
    "zlib header followed by garbage")
put("mha_ztruncated.mha", mha(M16 + [("CompressedData", "True"), ("ElementDataFile", "LOCAL")],
                              zlib.compress(bytes(54))[:8]), "truncated", "zlib stream cut")
put("mha_noeq.mha", b"NDims 3\nDimSize = 2 2 2\n", "no '='", "a line without '='")
put("mha_badspacing.mha", mha([("NDims", "3"), ("DimSize", "2 2 2"), ("ElementType", "MET_UCHAR"),
                               ("ElementSpacing", "1 0 1"), ("ElementDataFile", "LOCAL")],
                              bytes(8)), "spacing", "a zero spacing")
MF = [("NDims", "3"), ("DimSize", "2 2 2"), ("ElementType", "MET_FLOAT"),
      ("ElementDataFile", "LOCAL")]
put("mha_nan.mha", mha(MF, struct.pack("<8f", 0, 1, 2, 3, float("nan"), 5, 6, 7)), "NaN",
    "a NaN at (0, 0, 1)")
put("mha_inf.mha", mha(MF, struct.pack("<8f", float("inf"), 1, 2, 3, 4, 5, 6, 7)), "Inf",
    "Inf at (0, 0, 0)")


# ---- VTK legacy -------------------------------------------------------------------------
def vtk(mode, dims="3 3 3", n=27, typ="short", data=b"", dataset="STRUCTURED_POINTS",
        first="# vtk DataFile Version 3.0"):
    return ("%s\nbad file\n%s\nDATASET %s\nDIMENSIONS %s\nSPACING 1 1 1\nORIGIN 0 0 0\n"
            "POINT_DATA %d\nSCALARS v %s 1\nLOOKUP_TABLE default\n"
            % (first, mode, dataset, dims, n, typ)).encode() + data


put("vtk_truncated.vtk", vtk("BINARY", data=bytes(20)), "truncated", "binary: 20 of 54 bytes")
put("vtk_ascii_truncated.vtk", vtk("ASCII", data=b"1 2 3 4 5\n"), "truncated",
    "ASCII: 5 of 27 numbers")
put("vtk_ascii_range.vtk", vtk("ASCII", dims="2 2 2", n=8, typ="unsigned_char",
                               data=b"0 1 2 3 4 5 6 300\n"), "not a uint8",
    "ASCII: 300 in unsigned_char")
put("vtk_huge.vtk", vtk("BINARY", dims="100000 100000 100000", n=10**15, data=bytes(8)),
    "too many samples", "10^15 samples declared")
put("vtk_dim1.vtk", vtk("BINARY", dims="3 1 3", n=9, data=bytes(18)), "at least 2",
    "an axis of size 1")
put("vtk_double.vtk", vtk("BINARY", dims="2 2 2", n=8, typ="double", data=bytes(64)), "type",
    "double samples")
put("vtk_badenc.vtk", vtk("HEX", data=bytes(54)), "encoding", "neither ASCII nor BINARY")
put("vtk_npoints.vtk", vtk("BINARY", n=26, data=bytes(54)), "POINT_DATA",
    "POINT_DATA disagrees with DIMENSIONS")
put("vtk_grid.vtk", vtk("BINARY", dataset="STRUCTURED_GRID", data=bytes(54)),
    "STRUCTURED_POINTS", "a structured grid")
put("vtk_magic.vtk", vtk("BINARY", first="# not vtk", data=bytes(54)), "not a VTK",
    "no version line")
put("vtk_nan.vtk", vtk("ASCII", dims="2 2 2", n=8, typ="float", data=b"0 1 2 3 4 5 nan 7\n"),
    "NaN", "a NaN at (0, 1, 1)")
put("vtk_inf.vtk", vtk("BINARY", dims="2 2 2", n=8, typ="float",
                       data=struct.pack(">8f", 0, 1, float("inf"), 3, 4, 5, 6, 7)), "Inf",
    "Inf at (0, 1, 0)")

# ---- raw (read with a description in test_io_bad.c) -------------------------------------
put("raw_short.raw", bytes(100), "truncated", "100 bytes where 4x4x4 uint16 needs 128")

# ---- good seeds for the truncation and byte-flip test (not in the table) ------------------
I16 = struct.pack("<27h", *[i * 1000 - 13000 for i in range(27)])
I16BE = struct.pack(">27h", *[i * 1000 - 13000 for i in range(27)])
put("ok_attached.nrrd", nrrd([("type", "int16"), ("dimension", "3"), ("space", "LPS"),
                              ("sizes", "3 3 3"), ("space directions",
                                                   "(0.8,0.6,0) (-0.6,0.8,0) (0,0,2)"),
                              ("space origin", "(1,2,3)"), ("endian", "little"),
                              ("encoding", "raw")], I16), None, None)
put("ok_gzip.nrrd", nrrd([("type", "int16"), ("dimension", "3"), ("sizes", "3 3 3"),
                          ("spacings", "1 1 2"), ("endian", "big"), ("encoding", "gzip")],
                         GZ(I16BE)), None, None)
hdr = bytearray(nii(data=I16))
struct.pack_into("<hh", hdr, 252, 1, 1)
struct.pack_into("<12f", hdr, 280, 0.8, -0.6, 0, 1, 0.6, 0.8, 0, 2, 0, 0, 2, 3)
put("ok.nii", bytes(hdr), None, None)
put("ok.nii.gz", GZ(bytes(hdr)), None, None)
put("ok.mha", mha(M16 + [("ElementSpacing", "1 1 2"), ("Offset", "1 2 3"),
                         ("TransformMatrix", "0.8 0.6 0 -0.6 0.8 0 0 0 1"),
                         ("ElementDataFile", "LOCAL")], I16), None, None)
put("ok_z.mha", mha(M16 + [("CompressedData", "True"), ("ElementDataFile", "LOCAL")],
                    zlib.compress(I16)), None, None)
put("ok.vtk", vtk("BINARY", data=I16BE), None, None)
put("ok_ascii.vtk", vtk("ASCII", data=(" ".join(str(i * 1000 - 13000) for i in range(27))
                                       + "\n").encode()), None, None)
put("ok_hs.mhd", mha([("ObjectType", "Image"), ("NDims", "3"), ("DimSize", "3 3 3"),
                     ("ElementType", "MET_SHORT"), ("ElementByteOrderMSB", "True"),
                     ("HeaderSize", "16"), ("ElementDataFile", "ok_hs.raw")]), None, None)
put("ok_hs.raw", b"sixteen junk b.\n" + I16BE, None, None)
put("ok_aspect.vtk", ("# vtk DataFile Version 2.0\n\nBINARY\nDATASET STRUCTURED_POINTS\n"
                      "ORIGIN 0 0 0\nASPECT_RATIO 1 1 2\nDIMENSIONS 3 3 3\nPOINT_DATA 27\n"
                      "SCALARS v short\n").encode() + I16BE, None, None)

with open(os.path.join(OUT, "README.md"), "w") as f:
    f.write("# Bad input files\n\n"
            "Tiny files, each wrong in one way, made by `tests/gen/make_bad.py` (which also writes\n"
            "this table). `tests/test_io_bad.c` reads every file in the table and requires a\n"
            "failure, no volume, a one-line message that starts with the file's path and contains\n"
            "the reason word, nothing printed, and (under the sanitizers) no crash.\n"
            "Files that are not in the table: `*_short.raw` and `*_long.raw` are data files of a\n"
            "header that is; `ok*` are good files (int16, 3x3x3, samples -13000, -12000, ...,\n"
            "13000) that the test reads, then truncates at every length and flips byte by byte.\n\n"
            "| file | reason word | what is wrong |\n| --- | --- | --- |\n")
    for name, reason, what in TABLE:
        f.write("| %s | %s | %s |\n" % (name, reason, what))
