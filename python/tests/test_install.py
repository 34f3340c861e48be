"""cmake --install puts the package beside the library under the prefix, and the installed
package loads the installed libhoct.so (not the build tree's) with nothing set."""
import os
import subprocess
import sys

import pytest


def test_installed_package_loads_the_installed_library(tmp_path):
    build = os.environ.get("HOCT_BUILD_DIR")
    cmake = os.environ.get("HOCT_CMAKE", "cmake")
    if not build:
        pytest.skip("HOCT_BUILD_DIR is not set (run through ctest)")
    prefix = tmp_path / "prefix"
    subprocess.run([cmake, "--install", build, "--prefix", str(prefix)], check=True,
                   capture_output=True)
    site = prefix / os.environ.get("HOCT_PYTHON_INSTALL_DIR", "lib/python3/dist-packages")
    assert (site / "hoct" / "__init__.py").exists() and (site / "hoct" / "hoct.cdef").exists()
    env = {k: v for k, v in os.environ.items() if k not in ("HOCT_LIBRARY", "PYTHONPATH")}
    env["PYTHONPATH"] = str(site)
    env["LD_LIBRARY_PATH"] = ""
    # under the sanitizers (run_sanitized.py) ASan's runtime stays preloaded, the build's
    # library does not
    env["LD_PRELOAD"] = " ".join(p for p in env.get("LD_PRELOAD", "").split()
                                 if "libhoct" not in p)
    code = ("import hoct, numpy as np\n"
            "v = hoct.phantom('sphere', (17, 17, 17))\n"
            "assert np.array_equal(hoct.build(v).decode().array, v.array)\n"
            "maps = open('/proc/self/maps').read().split()\n"
            "print('\\n'.join(sorted(set(p for p in maps if 'libhoct' in p))))\n")
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       cwd=str(tmp_path))
    assert r.returncode == 0, r.stderr
    loaded = r.stdout.split()  # every libhoct mapped into the process
    assert len(loaded) == 1, loaded
    assert os.path.realpath(loaded[0]).startswith(os.path.realpath(str(prefix)) + os.sep), loaded
