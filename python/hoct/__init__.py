"""hoct: the Hybrid Octree from Python (numpy arrays in and out, over libhoct.so).

    import hoct
    vol = hoct.read("scan.nhdr")               # any format hoct reads, or a .hoct (decoded)
    tree = hoct.build(vol, u=4)                # every decoded sample within 4 of the original
    tree.save("scan.hoct")
    back = hoct.load("scan.hoct").decode()     # a Volume: back.array, back.spacing, ...
    part = hoct.open("scan.hoct").decode_box((0, 0, 0), (63, 63, 63))  # only chunks it needs
    mesh = tree.surface(1500)                  # mesh.vertices (N x 3), mesh.faces (M x 3)
    cut = tree.cut(budget=8 << 20, box=(60, 40, 20, 190, 200, 90))
    for b in cut.bricks(): b.array, b.level, b.error, b.positions

Axis order. A volume's array has shape (nz, ny, nx) and is C-contiguous, so that
array[k, j, i] is the sample at index (i, j, k): the library's own layout, x fastest, shared
without a copy (as SimpleITK's GetArrayFromImage and pynrrd's index_order="C" do).
Geometry is given per INDEX axis i, j, k (x, y, z), as in the C API and the files:
spacing[a] and column a of direction belong to index axis a, which is array axis 2 - a.
world = origin + direction @ (index * spacing); Volume.affine is that map as a 4 x 4 matrix
acting on (i, j, k, 1).

Errors. A failing library call raises hoct.Error with the library's one-line message (it
names the file and the reason) and its status (Error.status, Error.status_name). Arguments
the module itself refuses before calling the library raise TypeError or ValueError.

Threads. Every call into the library releases the GIL (cffi does so around each foreign
call), so a decode, build or surface running in one thread lets the others run. Calls that
take `threads` run the library's own threads too (None: the processors, at most 16, as the CLI).
"""
import builtins
import os
import types
from collections import namedtuple

import numpy as np

from ._ffi import ffi, lib, library_path

__all__ = ["Error", "OK", "ERR_ARG", "ERR_IO", "ERR_FORMAT", "ERR_UNSUPPORTED", "ERR_CORRUPT",
           "ERR_NOMEM", "ERR_DATA", "Volume", "Tree", "Mesh", "Cut", "CutNode", "Brick", "read",
           "load", "build", "phantom", "version", "library_path"]

_DTYPES = {
    lib.HOCT_UINT8: np.dtype(np.uint8), lib.HOCT_INT8: np.dtype(np.int8),
    lib.HOCT_UINT16: np.dtype(np.uint16), lib.HOCT_INT16: np.dtype(np.int16),
    lib.HOCT_INT32: np.dtype(np.int32), lib.HOCT_FLOAT32: np.dtype(np.float32),
}
_TYPES = {dt: t for t, dt in _DTYPES.items()}
_SPACES = {lib.HOCT_SPACE_UNKNOWN: "unknown", lib.HOCT_SPACE_LPS: "LPS",
           lib.HOCT_SPACE_RAS: "RAS"}
_SPACE_IDS = {name: s for s, name in _SPACES.items()}
_HOCT_MAGIC = b"HOCT\r\n\x1a\n"

# hoct_status values, for Error.status
OK, ERR_ARG, ERR_IO, ERR_FORMAT, ERR_UNSUPPORTED, ERR_CORRUPT, ERR_NOMEM, ERR_DATA = (
    lib.HOCT_OK, lib.HOCT_ERR_ARG, lib.HOCT_ERR_IO, lib.HOCT_ERR_FORMAT, lib.HOCT_ERR_UNSUPPORTED,
    lib.HOCT_ERR_CORRUPT, lib.HOCT_ERR_NOMEM, lib.HOCT_ERR_DATA)


