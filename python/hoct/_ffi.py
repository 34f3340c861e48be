"""Loading libhoct.so through cffi in ABI mode (no compiler needed at install or import).

The declarations come from hoct.cdef beside this file, a verbatim copy of the part of the C
headers the module uses (python/tests/test_cdef.py keeps the two in step). The library is
looked for, in order, at $HOCT_LIBRARY, at the path the build or `cmake --install` wrote into
_paths.py (relative to this folder when installed), beside this file, and through the dynamic
loader's own search (LD_LIBRARY_PATH, ld.so.cache).
"""
import os

import cffi

ffi = cffi.FFI()
_HERE = os.path.dirname(os.path.abspath(__file__))
with open(os.path.join(_HERE, "hoct.cdef"), encoding="utf-8") as _f:
    ffi.cdef(_f.read())


def _candidates():
    env = os.environ.get("HOCT_LIBRARY")
    if env:
        return [env]
    found = []
    try:
        from . import _paths  # written by the build tree and by cmake --install
        found.append(os.path.normpath(os.path.join(_HERE, _paths.LIBRARY)))
    except ImportError:
        pass
    found.append(os.path.join(_HERE, "libhoct.so.0"))
    found.append("libhoct.so.0")
    return found


def _load():
    tried = []
    for path in _candidates():
        if os.sep in path and not os.path.exists(path):
            tried.append("%s (absent)" % path)
            continue
        try:
            return ffi.dlopen(path), path
        except OSError as e:
            tried.append("%s (%s)" % (path, e))
    raise ImportError("hoct: cannot load libhoct.so; tried " + "; ".join(tried) +
                      ". Set HOCT_LIBRARY to the library's path.")


lib, library_path = _load()
