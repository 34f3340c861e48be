"""Surfaces as numpy arrays: closed (every edge of the triangle list shared by exactly two
triangles, once in each direction, computed in numpy), the enclosed volume (a signed-volume
sum in numpy) near the analytic one, vertices where the analytic surface is, world
coordinates that are the volume's affine map of the index positions, and orientation kept
under a mirroring direction matrix."""
import struct

import numpy as np
import pytest

import hoct
from conftest import data_path, edge_counts, signed_volume

R = 20.0
CENTRE = np.array([31.5, 31.5, 31.5])


def assert_closed(mesh):
    _, count, misoriented = edge_counts(mesh.faces)
    assert len(mesh.faces) > 0
    assert (count == 2).all(), "edges not shared by exactly two triangles: %d" % (
        (count != 2).sum())
    assert misoriented == 0
    assert mesh.faces.min() >= 0 and mesh.faces.max() < len(mesh.vertices)


@pytest.mark.parametrize("relocate", [False, True])
def test_sphere_closed_and_its_volume(sphere, relocate):
    tree = hoct.build(sphere, u=0)
    m = tree.surface(1000, relocate=relocate)
    assert m.vertices.dtype == np.float64 and m.vertices.shape[1] == 3
    assert m.faces.dtype == np.int64 and m.faces.shape[1] == 3
    assert_closed(m)
    analytic = 4.0 / 3.0 * np.pi * R ** 3
    vol = signed_volume(m.vertices, m.faces)
    # midpoint vertices straddle the sphere; relocated ones lie on it, and the flat facets
    # between them inside it (about 1.7 % less at r = 20)
    assert abs(vol - analytic) <= (0.025 if relocate else 0.01) * analytic, (vol, analytic)
    # DiscMC's vertices are edge midpoints: within half a cell of the sphere; relocated,
    # on the interpolated crossing: off by the samples' rounding (0.05 cells for uint16
    # 10 d) and the distance's curvature along an edge
    d = np.linalg.norm(m.index_vertices - CENTRE, axis=1) - R
    assert np.abs(d).max() <= (0.1 if relocate else 0.5 + 1e-12), np.abs(d).max()
    # one closed sheet of genus 0: V - E + F = 2 over the vertices in use
    edges, _, _ = edge_counts(m.faces)
    assert len(np.unique(m.faces)) - len(edges) + len(m.faces) == 2
    st = m.stats  # the library's own figures agree with numpy's
    assert st.boundary_edges == 0
    assert abs(st.world_volume - vol) <= 1e-6 * vol


def test_torus_genus_and_volume():
    ring, tube = 16.0, 7.0
    t = hoct.build(hoct.phantom("torus", (64, 64, 48), ring=ring, radius=tube), u=0)
    m = t.surface(1000)
    assert_closed(m)
    edges, _, _ = edge_counts(m.faces)
    assert len(np.unique(m.faces)) - len(edges) + len(m.faces) == 0  # genus 1
    analytic = 2 * np.pi ** 2 * ring * tube ** 2
    assert abs(signed_volume(m.vertices, m.faces) - analytic) <= 0.02 * analytic


def test_adaptive_and_lossy_surfaces_stay_closed(sphere):
    tree = hoct.build(sphere, u=6)
    for mode in ("full", "adaptive"):
        m = tree.surface(1000, mode=mode)
        assert_closed(m)
        analytic = 4.0 / 3.0 * np.pi * R ** 3
        assert abs(signed_volume(m.vertices, m.faces) - analytic) <= 0.05 * analytic