class Error(Exception):
    """A failed library call: str(e) is the library's message, e.status its hoct_status."""

    def __init__(self, status, message):
        super().__init__(message)
        self.status = int(status)
        self.status_name = ffi.string(lib.hoct_status_name(self.status)).decode()


def _check(status, err):
    if status != lib.HOCT_OK:
        raise Error(status, ffi.string(err.msg).decode("utf-8", "replace"))


def _path(p):
    return os.fsencode(os.fspath(p))


def _threads(n):
    if n is None:
        return min(os.cpu_count() or 1, 16)
    return int(n)


def version():
    """The version of the libhoct.so actually loaded ("0.1.0")."""
    return ffi.string(lib.hoct_version()).decode()


def _dtype_of(dtype):
    dt = np.dtype(dtype).newbyteorder("=")
    if dt not in _TYPES:
        raise TypeError("hoct: sample type %s is not one of uint8, int8, uint16, int16, int32, "
                        "float32" % np.dtype(dtype))
    return dt


# ---- volumes ------------------------------------------------------------------------------

class Volume:
    """A scalar volume: array (nz, ny, nx) and its geometry (see the module's help).

    spacing, origin: float64 arrays of 3, per index axis (x, y, z); direction: 3 x 3 float64,
    column a the unit direction of index axis a; space: "LPS", "RAS" or "unknown".
    """

    def __init__(self, array, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0), direction=None,
                 space="unknown"):
        array = np.asarray(array)
        if array.ndim != 3:
            raise ValueError("hoct: a volume is a 3-D array (nz, ny, nx), not %d-D" % array.ndim)
        if min(array.shape) < 2:
            raise ValueError("hoct: every dimension must be at least 2, not %s" % (array.shape,))
        _dtype_of(array.dtype)
        if space not in _SPACE_IDS:
            raise ValueError("hoct: space must be LPS, RAS or unknown, not %r" % (space,))
        self.array = array
        self.spacing = np.array(spacing, dtype=np.float64).reshape(3)
        self.origin = np.array(origin, dtype=np.float64).reshape(3)
        self.direction = (np.eye(3) if direction is None
                          else np.array(direction, dtype=np.float64).reshape(3, 3))
        self.space = space

    @property
    def dims(self):
        """(nx, ny, nz): samples per index axis, the C API's dims."""
        nz, ny, nx = self.array.shape
        return (nx, ny, nz)

    @property
    def dtype(self):
        return self.array.dtype

    @property
    def affine(self):
        """4 x 4 matrix taking (i, j, k, 1) to (world, 1)."""
        a = np.eye(4)
        a[:3, :3] = self.direction * self.spacing[None, :]
        a[:3, 3] = self.origin
        return a

    def world(self, index):
        """World coordinates of index positions (..., 3) given as (i, j, k)."""
        index = np.asarray(index, dtype=np.float64)
        return self.origin + index @ (self.direction * self.spacing[None, :]).T

    def write_nrrd(self, path, gzip=False):
        """Writes a NRRD file (.nrrd attached, or .nhdr with a .raw beside it), atomically."""
        cv, keep = _c_volume(self)
        err = ffi.new("hoct_error *")
        _check(lib.hoct_volume_write_nrrd(cv, _path(path), 1 if gzip else 0, err), err)
        del keep

    def __repr__(self):
        return "hoct.Volume(dims=%s, dtype=%s, spacing=%s, space=%s)" % (
            self.dims, self.dtype, tuple(self.spacing), self.space)


def _c_volume(vol):
    """A hoct_volume struct that points at the array's samples (no copy where the array is
    already C-contiguous in native byte order); keep the second value alive while it is used."""
    arr = np.ascontiguousarray(vol.array, dtype=_dtype_of(vol.array.dtype))
    cv = ffi.new("hoct_volume *")
    nz, ny, nx = arr.shape
    cv.dims = [nx, ny, nz]
    cv.type = _TYPES[arr.dtype]
    cv.spacing = [float(s) for s in vol.spacing]
    cv.origin = [float(o) for o in vol.origin]
    for r in range(3):
        cv.direction[r] = [float(d) for d in vol.direction[r]]
    cv.space = _SPACE_IDS[vol.space]
    buf = ffi.from_buffer(arr)
    cv.data = ffi.cast("void *", buf)
    return cv, (arr, buf)


