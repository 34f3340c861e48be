#!/usr/bin/python3
"""Checks a cut written by `hoct cut --vtk DIR --bricks BDIR -o CUT.json` with VTK's own XML
readers (python3-vtk9), against the NRRD bricks, the decoded volume and the cut JSON:

  check_cut_vtk.py CUT.json DECODED.nrrd

- the JSON names the .vtm and the NRRD folder (relative to the JSON), and holds the volume's
  dims, type, spacing, origin and direction equal to the decoded volume's NRRD header;
- vtkXMLMultiBlockDataReader reads the .vtm: one vtkImageData block per cut node, in order;
- every brick: its scalars have the volume's type and equal the NRRD brick's sample by sample;
  its extent runs from -border with texels[a] points; its FieldData (node, level, ijk, p,
  stride, box, error, imp, tolerated, seam) equal the JSON's node; its sample_i/j/k equal the
  rule of hoct_cut_texel_position recomputed here from box, stride and border;
- world placement: every texel whose sample position is on the uniform lattice (all but the
  clamped ones) lies, by VTK's own index-to-world transform, where the volume's geometry puts
  that sample (so the brick's corners are where the JSON says), the JSON's node origin and
  spacing agree with VTK's and with the NRRD brick's header, and clamped texels only occur at
  the volume's border or the far side of a clipped node;
- every texel strictly inside its node box (seams change only the faces and borders) equals
  the decoded volume's sample at (sample_i, sample_j, sample_k).
Prints one summary line; exits 1 with the first failure.
"""
import json
import os
import re
import sys

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

NRRD_TYPES = {"uint8": np.uint8, "int8": np.int8, "uchar": np.uint8, "signed char": np.int8,
              "uint16": np.uint16, "ushort": np.uint16, "int16": np.int16, "short": np.int16,
              "int32": np.int32, "int": np.int32, "float32": np.float32, "float": np.float32}
HOCT_TYPES = {"uint8": np.uint8, "int8": np.int8, "uint16": np.uint16, "int16": np.int16,
              "int32": np.int32, "float32": np.float32}


def fail(msg):
    print("FAIL: " + msg, file=sys.stderr)
    sys.exit(1)


def read_nrrd(path):
    """An attached or detached raw little-endian NRRD: (array [z, y, x], header fields)."""
    raw = open(path, "rb").read()
    end = raw.find(b"\n\n")
    if end < 0:
        fail(path + ": no end of header")
    head = {}
    for line in raw[:end].decode().split("\n")[1:]:
        if line.startswith("#") or ":" not in line:
            continue
        k, v = line.split(":", 1)
        head[k.strip()] = v.strip()
    sizes = [int(x) for x in head["sizes"].split()]
    if head.get("encoding") != "raw" or head.get("endian", "little") != "little":
        fail(path + ": not raw little-endian")
    dt = np.dtype(NRRD_TYPES[head["type"]]).newbyteorder("<")
    if "data file" in head:
        body = open(os.path.join(os.path.dirname(path), head["data file"]), "rb").read()
    else:
        body = raw[end + 2:]
    n = sizes[0] * sizes[1] * sizes[2]
    a = np.frombuffer(body, dtype=dt, count=n).reshape(sizes[2], sizes[1], sizes[0])
    return a, head


def nrrd_geometry(head):
    """spacing-scaled direction columns (3x3, column a = axis a's step) and origin"""
    if "space directions" in head:
        cols = [[float(x) for x in c.split(",")]
                for c in re.findall(r"\(([^)]*)\)", head["space directions"])]
        steps = np.array(cols).T
    else:
        sp = [float(x) for x in head.get("spacings", "1 1 1").split()]
        steps = np.diag(sp)
    org = head.get("space origin")
    org = np.array([float(x) for x in org.strip("()").split(",")]) if org else np.zeros(3)
    return steps, org


