"""Cuts and bricks against numpy: the cut's nodes cover every leaf cell exactly once, its
totals are the sums of its nodes, it fits the budget, the focus box gets importance 1;
each brick's texels are the decoded volume's samples at the brick's positions (exactly
inside, within the brick's seam on its faces), within E + seam of the original there, and
its trilinear interpolation is within E + seam (+ rounding) of every original sample it
covers; a brick's geometry puts its texels where the volume's samples are."""
import numpy as np
import pytest

import hoct
from conftest import data_path


@pytest.fixture(scope="module")
def head():
    v = hoct.phantom("shepp-logan", (65, 60, 50))
    v = hoct.Volume(v.array, spacing=(0.5, 1.0, 2.0), origin=(1.0, 2.0, 3.0), space="LPS")
    return v, hoct.build(v, u=4)


def coverage(cut, dims):
    """How many cut nodes hold each leaf cell (numpy, from the node boxes)."""
    nx, ny, nz = dims
    cover = np.zeros((nz - 1, ny - 1, nx - 1), dtype=np.int32)
    for n in cut.nodes:
        x0, y0, z0, x1, y1, z1 = n.box
        cover[z0:z1, y0:y1, x0:x1] += 1
    return cover


def interp_weights(inner, lo, hi):
    """Per sample s in lo..hi: the lattice interval of the texel positions `inner` holding it
    and the linear weight of its upper end."""
    s = np.arange(lo, hi + 1)
    i = np.clip(np.searchsorted(inner, s, side="right") - 1, 0, len(inner) - 2)
    w = (s - inner[i]) / (inner[i + 1] - inner[i])
    return i, w


def trilinear(tex, pos, box):
    """The brick's trilinear interpolation at every sample of its node box, in float64."""
    (ix, wx), (iy, wy), (iz, wz) = (interp_weights(pos[a], box[a], box[a + 3])
                                    for a in range(3))
    t = tex.astype(np.float64)
    out = 0.0
    for dz, fz in ((0, 1 - wz), (1, wz)):
        for dy, fy in ((0, 1 - wy), (1, wy)):
            for dx, fx in ((0, 1 - wx), (1, wx)):
                out = out + (t[np.ix_(iz + dz, iy + dy, ix + dx)] *
                             fz[:, None, None] * fy[None, :, None] * fx[None, None, :])
    return out


def check_bricks(cut, bricks, original, decoded, integer=True):
    b0 = cut.border
    assert len(bricks) == cut.count
    for n, b in zip(cut.nodes, bricks):
        px, py, pz = b.positions
        assert b.array.shape == tuple(reversed(n.texels)) == (len(pz), len(py), len(px))
        assert b.array.dtype == decoded.dtype and b.array.nbytes == n.bytes
        tex = b.array.astype(np.float64)
        dec = decoded[np.ix_(pz, py, px)].astype(np.float64)
        org = original[np.ix_(pz, py, px)].astype(np.float64)
        inner = (slice(b0, len(pz) - b0), slice(b0, len(py) - b0), slice(b0, len(px) - b0))
        core = tuple(slice(s.start + 1, s.stop - 1) for s in inner)
        # inside the node's faces: the decoded samples, exactly
        assert np.array_equal(tex[core], dec[core])
        # the node's lattice, faces included: within the seam of the decoded samples, within
        # E + seam of the original ones
        assert np.abs(tex[inner] - dec[inner]).max() <= b.seam
        assert np.abs(tex[inner] - org[inner]).max() <= b.error + b.seam
        # the lattice runs from the node box's low corner by the stride, the last layer
        # clamped to the box
        x0, y0, z0, x1, y1, z1 = b.box
        for p, lo, hi in ((px, x0, x1), (py, y0, y1), (pz, z0, z1)):
            lat = p[b0:len(p) - b0]
            assert lat[0] == lo and lat[-1] == hi
            assert (np.diff(lat)[:-1] == b.stride).all() and 0 < lat[-1] - lat[-2] <= b.stride
        # the interpolation a renderer makes of the brick, against every original sample
        pos = [p[b0:len(p) - b0] for p in (px, py, pz)]
        est = trilinear(tex[inner], pos, b.box)
        o = original[z0:z1 + 1, y0:y1 + 1, x0:x1 + 1].astype(np.float64)
        slack = 0.5 if integer else 1e-3
        assert np.abs(est - o).max() <= b.error + b.seam + slack