def _geometry(cv):
    return dict(spacing=np.array(list(cv.spacing)), origin=np.array(list(cv.origin)),
                direction=np.array([list(cv.direction[r]) for r in range(3)]),
                space=_SPACES.get(cv.space, "unknown"))


def _adopt(cv):
    """A Volume over a hoct_volume the caller owns: the array shares its samples and frees the
    C volume when the array goes (no copy)."""
    dt = _DTYPES[cv.type]
    nx, ny, nz = cv.dims[0], cv.dims[1], cv.dims[2]
    nbytes = nx * ny * nz * dt.itemsize
    owner = ffi.gc(ffi.cast("char *", cv.data), lambda _p, v=cv: lib.hoct_volume_free(v),
                   size=nbytes)
    arr = np.frombuffer(ffi.buffer(owner, nbytes), dtype=dt).reshape(nz, ny, nx)
    return Volume(arr, **_geometry(cv))


def _copy_volume(cv):
    """A Volume holding a copy of a hoct_volume that stays the library's."""
    dt = _DTYPES[cv.type]
    nx, ny, nz = cv.dims[0], cv.dims[1], cv.dims[2]
    nbytes = nx * ny * nz * dt.itemsize
    arr = np.frombuffer(ffi.buffer(ffi.cast("char *", cv.data), nbytes), dtype=dt).copy()
    return Volume(arr.reshape(nz, ny, nx), **_geometry(cv))


def _is_hoct(path):
    if os.fspath(path).endswith(".hoct"):
        return True
    try:
        with builtins.open(path, "rb") as f:
            return f.read(8) == _HOCT_MAGIC
    except OSError:
        return False


def read(path, *, raw=None, nan_as_min=False, series=None):
    """Reads a volume: NRRD, NIfTI-1, MetaImage, VTK legacy (by the file name), a DICOM
    series (a folder, or one of its files), a .hoct (decoded), or a headerless raw file when
    raw is given as a dict with dims (nx, ny, nz), dtype, and optionally spacing, big_endian,
    offset. nan_as_min: float data, read NaN as the smallest finite value instead of refusing
    the file. series: the SeriesInstanceUID to read from a folder of several DICOM series."""
    if raw is None and _is_hoct(path):
        return load(path).decode()
    opts = ffi.new("hoct_read_opts *")
    opts.nan_as_min = 1 if nan_as_min else 0
    uid = None
    if series is not None:
        uid = ffi.new("char[]", str(series).encode())
        opts.dicom_series = uid
    keep = None
    if raw is not None:
        unknown = set(raw) - {"dims", "dtype", "spacing", "big_endian", "offset"}
        if unknown or "dims" not in raw or "dtype" not in raw:
            raise ValueError("hoct: raw needs dims and dtype (and may give spacing, big_endian, "
                             "offset); got %s" % sorted(raw))
        keep = ffi.new("hoct_raw_desc *")
        keep.dims = [int(d) for d in raw["dims"]]
        keep.type = _TYPES[_dtype_of(raw["dtype"])]
        keep.spacing = [float(s) for s in raw.get("spacing", (0.0, 0.0, 0.0))]
        keep.big_endian = 1 if raw.get("big_endian") else 0
        keep.offset = int(raw.get("offset", 0))
        opts.raw = keep
    out = ffi.new("hoct_volume **")
    err = ffi.new("hoct_error *")
    _check(lib.hoct_volume_read(_path(path), opts, out, err), err)
    return _adopt(out[0])


