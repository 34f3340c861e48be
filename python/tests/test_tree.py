"""Building and decoding: u = 0 gives back the input exactly (bit for bit for float32), u > 0
keeps every sample within u (computed in numpy), geometry is carried through, .hoct files
round-trip between Python and the hoct program, and failures raise hoct.Error."""
import os
import subprocess

import numpy as np
import pytest

import hoct
from conftest import data_path

TYPES = ["uint8", "int8", "uint16", "int16", "int32", "float32"]


def smooth_field(dtype, shape=(19, 23, 29), seed=7):
    """A smooth random field with noise, spanning most of the type's range (numpy only)."""
    rng = np.random.default_rng(seed)
    k, j, i = np.meshgrid(*(np.linspace(0, 1, n) for n in shape), indexing="ij")
    f = np.sin(5 * i + 2 * j) * np.cos(3 * k - j) + 0.05 * rng.standard_normal(shape)
    lo, hi = ((-1e3, 1e3) if dtype == "float32"
              else (max(np.iinfo(dtype).min, -30000), min(np.iinfo(dtype).max, 30000)))
    f = lo + (f - f.min()) / (f.max() - f.min()) * (hi - lo)
    return (f if dtype == "float32" else np.round(f)).astype(dtype)


@pytest.mark.parametrize("dtype", TYPES)
def test_lossless_is_exact(dtype):
    arr = smooth_field(dtype)
    tree = hoct.build(arr, u=0, spacing=(0.5, 0.25, 2.0), origin=(1, 2, 3), space="LPS")
    back = tree.decode()
    assert back.array.dtype == np.dtype(dtype)
    assert back.array.shape == arr.shape
    assert back.array.tobytes() == arr.tobytes()  # bit-exact, float32 included
    np.testing.assert_array_equal(back.spacing, [0.5, 0.25, 2.0])
    np.testing.assert_array_equal(back.origin, [1, 2, 3])
    assert back.space == "LPS"


@pytest.mark.parametrize("dtype", TYPES)
@pytest.mark.parametrize("u", [1, 4, 37.5])
def test_every_sample_within_u(dtype, u):
    arr = smooth_field(dtype)
    tree = hoct.build(arr, u=u)
    back = tree.decode().array
    err = np.abs(back.astype(np.float64) - arr.astype(np.float64))
    assert err.max() <= u, "max error %g over u = %g" % (err.max(), u)
    info = tree.info
    assert info.u == u and info.dims == (29, 23, 19) and info.dtype == np.dtype(dtype)
    assert info.value_min == arr.min() and info.value_max == arr.max()


def test_lossy_is_smaller_and_q_is_honoured(tmp_path):
    arr = smooth_field("int16")
    sizes = {}
    for u, q in ((0, None), (16, None), (16, 0)):
        t = hoct.build(arr, u=u, q=q)
        p = tmp_path / ("u%s_q%s.hoct" % (u, q))
        t.save(str(p))
        sizes[(u, q)] = os.path.getsize(p)
        i = t.info
        assert i.compressed_bytes == sizes[(u, q)]
        assert i.u_nodal + i.u_quant <= u + 1e-12
        if q == 0:
            assert i.u_quant == 0
    assert sizes[(16, None)] < sizes[(0, None)]


def test_save_load_read_hoct(tmp_path):
    vol = hoct.phantom("shepp-logan", (33, 30, 27))
    vol = hoct.Volume(vol.array, spacing=(0.9, 1.1, 1.7), origin=(-5, 6, -7), space="RAS")
    tree = hoct.build(vol, u=3)
    decoded = tree.decode()
    p = str(tmp_path / "s.hoct")
    tree.save(p)
    again = hoct.load(p).decode()
    assert np.array_equal(again.array, decoded.array)
    np.testing.assert_array_equal(again.affine, vol.affine)
    via_read = hoct.read(p)  # read() decodes a .hoct
    assert np.array_equal(via_read.array, decoded.array)
    plain = str(tmp_path / "no_extension")
    tree.save(plain)
    assert np.array_equal(hoct.read(plain).array, decoded.array)  # found by its signature


def test_interop_with_the_cli(tmp_path, cli):
    vol = hoct.phantom("marschner-lobb", (25, 25, 25))
    src = str(tmp_path / "ml.nrrd")
    vol.write_nrrd(src)
    out = str(tmp_path / "ml.hoct")
    subprocess.run([cli, "build", src, "-u", "2", "-o", out], check=True, capture_output=True)
    back = hoct.load(out).decode().array
    assert np.abs(back.astype(int) - vol.array.astype(int)).max() <= 2
    # and the other way: a .hoct saved from Python decoded by the program
    pyh = str(tmp_path / "py.hoct")
    hoct.build(vol, u=0).save(pyh)
    dec = str(tmp_path / "dec.nhdr")
    subprocess.run([cli, "decode", pyh, "-o", dec], check=True, capture_output=True)
    raw = np.fromfile(str(tmp_path / "dec.raw"), dtype=np.uint8).reshape(25, 25, 25)
    assert np.array_equal(raw, vol.array)