@pytest.mark.parametrize("mirror", [False, True])
def test_world_coordinates_are_the_affine_map(sphere, mirror):
    spacing = np.array([0.5, 0.75, 2.0])
    c, s = np.cos(0.4), np.sin(0.4)
    d = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    if mirror:
        d[:, 0] = -d[:, 0]  # det < 0: index space is mirrored in the world
    origin = np.array([-10.0, 20.0, 5.0])
    plain = hoct.build(sphere, u=0).surface(1000)
    placed = hoct.build(hoct.Volume(sphere.array, spacing, origin, d, "LPS"),
                        u=0).surface(1000)
    assert placed.space == "LPS"
    np.testing.assert_array_equal(placed.index_vertices, plain.index_vertices)
    expect = origin + (plain.index_vertices * spacing) @ d.T
    np.testing.assert_allclose(placed.vertices, expect, rtol=0, atol=1e-9)
    # faces stay counter-clockwise seen from outside in the world: positive volume
    ellipsoid = 4.0 / 3.0 * np.pi * R ** 3 * spacing.prod()
    vol = signed_volume(placed.vertices, placed.faces)
    assert abs(vol - ellipsoid) <= 0.01 * ellipsoid, (vol, ellipsoid)
    if mirror:
        np.testing.assert_array_equal(placed.faces, plain.faces[:, ::-1])
    else:
        np.testing.assert_array_equal(placed.faces, plain.faces)


def test_normals_point_outwards(sphere):
    m = hoct.build(sphere, u=0).surface(1000, normals=True)
    assert m.normals.shape == m.vertices.shape
    radial = m.vertices - CENTRE
    radial /= np.linalg.norm(radial, axis=1)[:, None]
    assert (np.einsum("ij,ij->i", m.normals, radial) > 0.9).all()


def read_binary_ply(path):
    with open(path, "rb") as f:
        head = b""
        while not head.endswith(b"end_header\n"):
            head += f.readline()
        body = f.read()
    lines = head.decode().split("\n")
    nv = int(next(l for l in lines if l.startswith("element vertex")).split()[2])
    nf = int(next(l for l in lines if l.startswith("element face")).split()[2])
    props = [l for l in lines if l.startswith("property float")]
    v = np.frombuffer(body[:nv * 4 * len(props)], dtype="<f4").reshape(nv, len(props))[:, :3]
    faces, pos = [], nv * 4 * len(props)
    count_type = next(l for l in lines if l.startswith("property list")).split()[2]
    csize = {"uchar": 1, "uint8": 1, "ushort": 2, "uint16": 2, "int": 4, "uint": 4,
             "int32": 4, "uint32": 4}[count_type]
    for _ in range(nf):
        n = int.from_bytes(body[pos:pos + csize], "little")
        pos += csize
        faces.append(struct.unpack_from("<%di" % n, body, pos))
        pos += 4 * n
    return v, np.array(faces)


def test_written_ply_matches_the_arrays(sphere, tmp_path):
    vol = hoct.Volume(sphere.array, spacing=(1, 1, 2), origin=(3, 4, 5))
    m = hoct.build(vol, u=0).surface(1000)
    p = str(tmp_path / "s.ply")
    m.write(p)
    v, f = read_binary_ply(p)
    np.testing.assert_allclose(v, m.vertices, rtol=1e-6, atol=1e-4)
    np.testing.assert_array_equal(f, m.faces)


def test_empty_surface_and_errors(sphere):
    tree = hoct.build(sphere, u=0)
    m = tree.surface(1e6)  # above every sample: empty, not an error
    assert m.vertices.shape == (0, 3) and m.faces.shape == (0, 3)
    with pytest.raises(hoct.Error) as e:
        tree.surface(float("nan"))
    assert e.value.status == hoct.ERR_ARG
    with pytest.raises(ValueError):
        tree.surface(1000, mode="multires")


def test_shared_scan_surface_with_caps_is_closed():
    tree = hoct.build(data_path("tooth/tooth.nhdr"), u=0)
    m = tree.surface(600, caps=True)
    assert_closed(m)
    st = m.stats
    assert abs(st.world_volume - signed_volume(m.vertices, m.faces)) <= 1e-6 * st.world_volume
    # the enclosed volume is about the samples at or above the isovalue (numpy)
    above = (tree.decode().array >= 600).sum()
    assert 0.9 * above < signed_volume(m.vertices, m.faces) < 1.1 * above