def test_cut_under_a_budget_with_a_focus(head):
    vol, tree = head
    budget = 200_000
    box = (10, 10, 10, 30, 30, 30)
    cut = tree.cut(budget=budget, box=box)
    assert (coverage(cut, vol.dims) == 1).all()
    assert cut.bytes == sum(n.bytes for n in cut.nodes) <= budget
    assert cut.count == len(cut.nodes)
    assert cut.max_error == max(n.error for n in cut.nodes)
    assert cut.max_weighted == pytest.approx(max(n.imp * n.error for n in cut.nodes))
    for n in cut.nodes:
        x0, y0, z0, x1, y1, z1 = n.box
        meets = x0 <= box[3] and x1 >= box[0] and y0 <= box[4] and y1 >= box[1] and \
            z0 <= box[5] and z1 >= box[2]
        assert (n.imp == 1.0) == meets
    # the focus is finer than the context
    inside = max(n.error for n in cut.nodes if n.imp == 1.0)
    assert inside < cut.max_error
    check_bricks(cut, cut.bricks(), vol.array, tree.decode().array)


def test_paper_rule_without_budget(head):
    vol, tree = head
    cut = tree.cut(brick=16)
    assert (coverage(cut, vol.dims) == 1).all()
    assert all(n.error <= n.tolerated for n in cut.nodes)
    assert all(max(n.texels) <= 16 for n in cut.nodes)
    check_bricks(cut, cut.bricks(), vol.array, tree.decode().array)


def test_brick_geometry_is_the_volumes(head):
    vol, tree = head
    cut = tree.cut(budget=100_000, brick=32)
    b0 = cut.border
    for b in cut.bricks():
        x0, y0, z0 = b.box[:3]
        np.testing.assert_allclose(b.world([b0, b0, b0]), vol.world([x0, y0, z0]), atol=1e-12)
        np.testing.assert_allclose(b.spacing, vol.spacing * b.stride)
        np.testing.assert_array_equal(b.direction, vol.direction)
        assert b.space == "LPS"


def test_world_focus_and_sweep_equals_exact(head):
    vol, tree = head
    lo, hi = vol.world([10, 10, 10]), vol.world([30, 30, 30])
    a = tree.cut(budget=150_000, box=tuple(lo) + tuple(hi), world=True)
    b = tree.cut(budget=150_000, box=(10, 10, 10, 30, 30, 30))
    assert [n.box for n in a.nodes] == [n.box for n in b.nodes]
    c = tree.cut(budget=150_000, box=(10, 10, 10, 30, 30, 30), method="exact")
    assert c.max_weighted == b.max_weighted


def test_cut_errors(head):
    _, tree = head
    with pytest.raises(hoct.Error) as e:
        tree.cut(budget=100)
    assert e.value.status == hoct.ERR_ARG and "budget" in str(e.value)
    with pytest.raises(hoct.Error) as e:
        tree.cut(box=(1000, 1000, 1000, 2000, 2000, 2000), budget=100_000)
    assert e.value.status == hoct.ERR_ARG
    with pytest.raises(hoct.Error):
        tree.cut(u_focus=1.0)  # below the build u
    clamped = tree.cut(box=(-5, 10, 10, 30, 30, 30), budget=150_000)
    assert clamped.note  # says that the box was clamped


def test_shared_scan_cut():
    nhdr = data_path("tooth/tooth.nhdr")
    vol = hoct.read(nhdr)
    tree = hoct.build(vol, u=2)
    cut = tree.cut(budget=1 << 20, box=(30, 30, 60, 70, 60, 100), brick=64)
    assert (coverage(cut, vol.dims) == 1).all() and cut.bytes <= 1 << 20
    check_bricks(cut, cut.bricks(), vol.array, tree.decode().array)
