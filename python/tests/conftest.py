"""Shared helpers of the Python tests (run by ctest `python`: python3 -m pytest python/tests).

The shared scans are found through HOCT_DATA_DIR (default ../shared/data beside the
repository); a test that needs one skips with a message where it is absent, except under
HOCT_REQUIRE_DATA=1, where a missing scan fails (as tests/testutil.c does)."""
import gc
import os

import numpy as np
import pytest

import hoct

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def data_path(rel):
    """Path of a shared scan file (e.g. "tooth/tooth.nhdr"), or skip/fail when absent."""
    root = os.environ.get("HOCT_DATA_DIR") or os.path.join(REPO, "..", "shared", "data")
    p = os.path.join(root, rel)
    if os.path.exists(p):
        return p
    if os.environ.get("HOCT_REQUIRE_DATA") == "1":
        pytest.fail("shared scan %s is missing and HOCT_REQUIRE_DATA=1" % p)
    pytest.skip("shared scan %s is absent" % p)


def edge_counts(faces):
    """Undirected edges of a triangle list and how many triangles use each, and the number of
    directed edges used more than once (0 for a consistently oriented mesh)."""
    f = np.asarray(faces, dtype=np.int64)
    directed = np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    _, dcount = np.unique(directed, axis=0, return_counts=True)
    undirected = np.sort(directed, axis=1)
    edges, count = np.unique(undirected, axis=0, return_counts=True)
    return edges, count, int((dcount > 1).sum())


def signed_volume(vertices, faces):
    """Enclosed volume of a closed, outward-oriented triangle mesh (divergence theorem)."""
    v = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    return float(np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])).sum() / 6.0)


@pytest.fixture(scope="session")
def cli():
    """The hoct program of this build (HOCT_CLI, set by ctest)."""
    p = os.environ.get("HOCT_CLI")
    if not p or not os.path.exists(p):
        pytest.skip("HOCT_CLI is not set (run through ctest)")
    return p


@pytest.fixture(scope="session")
def sphere():
    """A 64^3 uint16 sphere phantom of radius 20 around (31.5, 31.5, 31.5): iso 1000 is the
    analytic surface."""
    return hoct.phantom("sphere", (64, 64, 64), radius=20.0)


def pytest_sessionfinish(session, exitstatus):
    """Frees what the tests left to the collector, so that the sanitized run's leak check
    (run_sanitized.py) sees only what was really lost."""
    gc.collect()