def test_shared_scan_round_trip():
    nhdr = data_path("tooth/tooth.nhdr")
    raw = np.fromfile(os.path.join(os.path.dirname(nhdr), "tooth.raw"),
                      dtype="<u2").reshape(161, 94, 103)
    tree = hoct.build(nhdr, u=0)  # a path is read first
    assert np.array_equal(tree.decode().array, raw)
    lossy = hoct.build(nhdr, u=8).decode().array
    assert np.abs(lossy.astype(np.int64) - raw).max() <= 8


def test_progress_and_cancel():
    arr = smooth_field("uint16", shape=(40, 40, 40))
    seen = []
    hoct.build(arr, u=2, progress=lambda step, done: seen.append((step, done)))
    assert seen and all(0 <= d <= 1 for _, d in seen)
    with pytest.raises(hoct.Error) as e:
        hoct.build(arr, u=2, progress=lambda step, done: True)
    assert "cancel" in str(e.value)

    class Stop(Exception):
        pass

    def boom(step, done):
        raise Stop()
    with pytest.raises(Stop):
        hoct.build(arr, u=2, progress=boom)


def test_errors_carry_the_library_message(tmp_path):
    missing = str(tmp_path / "gone.hoct")
    with pytest.raises(hoct.Error) as e:
        hoct.load(missing)
    assert missing in str(e.value)
    bad = tmp_path / "bad.hoct"
    bad.write_bytes(b"HOCT\r\n\x1a\n" + b"\x01" * 40)
    with pytest.raises(hoct.Error) as e:
        hoct.load(str(bad))
    assert "bad.hoct" in str(e.value) and e.value.status in (hoct.ERR_FORMAT, hoct.ERR_CORRUPT)
    with pytest.raises(hoct.Error) as e:
        hoct.build(smooth_field("uint8"), u=-1)
    assert e.value.status == hoct.ERR_ARG
    tree = hoct.build(smooth_field("uint8"), u=0)
    with pytest.raises(hoct.Error) as e:
        tree.save(str(tmp_path / "no" / "such" / "dir.hoct"))
    assert "dir.hoct" in str(e.value)
    nan = smooth_field("float32")
    nan[3, 4, 5] = np.nan
    with pytest.raises(hoct.Error) as e:
        hoct.build(nan)
    assert e.value.status == hoct.ERR_DATA


def test_open_and_boxes(tmp_path):
    """An opened file decodes nothing until asked; a box equals the same box of a whole decode
    (origin at its first sample); threads change neither the file nor the samples."""
    arr = smooth_field("uint16", shape=(70, 90, 150))
    p1, p2 = tmp_path / "a.hoct", tmp_path / "b.hoct"
    hoct.build(arr, u=3, threads=1, spacing=(0.5, 0.25, 2.0), origin=(1, 2, 3)).save(p1)
    hoct.build(arr, u=3, threads=2, spacing=(0.5, 0.25, 2.0), origin=(1, 2, 3)).save(p2)
    assert p1.read_bytes() == p2.read_bytes()
    full = hoct.load(p1, threads=2).decode()
    tree = hoct.open(p1, threads=2)
    assert not tree.decoded and tree.info.dims == (150, 90, 70)
    for lo, hi in [((60, 60, 30), (70, 75, 40)), ((0, 0, 0), (63, 63, 63)),
                   ((148, 88, 68), (149, 89, 69))]:
        box = tree.decode_box(lo, hi)
        want = full.array[lo[2]:hi[2] + 1, lo[1]:hi[1] + 1, lo[0]:hi[0] + 1]
        assert np.array_equal(box.array, want)
        assert np.allclose(box.origin, full.origin + full.spacing * np.array(lo))
    tree.decode_all()
    assert tree.decoded and np.array_equal(tree.decode().array, full.array)
    with pytest.raises(hoct.Error, match="box"):
        tree.decode_box((0, 0, 0), (150, 10, 10))


def test_build_file_bounded(tmp_path):
    """build_file in bounded memory writes the same bytes as build().save(); a bound below the
    need is refused, naming it."""
    arr = smooth_field("int16", shape=(90, 70, 150))
    src = tmp_path / "v.nrrd"
    hoct.Volume(arr, spacing=(0.5, 0.5, 1.0)).write_nrrd(src)
    whole, bounded = tmp_path / "whole.hoct", tmp_path / "bounded.hoct"
    hoct.build(src, u=2).save(whole)
    info = hoct.build_file(src, bounded, u=2, memory=64 << 20, threads=2)
    assert bounded.read_bytes() == whole.read_bytes()
    assert info.compressed_bytes == bounded.stat().st_size and info.dims == (150, 70, 90)
    with pytest.raises(hoct.Error, match="below"):
        hoct.build_file(src, tmp_path / "x.hoct", u=2, memory=1 << 20)
    assert not (tmp_path / "x.hoct").exists()
