#!/usr/bin/env python3
"""Writes reference volumes with independent tools, for tests/test_io_cross.c.

usage: make_refs.py OUTDIR

Tools: teem-unu for NRRD, nibabel for NIfTI-1, VTK (vtkStructuredPointsWriter,
vtkMetaImageWriter) for VTK legacy and MetaImage. Each file is then read back by the same
tool, and its samples dumped as plain little-endian float64 (x fastest) next to it.

OUTDIR/manifest.txt gets one line per file, fields separated by tabs:
  file  nx ny nz  type  sx sy sz  ox oy oz  d00 d01 d02 d10 d11 d12 d20 d21 d22  space  dump
(d = the direction matrix, row by row; column a is the unit direction of index axis a), and
  skip  tool  reason
for a tool that is missing. Run it with an interpreter that has numpy, nibabel and vtk
(Debian: /usr/bin/python3 with python3-numpy, python3-nibabel, python3-vtk9).
"""
import gzip
import math
import os
import shutil
import subprocess
import sys

OUT = sys.argv[1]
DIMS = (5, 4, 3)  # distinct sizes, so that a swapped axis shows
TYPES = ["uint8", "int8", "uint16", "int16", "int32", "float32"]
manifest = []

try:
    import numpy as np
except ImportError:
    with open(os.path.join(OUT, "manifest.txt"), "w") as f:
        f.write("skip\tnumpy\tnumpy is not installed for %s\n" % sys.executable)
    sys.exit(0)


def samples(t, seed):
    """Values across the type's range, with both extremes, in (x, y, z) index order."""
    rng = np.random.default_rng(seed)
    n = DIMS[0] * DIMS[1] * DIMS[2]
    if t == "float32":
        v = rng.normal(0, 1000, n).astype(np.float32)
        v[0], v[1], v[2] = -3.4e38, 3.4e38, 1.0e-30
    else:
        info = np.iinfo(t)
        v = rng.integers(info.min, info.max, n, endpoint=True, dtype=np.int64).astype(t)
        v[0], v[1] = info.min, info.max
    return v.reshape(DIMS, order="F")  # a[i, j, k], i fastest on disk


def axes_geometry(axes):
    """axes[a] = world step along index axis a -> spacing, direction rows."""
    axes = np.asarray(axes, dtype=np.float64)
    sp = [math.sqrt(sum(x * x for x in axes[a])) for a in range(3)]
    d = [[axes[c][r] / sp[c] for c in range(3)] for r in range(3)]
    return sp, d


def record(path, dims, t, sp, origin, d, space, values):
    dump = path + ".f64"
    np.asarray(values, dtype="<f8").ravel(order="F").tofile(dump)
    f = [os.path.basename(path)] + [str(int(x)) for x in dims] + [t]
    f += [repr(float(x)) for x in sp] + [repr(float(x)) for x in origin]
    f += [repr(float(d[r][c])) for r in range(3) for c in range(3)]
    f += [space, os.path.basename(dump)]
    manifest.append("\t".join(f))


def skip(tool, reason):
    manifest.append("skip\t%s\t%s" % (tool, reason))


OBLIQUE = [[0.8, 0.6, 0.0], [-0.6 * 1.5, 0.8 * 1.5, 0.0], [0.0, 0.3, 2.5]]  # axes[a], not orthogonal in z
ORIGIN = [-12.25, 7.5, 101.125]


# ---- NRRD with teem-unu -------------------------------------------------------------------
def nrrd_refs():
    unu = shutil.which("teem-unu") or shutil.which("unu")
    if not unu:
        return skip("teem-unu", "teem-unu is not installed (apt-get install teem-apps)")
    nrrd_t = {"uint8": "uchar", "int8": "signed char", "uint16": "ushort", "int16": "short",
              "int32": "int", "float32": "float"}
    sp, d = axes_geometry(OBLIQUE)
    dirs = " ".join("(%r,%r,%r)" % tuple(a) for a in OBLIQUE)
    orig = "(%r,%r,%r)" % tuple(ORIGIN)
    for ti, t in enumerate(TYPES):
        a = samples(t, 100 + ti)
        src = os.path.join(OUT, "src_%s.raw" % t)
        a.ravel(order="F").astype(a.dtype.newbyteorder("<")).tofile(src)
        base = os.path.join(OUT, "src_%s.nrrd" % t)
        subprocess.run([unu, "make", "-i", src, "-t", nrrd_t[t], "-s"] + [str(x) for x in DIMS]
                       + ["-e", "raw", "-en", "little", "-spc", "LPS", "-orig", orig,
                          "-dirs", dirs, "-o", base], check=True, capture_output=True)
        for enc in ("raw", "gzip"):
            for en in ("little", "big"):
                for ext in ("nrrd", "nhdr"):
                    out = os.path.join(OUT, "unu_%s_%s_%s.%s" % (t, enc, en, ext))
                    subprocess.run([unu, "save", "-f", "nrrd", "-e", enc, "-en", en, "-i", base,
                                    "-o", out], check=True, capture_output=True)
                    # read back by teem: convert to double, save detached raw little-endian
                    dump = os.path.join(OUT, "unu_back_%s_%s_%s_%s.nhdr" % (t, enc, en, ext))
                    conv = subprocess.run([unu, "convert", "-t", "double", "-i", out, "-o", "-"],
                                          check=True, capture_output=True).stdout
                    subprocess.run([unu, "save", "-f", "nrrd", "-e", "raw", "-en", "little",
                                    "-i", "-", "-o", dump], input=conv, check=True, capture_output=True)
                    back = np.fromfile(dump[:-5] + ".raw", dtype="<f8").reshape(DIMS, order="F")
                    record(out, DIMS, t, sp, ORIGIN, d, "LPS", back)
    # no space: plain spacings, unknown space
    a = samples("int16", 7)
    src = os.path.join(OUT, "src_spacings.raw")
    a.ravel(order="F").astype("<i2").tofile(src)
    out = os.path.join(OUT, "unu_spacings.nrrd")
    subprocess.run([unu, "make", "-i", src, "-t", "short", "-s"] + [str(x) for x in DIMS]
                   + ["-sp", "0.5", "0.75", "2.5", "-e", "raw", "-en", "little", "-o", out],
                   check=True, capture_output=True)
    record(out, DIMS, "int16", [0.5, 0.75, 2.5], [0, 0, 0], np.eye(3), "unknown", a)


