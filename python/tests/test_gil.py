"""The GIL is released during the library's calls (cffi releases it around every foreign
call): while one thread is inside a load (which decodes), a build or a surface extraction, the main
thread keeps running Python code.

The measure: the main thread records the time in a loop (Python bytecodes, which need the
GIL) while a worker makes the call; each call's span is cut into 1 ms bins, and the bins holding
a tick count. A call that held the GIL would leave its span empty but for the moment before
it entered C (a few ms of Python before the call; the switch interval is set to 0.5 ms):
the control calls the same library through ctypes.PyDLL, which keeps the GIL, and must show
that. The counts are absolute, not
shares of the span: on a loaded machine the main thread runs less often, but a thread kept
out by the GIL does not run at all."""
import ctypes
import sys
import threading
import time

import numpy as np
import pytest

import hoct
from hoct import ffi


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    sphere = hoct.phantom("sphere", (128, 128, 128), radius=40.0)
    tree = hoct.build(sphere, u=0)
    path = str(tmp_path_factory.mktemp("gil") / "sphere.hoct")
    tree.save(path)
    return sphere, tree, path


@pytest.fixture(autouse=True)
def short_switch_interval():
    old = sys.getswitchinterval()
    sys.setswitchinterval(0.0005)  # the GIL changes hands quickly when it is free to
    yield
    sys.setswitchinterval(old)


def coverage(call, calls=3):
    """The mean number of 1 ms bins of a call's span in which the main thread ran, and the
    spans in ms."""
    spans, done, failed = [], threading.Event(), []

    def worker():
        try:
            for _ in range(calls):
                t0 = time.perf_counter()
                call()
                spans.append((t0, time.perf_counter()))
        except BaseException as e:  # reported by the main thread
            failed.append(e)
        finally:
            done.set()

    ticks = []
    th = threading.Thread(target=worker)
    th.start()
    while not done.is_set():
        ticks.append(time.perf_counter())
    th.join()
    assert not failed, failed
    t = np.array(ticks)
    cov = []
    for a, b in spans:
        inside = t[(t > a) & (t < b)]
        cov.append(np.unique(np.floor((inside - a) / 0.001)).size)
    spans_ms = [round((b - a) * 1000, 1) for a, b in spans]
    return float(np.mean(cov)), spans_ms


def test_load_and_decode_releases_the_gil(work):
    _, _, path = work  # hoct_tree_load decodes the volume (Tree.decode() then copies it)
    cov, spans = coverage(lambda: hoct.load(path).decode())
    assert cov >= 20, "main thread ran in %.1f ms of each load call (%s ms)" % (cov, spans)


def test_build_releases_the_gil(work):
    sphere, _, _ = work
    cov, spans = coverage(lambda: hoct.build(sphere, u=2))
    assert cov >= 20, "main thread ran in %.1f ms of each build call (%s ms)" % (cov, spans)


def test_surface_releases_the_gil(work):
    _, tree, _ = work
    cov, spans = coverage(lambda: tree.surface(1000, threads=1))
    assert cov >= 20, "main thread ran in %.1f ms of each surface call (%s ms)" % (cov, spans)


def test_control_a_call_that_holds_the_gil_is_seen(work):
    sphere, _, _ = work
    held = ctypes.PyDLL(hoct.library_path)  # PyDLL: the GIL stays held during calls
    held.hoct_tree_build.argtypes = [ctypes.c_void_p] * 4
    held.hoct_tree_free.argtypes = [ctypes.c_void_p]
    cv, keep = hoct._c_volume(sphere)
    vp = int(ffi.cast("uintptr_t", cv))
    err = ctypes.create_string_buffer(ffi.sizeof("hoct_error"))

    def build_holding_the_gil():
        out = ctypes.c_void_p()
        assert held.hoct_tree_build(vp, None, ctypes.byref(out), err) == 0
        held.hoct_tree_free(out)
    cov, spans = coverage(build_holding_the_gil)
    assert cov <= 12, "the main thread ran in %.1f ms of each call that held the GIL (%s ms): " \
        "the measure cannot tell" % (cov, spans)
    del keep