def phantom(kind, dims=(64, 64, 64), dtype=None, *, radius=None, ring=None, seed=1, lo=0.0,
            hi=1000.0, smooth=2):
    """A generated volume, as `hoct phantom` makes it: "shepp-logan" (int16 by default),
    "marschner-lobb" (uint8), "sphere" and "torus" (uint16; value 1000 - 10 * distance in
    index units, so iso 1000 is the analytic surface; radius default a quarter of the smallest
    dimension, ring a quarter of the smallest of nx, ny, the torus tube an eighth), "random"
    (uint16; seeded noise in [lo, hi] blurred `smooth` times). dims are (nx, ny, nz)."""
    d = ffi.new("int64_t[3]", [int(x) for x in dims])
    small = min(d[0], d[1], d[2])
    out = ffi.new("hoct_volume **")
    err = ffi.new("hoct_error *")
    defaults = {"shepp-logan": np.int16, "marschner-lobb": np.uint8, "sphere": np.uint16,
                "torus": np.uint16, "random": np.uint16}
    if kind not in defaults:
        raise ValueError("hoct: unknown phantom %r (%s)" % (kind, ", ".join(defaults)))
    t = _TYPES[_dtype_of(dtype if dtype is not None else defaults[kind])]
    if kind == "shepp-logan":
        st = lib.hoct_phantom_shepp_logan(d, t, out, err)
    elif kind == "marschner-lobb":
        st = lib.hoct_phantom_marschner_lobb(d, t, out, err)
    elif kind == "sphere":
        st = lib.hoct_phantom_sphere(d, t, small / 4 if radius is None else radius, out, err)
    elif kind == "torus":
        st = lib.hoct_phantom_torus(d, t, min(d[0], d[1]) / 4 if ring is None else ring,
                                    small / 8 if radius is None else radius, out, err)
    else:
        st = lib.hoct_phantom_random(d, t, int(seed), float(lo), float(hi), int(smooth), out, err)
    _check(st, err)
    return _adopt(out[0])


# ---- the octree ---------------------------------------------------------------------------

def open(path, *, threads=None):
    """Opens a .hoct file without decoding it: info and save work at once, decode_box decodes
    only the chunks a box touches; decode_all (or hoct.load) makes it a loaded tree. threads:
    for decoding (None: the processors, at most 16)."""
    out = ffi.new("hoct_tree **")
    err = ffi.new("hoct_error *")
    _check(lib.hoct_tree_open(_path(path), out, err), err)
    tree = Tree(ffi.gc(out[0], lib.hoct_tree_free))
    lib.hoct_tree_set_threads(tree._t, _threads(threads))
    return tree


def load(path, *, threads=None):
    """Loads a .hoct file: every sample decoded (on threads; None: the processors, at most
    16), with the node ranges and errors that surfaces and cuts need."""
    tree = open(path, threads=threads)
    tree.decode_all()
    return tree


def _build_opts(u, q, level, threads):
    opts = ffi.new("hoct_build_opts *")
    lib.hoct_build_opts_init(opts)
    opts.u = float(u)
    if q is not None:
        opts.q = float(q)
    opts.level = int(level)
    opts.threads = _threads(threads)
    return opts


