"""Reading volumes: samples and geometry against independent readers and writers (nibabel,
numpy.fromfile / tofile, a NRRD header written here by hand), phantoms against their formula,
and errors that carry the library's message."""
import os

import nibabel as nib
import numpy as np
import pytest

import hoct
from conftest import data_path


def rotation(ax, ay, az):
    cx, sx, cy, sy, cz, sz = (np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az),
                              np.sin(az))
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return rz @ ry @ rx


def test_nifti_samples_and_geometry(tmp_path):
    rng = np.random.default_rng(1)
    data = rng.integers(-1000, 3000, size=(23, 17, 11), dtype=np.int16)  # (nx, ny, nz)
    spacing = np.array([0.7, 1.3, 2.5])
    rot = rotation(0.3, -0.2, 0.9)
    affine = np.eye(4)
    affine[:3, :3] = rot * spacing[None, :]
    affine[:3, 3] = [-12.5, 40.25, 7.0]
    img = nib.Nifti1Image(data, affine)
    img.set_sform(affine, code=1)
    path = str(tmp_path / "r.nii.gz")
    nib.save(img, path)
    v = hoct.read(path)
    ref = nib.load(path)
    assert v.dims == (23, 17, 11)
    assert v.array.shape == (11, 17, 23) and v.array.dtype == np.int16
    # array[k, j, i] is sample (i, j, k): nibabel's [i, j, k] transposed
    assert np.array_equal(v.array, np.asarray(ref.dataobj).transpose(2, 1, 0))
    assert v.space == "RAS"
    np.testing.assert_allclose(v.spacing, spacing, rtol=1e-6)
    np.testing.assert_allclose(v.affine, ref.affine, atol=1e-5)
    np.testing.assert_allclose(v.direction, rot, atol=1e-6)
    # world() is the affine: sample (3, 5, 7) where nibabel puts it
    np.testing.assert_allclose(v.world([3, 5, 7]), (ref.affine @ [3, 5, 7, 1])[:3], atol=1e-5)


def test_nifti_scaling_like_nibabel(tmp_path):
    data = np.arange(4 * 5 * 6, dtype=np.int16).reshape(4, 5, 6) - 50
    img = nib.Nifti1Image(data, np.eye(4))
    img.header.set_slope_inter(0.5, 10.0)
    path = str(tmp_path / "s.nii")
    nib.save(img, path)
    v = hoct.read(path)
    assert v.array.dtype == np.float32  # 0.5 steps are not integers
    np.testing.assert_array_equal(v.array, nib.load(path).get_fdata().transpose(2, 1, 0))


@pytest.mark.parametrize("dtype", ["uint8", "int8", "uint16", "int16", "int32", "float32"])
@pytest.mark.parametrize("big", [False, True])
def test_raw_against_numpy(tmp_path, dtype, big):
    rng = np.random.default_rng(2)
    arr = (rng.standard_normal((6, 7, 9)) * 100).astype(dtype)  # (nz, ny, nx)
    path = str(tmp_path / "v.raw")
    with open(path, "wb") as f:
        f.write(b"\0" * 16)  # a header to skip
        arr.astype(np.dtype(dtype).newbyteorder(">" if big else "<")).tofile(f)
    v = hoct.read(path, raw=dict(dims=(9, 7, 6), dtype=dtype, spacing=(0.5, 1, 3),
                                 big_endian=big, offset=16))
    assert v.array.dtype == np.dtype(dtype)
    assert np.array_equal(v.array, arr)
    np.testing.assert_array_equal(v.spacing, [0.5, 1, 3])


def test_nrrd_header_written_by_hand(tmp_path):
    arr = np.arange(5 * 4 * 3, dtype="<u2").reshape(3, 4, 5)
    arr.tofile(str(tmp_path / "h.raw"))
    (tmp_path / "h.nhdr").write_text(
        "NRRD0004\ntype: uint16\ndimension: 3\nspace: left-posterior-superior\n"
        "sizes: 5 4 3\nspace directions: (0,2,0) (-1.5,0,0) (0,0,0.5)\n"
        "space origin: (10,-20,30.5)\nendian: little\nencoding: raw\ndata file: h.raw\n")
    v = hoct.read(str(tmp_path / "h.nhdr"))
    assert np.array_equal(v.array, arr)
    assert v.space == "LPS"
    np.testing.assert_allclose(v.spacing, [2, 1.5, 0.5])
    np.testing.assert_allclose(v.direction, [[0, -1, 0], [1, 0, 0], [0, 0, 1]])
    np.testing.assert_allclose(v.origin, [10, -20, 30.5])