def texel_pos(box, stride, border, dims, a, ti):
    """hoct_cut_texel_position: the lattice, clamped to the box inside, the volume outside"""
    x0, x1, n = box[a], box[a + 3], dims[a]
    tin = (x1 - x0 + stride - 1) // stride + 1
    t = ti - border
    if t < 0:
        return max(x0 + t * stride, 0)
    if t <= tin - 1:
        return min(x0 + t * stride, x1)
    return min(x1 + (t - (tin - 1)) * stride, n - 1)


def phys(img, i, j, k):
    """VTK's own index-to-world transform (Origin, Spacing, Direction)"""
    out = [0.0, 0.0, 0.0]
    img.TransformIndexToPhysicalPoint(int(i), int(j), int(k), out)
    return np.array(out)


def close(a, b, scale):
    return np.all(np.abs(np.asarray(a, float) - np.asarray(b, float)) <= 1e-9 * scale)


def main():
    jpath, decpath = sys.argv[1], sys.argv[2]
    cut = json.load(open(jpath))
    base = os.path.dirname(os.path.abspath(jpath))
    dec, dhead = read_nrrd(decpath)
    vol = cut["volume"]
    dims = vol["dims"]
    if list(dec.shape[::-1]) != dims:
        fail("JSON dims %s, decoded %s" % (dims, dec.shape[::-1]))
    if np.dtype(HOCT_TYPES[vol["type"]]) != dec.dtype.newbyteorder("="):
        fail("JSON type %s, decoded %s" % (vol["type"], dec.dtype))
    D = np.array(vol["direction"], float)
    sp = np.array(vol["spacing"], float)
    org = np.array(vol["origin"], float)
    steps, dorg = nrrd_geometry(dhead)
    scale = max(1.0, float(np.max(np.abs(org))) + float(np.max(sp)) * max(dims))
    if not close(D * sp, steps, scale) or not close(org, dorg, scale):
        fail("JSON geometry %s %s %s differs from the decoded NRRD's %s %s" %
             (D.tolist(), sp.tolist(), org.tolist(), steps.tolist(), dorg.tolist()))
    world = lambda idx: org + D @ (np.asarray(idx, float) * sp)
    border = cut["border"]
    nodes = cut["cut"]

    reader = vtk.vtkXMLMultiBlockDataReader()
    reader.SetFileName(os.path.join(base, cut["vtk"]))
    reader.Update()
    mb = reader.GetOutput()
    if mb.GetNumberOfBlocks() != len(nodes) or len(nodes) != cut["nodes"]:
        fail("%s: %d blocks, the JSON has %d nodes" % (cut["vtk"], mb.GetNumberOfBlocks(), len(nodes)))
    bdir = os.path.join(base, cut["bricks_dir"])
    clamped = inside = faces = 0
    for q, n in enumerate(nodes):
        img = mb.GetBlock(q)
        if img is None or not img.IsA("vtkImageData"):
            fail("block %d is not an ImageData" % q)
        tex = n["texels"]
        ext = img.GetExtent()
        want = (-border, tex[0] - 1 - border, -border, tex[1] - 1 - border, -border, tex[2] - 1 - border)
        if tuple(ext) != want:
            fail("brick %d: extent %s, want %s" % (q, ext, want))
        arr = img.GetPointData().GetScalars()
        if arr is None or arr.GetName() != "samples":
            fail("brick %d: no 'samples' scalars" % q)
        v = vtk_to_numpy(arr).reshape(tex[2], tex[1], tex[0])
        if v.dtype.newbyteorder("=") != np.dtype(HOCT_TYPES[vol["type"]]):
            fail("brick %d: VTK type %s, the volume's %s" % (q, v.dtype, vol["type"]))
        nb, bhead = read_nrrd(os.path.join(bdir, n["file"]))
        if nb.shape != v.shape or not np.array_equal(nb, v):
            fail("brick %d: the .vti and %s differ (%d texels)" %
                 (q, n["file"], int(np.sum(nb != v)) if nb.shape == v.shape else -1))
        fd = img.GetFieldData()
        fget = lambda name: vtk_to_numpy(fd.GetArray(name)).ravel().tolist()
        for key in ("level", "p", "stride", "error", "imp", "tolerated", "seam"):
            if fd.GetArray(key) is None or fget(key) != [n[key]]:
                fail("brick %d: FieldData %s %s, the JSON's %s" %
                     (q, key, fget(key) if fd.GetArray(key) else None, n[key]))
        if fget("node") != [q] or fget("ijk") != [n["i"], n["j"], n["k"]] or fget("box") != n["box"]:
            fail("brick %d: FieldData node/ijk/box %s %s %s" % (q, fget("node"), fget("ijk"), fget("box")))
        st = n["stride"]
        pos = []
        for a, name in enumerate(("sample_i", "sample_j", "sample_k")):
            got = fget(name)
            exp = [texel_pos(n["box"], st, border, dims, a, t) for t in range(tex[a])]
            if got != exp:
                fail("brick %d: %s %s, want %s" % (q, name, got, exp))
            pos.append(np.array(exp))
        # VTK's placement of the extent's low corner and steps against the JSON and NRRD
        p0 = phys(img, -border, -border, -border)
        step = [phys(img, *(np.eye(3, dtype=int)[a] - border)) - p0
                for a in range(3)]
        b0 = np.array(n["box"][:3]) - border * st
        bsteps, borg = nrrd_geometry(bhead)
        if not close(p0, world(b0), scale) or not close(p0, n["origin"], scale) or not close(p0, borg, scale):
            fail("brick %d: VTK puts texel 0 at %s; volume geometry %s, JSON %s, NRRD %s" %
                 (q, p0.tolist(), world(b0).tolist(), n["origin"], borg.tolist()))
        for a in range(3):
            if not close(step[a], D[:, a] * sp[a] * st, scale) or not close(step[a], bsteps[:, a], scale) \
                    or not close(np.linalg.norm(step[a]), n["spacing"][a], scale):
                fail("brick %d: axis %d step %s, want %s" % (q, a, step[a].tolist(), (D[:, a] * sp[a] * st).tolist()))
        # every texel: on the lattice (placed exactly) or clamped where hoct clamps
        for a in range(3):
            lat = b0[a] + st * np.arange(tex[a])
            off = pos[a] != lat
            for t in np.nonzero(off)[0]:
                if not (pos[a][t] in (0, dims[a] - 1) or pos[a][t] == n["box"][a + 3]):
                    fail("brick %d: axis %d texel %d taken at %d, off the lattice inside the volume" %
                         (q, a, t, pos[a][t]))
            clamped += int(np.sum(off))
        for ti in (0, tex[0] - 1):
            for tj in (0, tex[1] - 1):
                for tk in (0, tex[2] - 1):
                    if pos[0][ti] == b0[0] + st * ti and pos[1][tj] == b0[1] + st * tj and pos[2][tk] == b0[2] + st * tk:
                        got = phys(img, ti - border, tj - border, tk - border)
                        if not close(got, world((pos[0][ti], pos[1][tj], pos[2][tk])), scale):
                            fail("brick %d: corner (%d,%d,%d) at %s, the sample is at %s" %
                                 (q, ti, tj, tk, got.tolist(), world((pos[0][ti], pos[1][tj], pos[2][tk])).tolist()))
        # texels strictly inside the node box: the decoded samples
        bx = n["box"]
        sel = [np.nonzero((pos[a] > bx[a]) & (pos[a] < bx[a + 3]))[0] for a in range(3)]
        if all(len(s) for s in sel):
            sub = v[np.ix_(sel[2], sel[1], sel[0])]
            ref = dec[np.ix_(pos[2][sel[2]], pos[1][sel[1]], pos[0][sel[0]])]
            if not np.array_equal(sub, ref):
                fail("brick %d: %d inner texels differ from the decoded volume" % (q, int(np.sum(sub != ref))))
            inside += sub.size
        faces += v.size - (sub.size if all(len(s) for s in sel) else 0)
    print("%s: %d bricks read by VTK, equal to the NRRD bricks; %d inner texels equal to the "
          "decoded volume, %d face/border texels; %d clamped texel layers" %
          (cut["vtk"], len(nodes), inside, faces, clamped))


if __name__ == "__main__":
    main()