def build(source, u=0.0, *, q=None, level=0, progress=None, threads=None, **geometry):
    """Encodes a volume: source is a Volume, a path (read as read() does), or a 3-D array (with
    spacing, origin, direction, space as keywords). Every decoded sample is within u of the
    original (u = 0: lossless). q: the part of u given to corner quantization (None: the
    default, all of u); level: entropy coder effort 1..19 (0: default). progress(step, done)
    is called now and then with done in [0, 1]; returning True cancels (hoct.Error
    "cancelled"); an exception it raises cancels the build and is raised again. threads: for
    coding the corner chunks (None: the processors, at most 16); the file does not depend on
    it."""
    if isinstance(source, Volume):
        vol = source
    elif isinstance(source, (str, bytes, os.PathLike)):
        vol = read(source)
    else:
        vol = Volume(source, **geometry)
    cv, keep = _c_volume(vol)
    opts = _build_opts(u, q, level, threads)
    raised = []
    if progress is not None:
        def call(_ctx, step, done):
            try:
                return 1 if progress(ffi.string(step).decode(), done) else 0
            except BaseException as e:  # stop the library, then raise it here
                raised.append(e)
                return 1
        cb = ffi.callback("hoct_progress_fn", call)
        opts.progress = cb
    out = ffi.new("hoct_tree **")
    err = ffi.new("hoct_error *")
    st = lib.hoct_tree_build(cv, opts, out, err)
    del keep
    if raised:
        raise raised[0]
    _check(st, err)
    return Tree(ffi.gc(out[0], lib.hoct_tree_free))


def build_file(path, out, u=0.0, *, q=None, level=0, threads=None, memory=None):
    """Builds the .hoct file out from the volume file path (as read() reads it), the same bytes
    as build(path, u).save(out). memory: a bound in bytes; then the volume is never held whole
    but read a row of 64^3 chunks at a time, with scratch files beside out (docs/large-
    scans.md); a bound below the need is refused (hoct.Error, naming it). Returns what
    Tree.info() gives for the file."""
    opts = _build_opts(u, q, level, threads)
    opts.memory = int(memory) if memory else 0
    i = ffi.new("hoct_tree_info *")
    err = ffi.new("hoct_error *")
    st = lib.hoct_tree_build_file(_path(path), ffi.NULL, opts, _path(out), i, err)
    _check(st, err)
    return _info(i)


def _info(i):
    """A hoct_tree_info as Tree.info() gives it."""
    sections = {}
    for s in range(8):
        name = lib.hoct_tree_section_name(s)
        if name != ffi.NULL:
            sections[ffi.string(name).decode()] = i.section_bytes[s]
    g = _geometry(i)
    return types.SimpleNamespace(
        dims=tuple(i.dims), dtype=_DTYPES[i.type], depth=i.depth, u=i.u, u_nodal=i.u_nodal,
        u_quant=i.u_quant, value_min=i.value_min, value_max=i.value_max,
        nodes=list(i.nodes)[:i.depth + 1], terminal=list(i.terminal)[:i.depth + 1],
        stored_samples=i.stored_samples, compressed_bytes=i.compressed_bytes,
        sections=sections, **g)