def test_write_nrrd_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    arr = rng.random((5, 6, 7), dtype=np.float64).astype(np.float32)
    src = hoct.Volume(arr, spacing=(1, 2, 3), origin=(4, 5, 6),
                      direction=rotation(0.1, 0.2, 0.3), space="RAS")
    for name in ("a.nrrd", "b.nhdr"):
        src.write_nrrd(str(tmp_path / name), gzip=name.endswith(".nrrd"))
        back = hoct.read(str(tmp_path / name))
        assert np.array_equal(back.array, arr)
        np.testing.assert_allclose(back.affine, src.affine, atol=1e-12)
        assert back.space == "RAS"
    # the detached form is a raw file numpy reads as it is
    np.testing.assert_array_equal(
        np.fromfile(str(tmp_path / "b.raw"), dtype="<f4").reshape(5, 6, 7), arr)


def test_shared_scan_against_numpy_fromfile():
    nhdr = data_path("tooth/tooth.nhdr")
    v = hoct.read(nhdr)
    raw = np.fromfile(os.path.join(os.path.dirname(nhdr), "tooth.raw"), dtype="<u2")
    assert v.dims == (103, 94, 161)
    assert np.array_equal(v.array, raw.reshape(161, 94, 103))
    np.testing.assert_array_equal(v.spacing, [1, 1, 1])


def test_phantoms_match_their_formula():
    s = hoct.phantom("sphere", (20, 24, 28), dtype="float32", radius=6.0)
    k, j, i = np.meshgrid(np.arange(28), np.arange(24), np.arange(20), indexing="ij")
    d = np.sqrt((i - 9.5) ** 2 + (j - 11.5) ** 2 + (k - 13.5) ** 2) - 6.0
    np.testing.assert_allclose(s.array, 1000 - 10 * d, atol=1e-3)
    assert s.dims == (20, 24, 28)
    r1 = hoct.phantom("random", (9, 9, 9), seed=5)
    r2 = hoct.phantom("random", (9, 9, 9), seed=5)
    assert np.array_equal(r1.array, r2.array) and r1.array.dtype == np.uint16
    assert hoct.phantom("shepp-logan", (16, 16, 16)).array.dtype == np.int16
    assert hoct.phantom("torus", (16, 16, 16)).array.shape == (16, 16, 16)


def test_decoded_array_outlives_everything():
    """The array shares the C volume's samples; it must stay valid (and the C volume be freed
    with it) however the objects around it go."""
    import gc
    a = hoct.phantom("sphere", (33, 33, 33), radius=8.0).array
    gc.collect()
    assert a[16, 16, 16] == 1000 + 10 * 8  # radius 8 around the centre (16, 16, 16)
    assert a.flags["C_CONTIGUOUS"]


def test_read_errors_name_the_file(tmp_path):
    missing = str(tmp_path / "nothere.nrrd")
    with pytest.raises(hoct.Error) as e:
        hoct.read(missing)
    assert missing in str(e.value) and e.value.status_name == "input/output error"
    bad = tmp_path / "bad.nhdr"
    bad.write_text("NRRD0004\ntype: uint16\ndimension: 3\nsizes: 5 4 3\nencoding: raw\n"
                   "endian: little\ndata file: missing.raw\n")
    with pytest.raises(hoct.Error) as e:
        hoct.read(str(bad))
    assert "bad.nhdr" in str(e.value) or "missing.raw" in str(e.value)
    short = tmp_path / "short.raw"
    short.write_bytes(b"\0" * 10)
    with pytest.raises(hoct.Error) as e:
        hoct.read(str(short), raw=dict(dims=(4, 4, 4), dtype="uint8"))
    assert "short.raw" in str(e.value)
    with pytest.raises(hoct.Error) as e:
        hoct.phantom("sphere", (1, 4, 4))
    assert e.value.status == hoct.ERR_ARG


def test_python_side_argument_errors():
    with pytest.raises(TypeError):
        hoct.Volume(np.zeros((3, 3, 3), dtype=np.float64))
    with pytest.raises(ValueError):
        hoct.Volume(np.zeros((3, 3), dtype=np.uint8))
    with pytest.raises(ValueError):
        hoct.phantom("cube")