# ---- NIfTI-1 with nibabel -----------------------------------------------------------------
def nifti_refs():
    try:
        import nibabel as nib
    except ImportError:
        return skip("nibabel", "nibabel is not installed for %s" % sys.executable)

    def write(name, a, sform, qform, endian="<", scale=None):
        hdr = nib.Nifti1Header(endianness=endian)
        img = nib.Nifti1Image(a, None, header=hdr)
        img.set_data_dtype(a.dtype)
        if sform is not None:
            img.set_sform(np.asarray(sform), code=sform[1] if False else 2)
        else:
            img.set_sform(np.eye(4), code=0)
        if qform is not None:
            img.set_qform(np.asarray(qform), code=1)
        else:
            img.set_qform(np.eye(4), code=0)
        img.header["scl_slope"] = np.nan
        img.header["scl_inter"] = np.nan
        path = os.path.join(OUT, name)
        nib.save(img, path)
        if scale is not None:  # patch scl_slope / scl_inter (bytes 112..119) after the fact
            opener = gzip.open if path.endswith(".gz") else open
            with opener(path, "rb") as f:
                raw = bytearray(f.read())
            raw[112:120] = np.array(scale, dtype=endian + "f4").tobytes()
            with opener(path, "wb") as f:
                f.write(bytes(raw))
        return path

    def readback(path, space_unknown_when_no_xform=True):
        img = nib.load(path)
        h = img.header
        data = np.asarray(img.get_fdata(dtype=np.float64))
        sc, qc = int(h["sform_code"]), int(h["qform_code"])
        if sc > 0:
            aff, space = h.get_sform(), "RAS"
        elif qc > 0:
            aff, space = h.get_qform(), "RAS"
        else:
            z = h.get_zooms()[:3]
            aff, space = np.diag([z[0], z[1], z[2], 1.0]), "unknown"
        axes = [[aff[r][a] for r in range(3)] for a in range(3)]
        sp, d = axes_geometry(axes)
        return data, sp, [aff[0][3], aff[1][3], aff[2][3]], d, space

    def expected_type(t, a, slope, inter):
        if t == "float32":
            return "float32"
        s = a.astype(np.float64) * np.float64(np.float32(slope)) + np.float64(np.float32(inter))
        info = np.iinfo(t)
        if np.all(s == np.floor(s)) and s.min() >= info.min and s.max() <= info.max:
            return t
        return "float32"

    aff_s = np.eye(4)
    aff_s[:3, :3] = np.asarray(OBLIQUE).T
    aff_s[:3, 3] = ORIGIN
    rot = np.array([[0.36, 0.48, -0.8], [-0.8, 0.6, 0.0], [0.48, 0.64, 0.6]])  # orthonormal
    aff_q = np.eye(4)
    aff_q[:3, :3] = rot @ np.diag([0.9, 1.1, 3.0])
    aff_q[:3, 3] = [4.0, -5.5, 6.25]
    for ti, t in enumerate(TYPES):
        a = samples(t, 200 + ti)
        if t == "float32":
            a = np.clip(a, -1e30, 1e30)
        for ext in ("nii", "nii.gz"):
            cases = [("sform", aff_s, aff_q, "<"), ("qform", None, aff_q, "<"),
                     ("pixdim", None, None, "<"), ("sform_big", aff_s, None, ">")]
            for case, sf, qf, en in cases:
                p = write("nib_%s_%s.%s" % (t, case, ext), a, sf, qf, en)
                data, sp, org, d, space = readback(p)
                record(p, DIMS, t, sp, org, d, space, data)
        # scaling: integers that fit, and scaled values that need float32
        for name, slope, inter in (("scale_int", 2.0, -3.0), ("scale_frac", 0.25, 1.5)):
            b = a
            if t != "float32" and name == "scale_int":
                info = np.iinfo(t)  # keep 2 v - 3 inside the type
                b = np.clip(a.astype(np.int64), (info.min + 3) // 2 + 1, (info.max + 3) // 2 - 1).astype(t)
            if t == "float32":
                b = np.clip(a, -1e20, 1e20)
            for ext in ("nii", "nii.gz"):
                p = write("nib_%s_%s.%s" % (t, name, ext), b, aff_s, None, "<", (slope, inter))
                data, sp, org, d, space = readback(p)
                record(p, DIMS, expected_type(t, b, slope, inter), sp, org, d, space, data)


# ---- VTK legacy and MetaImage with VTK ----------------------------------------------------
def vtk_refs():
    try:
        import vtk
        from vtk.util import numpy_support as ns
    except ImportError:
        return skip("vtk", "python vtk is not installed for %s" % sys.executable)
    vt = {"uint8": vtk.VTK_UNSIGNED_CHAR, "int8": vtk.VTK_SIGNED_CHAR,
          "uint16": vtk.VTK_UNSIGNED_SHORT, "int16": vtk.VTK_SHORT, "int32": vtk.VTK_INT,
          "float32": vtk.VTK_FLOAT}
    spacing, origin = (0.7, 1.25, 3.0), (-3.5, 20.0, 0.125)

    def image(t, seed):
        a = samples(t, seed)
        if t == "float32":
            a = np.clip(a, -1e30, 1e30)
        im = vtk.vtkImageData()
        im.SetDimensions(*DIMS)
        im.SetSpacing(*spacing)
        im.SetOrigin(*origin)
        arr = ns.numpy_to_vtk(a.ravel(order="F").copy(), deep=1, array_type=vt[t])
        arr.SetName("scalars")
        im.GetPointData().SetScalars(arr)
        return im

    def back(reader, path):
        reader.SetFileName(path)
        reader.Update()
        out = reader.GetOutput()
        dims = out.GetDimensions()
        vals = ns.vtk_to_numpy(out.GetPointData().GetScalars()).astype(np.float64)
        return dims, out.GetSpacing(), out.GetOrigin(), vals.reshape(dims, order="F")

    for ti, t in enumerate(TYPES):
        im = image(t, 300 + ti)
        for mode in ("binary", "ascii"):
            p = os.path.join(OUT, "vtk_%s_%s.vtk" % (t, mode))
            w = vtk.vtkStructuredPointsWriter()
            w.SetInputData(im)
            w.SetFileName(p)
            w.SetFileTypeToBinary() if mode == "binary" else w.SetFileTypeToASCII()
            w.Write()
            dims, sp, org, vals = back(vtk.vtkStructuredPointsReader(), p)
            record(p, dims, t, sp, org, np.eye(3), "unknown", vals)
        for ext in ("mha", "mhd"):
            for comp in (0, 1):
                p = os.path.join(OUT, "meta_%s_%s.%s" % (t, "z" if comp else "raw", ext))
                w = vtk.vtkMetaImageWriter()
                w.SetInputData(im)
                w.SetFileName(p)
                w.SetCompression(bool(comp))
                w.Write()
                dims, sp, org, vals = back(vtk.vtkMetaImageReader(), p)
                record(p, dims, t, sp, org, np.eye(3), "LPS", vals)
        # big-endian MetaImage: VTK writes little-endian only, so swap a copy by hand and let
        # VTK's reader confirm that it reads the same samples
        src = os.path.join(OUT, "meta_%s_raw.mhd" % t)
        with open(src) as f:
            hdr = f.read()
        rawname = [l.split("=")[1].strip() for l in hdr.splitlines() if l.startswith("ElementDataFile")][0]
        data = np.fromfile(os.path.join(OUT, rawname), dtype=np.dtype(t).newbyteorder("<"))
        p = os.path.join(OUT, "meta_%s_msb.mhd" % t)
        with open(p, "w") as f:
            f.write(hdr.replace("BinaryDataByteOrderMSB = False", "BinaryDataByteOrderMSB = True")
                    .replace(rawname, "meta_%s_msb.raw" % t))
        data.astype(np.dtype(t).newbyteorder(">")).tofile(os.path.join(OUT, "meta_%s_msb.raw" % t))
        dims, sp, org, vals = back(vtk.vtkMetaImageReader(), p)
        record(p, dims, t, sp, org, np.eye(3), "LPS", vals)


for fn in (nrrd_refs, nifti_refs, vtk_refs):
    fn()
with open(os.path.join(OUT, "manifest.txt"), "w") as f:
    f.write("\n".join(manifest) + "\n")