class Tree:
    """A Hybrid Octree (the compressed volume): from hoct.build or hoct.load."""

    def __init__(self, ptr):
        self._t = ptr

    def save(self, path):
        """Saves to a .hoct file, atomically."""
        err = ffi.new("hoct_error *")
        _check(lib.hoct_tree_save(self._t, _path(path), err), err)

    def decode_all(self):
        """Decodes the rest of an opened tree (nothing to do for a built or loaded one)."""
        err = ffi.new("hoct_error *")
        _check(lib.hoct_tree_decode_all(self._t, err), err)

    @property
    def decoded(self):
        """True when the tree holds its decoded volume (built, loaded or decode_all'ed)."""
        return bool(lib.hoct_tree_decoded(self._t))

    def decode_box(self, lo, hi):
        """The samples of the box lo..hi (index units (x, y, z), inclusive, at least 2 per
        axis) as a Volume whose origin is the box's first sample; on an opened tree only the
        chunks the box touches are decoded. Equal to the same box of decode()."""
        out = ffi.new("hoct_volume **")
        err = ffi.new("hoct_error *")
        clo = ffi.new("int64_t[3]", [int(v) for v in lo])
        chi = ffi.new("int64_t[3]", [int(v) for v in hi])
        _check(lib.hoct_tree_decode_box(self._t, clo, chi, out, err), err)
        return _adopt(out[0])

    def decode(self):
        """The decoded volume (every sample within the build u of the original)."""
        out = ffi.new("hoct_volume **")
        err = ffi.new("hoct_error *")
        _check(lib.hoct_tree_decode(self._t, out, err), err)
        return _adopt(out[0])

    @property
    def info(self):
        """What `hoct info` shows: dims, dtype, geometry, depth, u (and its split u_nodal +
        u_quant), value_min/max of the original, compressed_bytes, sections {name: bytes}."""
        i = ffi.new("hoct_tree_info *")
        lib.hoct_tree_get_info(self._t, i)
        return _info(i)


    def surface(self, iso, *, mode="full", merge=True, caps=False, normals=False,
                relocate=False, threads=None):
        """The isosurface at iso (inside: samples >= iso) as a Mesh. mode "full" (every
        crossed cell of the decoded volume) or "adaptive" (the paper's extraction from the
        compressed volume); merge: the lossless merges (octree and global coplanar); caps:
        close the surface on the volume's border; normals: per-vertex normals from the
        gradient; relocate: vertices moved from edge midpoints to interpolated crossings."""
        modes = {"full": lib.HOCT_SURFACE_FULL, "adaptive": lib.HOCT_SURFACE_ADAPTIVE}
        if mode not in modes:
            raise ValueError("hoct: surface mode must be full or adaptive, not %r" % (mode,))
        so = ffi.new("hoct_surface_opts *")
        lib.hoct_surface_opts_init(so)
        so.mode = modes[mode]
        so.merge = 1 if merge else 0
        so.threads = _threads(threads)
        err = ffi.new("hoct_error *")
        sout = ffi.new("hoct_hsurface **")
        _check(lib.hoct_hsurface_build(self._t, float(iso), so, sout, err), err)
        surf = ffi.gc(sout[0], lib.hoct_hsurface_free)
        mo = ffi.new("hoct_mesh_opts *")
        lib.hoct_mesh_opts_init(mo)
        mo.merge = 1 if merge else 0
        mo.caps = 1 if caps else 0
        mo.normals = 1 if normals else 0
        mo.relocate = 1 if relocate else 0
        mo.threads = so.threads
        mo.vol = lib.hoct_tree_volume(self._t)
        mo.iso = float(iso)
        mout = ffi.new("hoct_mesh **")
        st = lib.hoct_mesh_build_hsurface(surf, mo, mout, err)
        ffi.release(surf)
        _check(st, err)
        return Mesh(ffi.gc(mout[0], lib.hoct_mesh_free), float(iso))

    def cut(self, *, budget=0, box=None, world=False, range=None, falloff=None, floor=None,
            u_focus=None, u_context=None, brick=256, border=1, min_cells=0, method="sweep"):
        """Selects the multiresolution cut (hoct/cut.h). box: the focus (x0, y0, z0, x1, y1,
        z1), inclusive, in sample indices or, with world=True, world coordinates; range:
        (lo, hi) focus values; budget: bytes of texels (0: the paper's rule, every node
        within its tolerated error); brick: capacity in texels per side; method "sweep" or
        "exact" (same result, slower)."""
        o = ffi.new("hoct_cut_opts *")
        lib.hoct_cut_opts_init(o)
        if box is not None:
            box = [float(b) for b in box]
            if len(box) != 6:
                raise ValueError("hoct: box is (x0, y0, z0, x1, y1, z1)")
            o.focus.has_box = 1
            o.focus.world = 1 if world else 0
            o.focus.box = box
        if range is not None:
            o.focus.has_range = 1
            o.focus.lo, o.focus.hi = (float(v) for v in range)
        if falloff is not None:
            o.focus.falloff = float(falloff)
        if floor is not None:
            o.focus.floor = float(floor)
        if u_focus is not None:
            o.u_focus = float(u_focus)
        if u_context is not None:
            o.u_context = float(u_context)
        methods = {"sweep": lib.HOCT_CUT_SWEEP, "exact": lib.HOCT_CUT_EXACT}
        if method not in methods:
            raise ValueError("hoct: cut method must be sweep or exact, not %r" % (method,))
        o.method = methods[method]
        o.brick = int(brick)
        o.border = int(border)
        o.min_cells = int(min_cells)
        o.budget = int(budget or 0)
        out = ffi.new("hoct_cut **")
        err = ffi.new("hoct_error *")
        _check(lib.hoct_cut_select(self._t, o, out, err), err)
        return Cut(self, ffi.gc(out[0], lib.hoct_cut_free))


