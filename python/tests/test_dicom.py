"""DICOM series through the module: series written by tests/gen/make_dicom.py (pydicom),
read by hoct.read, compared with the generator's expected samples and geometry in numpy."""
import os
import subprocess
import sys

import numpy as np
import pytest

import hoct
from conftest import REPO


def expect(path):
    out = {}
    with open(path) as f:
        for line in f:
            k, *v = line.split()
            out[k] = v
    return out


@pytest.fixture(scope="module")
def series(tmp_path_factory):
    pytest.importorskip("pydicom")
    out = tmp_path_factory.mktemp("dicom")
    # No shared data folder: only the synthetic series are written.
    subprocess.run([sys.executable, os.path.join(REPO, "tests", "gen", "make_dicom.py"),
                    str(out / "no-data"), str(out)], check=True)
    try:
        hoct.read(str(out / "synth"))
    except hoct.Error as e:
        if "built without DICOM" in str(e) and os.environ.get("HOCT_REQUIRE_DATA") != "1":
            pytest.skip("libhoct was built without DICOM")
        raise
    return out


def check(vol, folder):
    e = expect(str(folder) + ".expect")
    nx, ny, nz = (int(x) for x in e["dims"])
    want = np.fromfile(str(folder) + ".f64", dtype=np.float64).reshape(nz, ny, nx)
    assert vol.array.shape == (nz, ny, nx)
    assert vol.array.dtype == np.dtype(e["type"][0])
    assert np.array_equal(vol.array.astype(np.float64), want)
    assert np.allclose(vol.spacing, [float(x) for x in e["spacing"]], atol=1e-6)
    assert np.allclose(vol.origin, [float(x) for x in e["origin"]], atol=1e-6)
    assert np.allclose(np.asarray(vol.direction).ravel(),
                       [float(x) for x in e["direction"]], atol=1e-6)
    assert vol.space == "LPS"
    return e


def test_series_folder_and_file(series):
    vol = hoct.read(str(series / "synth"))
    check(vol, series / "synth")
    one = sorted(f for f in os.listdir(series / "synth") if f.endswith(".dcm"))[0]
    again = hoct.read(str(series / "synth" / one))
    assert np.array_equal(again.array, vol.array)


def test_series_chosen_by_uid(series):
    e = expect(str(series / "twoser.expect"))
    check(hoct.read(str(series / "twoser"), series=e["series"][0]), series / "twoser")
    with pytest.raises(hoct.Error) as info:
        hoct.read(str(series / "bad_twoser"))
    assert "bad_twoser" in str(info.value) and "series" in str(info.value)


def test_bad_series_name_the_folder(series):
    for name in ("bad_tilt", "bad_missing", "bad_empty"):
        with pytest.raises(hoct.Error) as info:
            hoct.read(str(series / name))
        assert name in str(info.value)
