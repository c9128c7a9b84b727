"""Shared fixtures of the Python module's tests (run by ctest: tests/python/CMakeLists.txt).

CLRENDER_CLI is the clrender command built with the module, CLRENDER_SOURCE_DIR the
source tree; PYTHONPATH holds build/python.
"""
import os
import subprocess

import numpy as np
import pytest

import clrender

SOURCE_DIR = os.environ.get("CLRENDER_SOURCE_DIR",
                            os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
GALLERY = os.path.join(SOURCE_DIR, "tools", "gallery", "scenes")


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("CLRENDER_CLI")
    if not path or not os.path.exists(path):
        pytest.fail("CLRENDER_CLI must name the clrender command (ctest sets it)")
    return path


def run_cli(cli, *args):
    """Runs the command; fails the test with its stderr unless it succeeds."""
    r = subprocess.run([cli, "--quiet", *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, f"clrender {' '.join(map(str, args))}: {r.stderr}"
    return r


def read_exr(path, with_depth=False):
    """(rgba, value or None[, depth or None]) of an EXR the CLI wrote, read by
    OpenImageIO's own Python binding (an independent reader), channels by name."""
    import OpenImageIO as oiio
    image = oiio.ImageInput.open(str(path))
    assert image, oiio.geterror()
    spec = image.spec()
    pixels = image.read_image(format="float")
    image.close()
    names = list(spec.channelnames)
    rgba = np.stack([pixels[:, :, names.index(c)] for c in "RGBA"], axis=-1)
    value = pixels[:, :, names.index("value")] if "value" in names else None
    if with_depth:
        depth = pixels[:, :, names.index("Z")] if "Z" in names else None
        return rgba.astype(np.float32), value, depth
    return rgba.astype(np.float32), value


def assert_same_image(a, b, what=""):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape, f"{what}: shapes {a.shape} and {b.shape}"
    diff = np.abs(a.astype(np.float64) - b.astype(np.float64))
    assert np.array_equal(a, b), f"{what}: max |diff| {diff.max():.3g} at {np.unravel_index(diff.argmax(), diff.shape)}"