# ---- meshes -------------------------------------------------------------------------------


class Mesh:
    """A closed triangle mesh (closed except on the volume's border unless caps were asked).

    vertices: (N, 3) float64, world coordinates; index_vertices: the same in index units
    (i, j, k); faces: (M, 3) int64 vertex indices, counter-clockwise seen from outside in
    world coordinates (the library's index-space order reversed where the index-to-world
    map mirrors, as the files are written); normals: (N, 3) float32 unit outward world
    normals, or None; space: the world's frame. write(path) writes PLY, OBJ or STL.
    """

    def __init__(self, ptr, iso):
        self._m = m = ptr
        self.iso = iso
        n, nt = m.nverts, m.ntris
        g = _geometry(m)
        self.spacing, self.origin, self.direction, self.space = (
            g["spacing"], g["origin"], g["direction"], g["space"])
        if n:
            xp = np.frombuffer(ffi.buffer(m.verts, n * ffi.sizeof("hoct_xpoint")),
                               dtype=np.int64).reshape(n, 4)
            if m.pos != ffi.NULL:
                idx = np.frombuffer(ffi.buffer(m.pos, n * 24), dtype=np.float64).reshape(n, 3)
            else:
                idx = xp[:, :3] / (2.0 * xp[:, 3:4])
            self.index_vertices = np.array(idx, dtype=np.float64)
        else:
            self.index_vertices = np.zeros((0, 3))
        lin = self.direction * self.spacing[None, :]
        self.vertices = self.origin + self.index_vertices @ lin.T
        if nt:
            f = np.frombuffer(ffi.buffer(m.tris, nt * 12), dtype=np.uint32).reshape(nt, 3)
            f = f.astype(np.int64)
            if np.linalg.det(lin) < 0:
                f = f[:, ::-1].copy()
        else:
            f = np.zeros((0, 3), dtype=np.int64)
        self.faces = f
        self.normals = (np.frombuffer(ffi.buffer(m.normals, n * 12), dtype=np.float32)
                        .reshape(n, 3).copy() if n and m.normals != ffi.NULL else None)

    @property
    def stats(self):
        """The library's own check (hoct_mesh_check): boundary_edges, nonmanifold_edges,
        orientation_ok, euler, components, volume and area (index units), world_volume,
        world_area, ..."""
        st = ffi.new("hoct_mesh_stats *")
        err = ffi.new("hoct_error *")
        _check(lib.hoct_mesh_check(self._m, st, err), err)
        names = [f[0] for f in ffi.typeof("hoct_mesh_stats").fields]
        return types.SimpleNamespace(**{k: getattr(st, k) for k in names})

    def write(self, path, *, format=None, polygons=False, normals=True):
        """Writes the mesh in world coordinates, atomically: format "ply", "obj", "stl" or
        None (from the name); polygons: the merged polygons as faces (PLY, OBJ)."""
        formats = {None: lib.HOCT_MESH_AUTO, "ply": lib.HOCT_MESH_PLY, "obj": lib.HOCT_MESH_OBJ,
                   "stl": lib.HOCT_MESH_STL}
        if format not in formats:
            raise ValueError("hoct: mesh format must be ply, obj or stl, not %r" % (format,))
        wo = ffi.new("hoct_mesh_write_opts *")
        wo.format = formats[format]
        wo.polygons = 1 if polygons else 0
        wo.no_normals = 0 if normals else 1
        err = ffi.new("hoct_error *")
        _check(lib.hoct_mesh_write(self._m, _path(path), wo, err), err)

    def __repr__(self):
        return "hoct.Mesh(iso=%g, vertices=%d, faces=%d)" % (self.iso, len(self.vertices),
                                                             len(self.faces))


# ---- cuts and bricks ----------------------------------------------------------------------

CutNode = namedtuple("CutNode", "level ijk p box stride texels bytes imp error tolerated")
CutNode.__doc__ = """One node of a cut: level, ijk (node coordinates at that level), p (levels
below it that its brick samples), box (x0, y0, z0, x1, y1, z1: its samples, clipped, inclusive),
stride (samples between texels), texels (tx, ty, tz, borders included), bytes, imp (Imp(n, f)),
error (E(n, p), bound against the original samples), tolerated (e*(n))."""


class Cut:
    """A cut of the octree (hoct/cut.h): nodes (CutNode, octree order) and the totals and
    resolved settings (bytes, texels, max_error, max_weighted, over_tolerance, u_build,
    u_focus, u_context, brick, border, depth, min_cells, budget, method, note)."""

    def __init__(self, tree, ptr):
        self._tree = tree
        self._c = c = ptr
        self.nodes = [CutNode(n.level, (n.i, n.j, n.k), n.p, tuple(n.box), n.stride,
                              tuple(n.texels), n.bytes, n.imp, n.error, n.tolerated)
                      for n in (c.nodes[x] for x in range(c.count))]
        for name in ("count", "bytes", "texels", "max_error", "max_weighted", "over_tolerance",
                     "u_build", "u_focus", "u_context", "brick", "border", "depth", "min_cells",
                     "budget"):
            setattr(self, name, getattr(c, name))
        self.method = "exact" if c.method == lib.HOCT_CUT_EXACT else "sweep"
        self.note = ffi.string(c.note).decode()

    def __len__(self):
        return self.count

    def bricks(self):
        """Builds every brick of the cut (same order as nodes) as a list of Brick."""
        out = ffi.new("hoct_bricks **")
        err = ffi.new("hoct_error *")
        _check(lib.hoct_cut_build_bricks(self._tree._t, self._c, out, err), err)
        b = ffi.gc(out[0], lib.hoct_bricks_free)
        dims = ffi.new("int64_t[3]")
        cv = lib.hoct_tree_volume(self._tree._t)
        dims[0:3] = [cv.dims[0], cv.dims[1], cv.dims[2]]
        bricks = []
        for c in range(b.count):
            node = self._c.nodes + c
            pos = tuple(np.array([lib.hoct_cut_texel_position(node, self.border, dims, a, t)
                                  for t in range(node.texels[a])], dtype=np.int64)
                        for a in range(3))
            v = _copy_volume(b.brick[c])
            bricks.append(Brick(v, self.nodes[c], float(b.seam[c]), pos))
        ffi.release(b)
        return bricks


class Brick(Volume):
    """A cut node's texels as a Volume (array (tz, ty, tx), native type; origin: the world
    position of texel (0, 0, 0); spacing: stride * the volume's), with the node's level, ijk,
    p, box, stride, imp, error, tolerated, and seam (the largest change a coarser neighbour
    made to a face texel). positions: (px, py, pz), the sample index (clamped to the node box
    inside, to the volume outside) of each texel along x, y and z: texel [c, b, a] stands for
    the sample (px[a], py[b], pz[c])."""

    def __init__(self, vol, node, seam, positions):
        super().__init__(vol.array, vol.spacing, vol.origin, vol.direction, vol.space)
        self.node = node
        self.level, self.ijk, self.p, self.box = node.level, node.ijk, node.p, node.box
        self.stride, self.imp, self.error = node.stride, node.imp, node.error
        self.tolerated = node.tolerated
        self.seam = seam
        self.positions = positions
