"""Distributed rendering as a library capability (include/clrender/session.hpp
over include/clrender/mpi.hpp): the same calls under mpirun render over the
ranks.

* `mpirun -np N python3 script.py`: clrender.render_scene, clrender.render and
  a Renderer turning its camera give rank 0 the one-process image within 1e-5
  (RGBA, depth, the blend value) and the other ranks None, for N = 2, 3, 4;
  a Renderer loads its volume once for all its frames.
* `mpirun -np 2 clrender serve`: rank 0 serves, every frame is rendered over
  both ranks, and /api/render gives the one-process pixels, also after a PUT
  of a new scene, and /api/histogram the one-process counts of the whole
  volume; the job ends when rank 0 is told to stop.

Environment: CLRENDER_CLI (the command), MPIRUN (mpirun), PYTHONPATH (the
build's Python module).
"""
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
import textwrap
import urllib.request

import numpy as np
import OpenImageIO as oiio
import pytest

from mpi_launch import launch, mpi_env

CLI = os.environ["CLRENDER_CLI"]
TIMEOUT = 300


# Run on every rank: each saves what its calls returned (None: rank > 0).
SCRIPT = textwrap.dedent("""
    import json, sys
    import numpy as np
    import clrender

    out = sys.argv[1]
    rank, ranks = clrender.ranks()
    z, y, x = np.mgrid[-1:1:37j, -1:1:41j, -1:1:45j]
    field = np.exp(-3 * ((x - 0.2) ** 2 + y ** 2 + (z + 0.3) ** 2)).astype(np.float32)
    results = {
        # A built-in field: rank 0 loads it and sends each rank its box.
        "scene": clrender.render_scene({"volume": "builtin:coulomb:40", "size": "72x40",
                                        "azimuth": 30, "elevation": 20}),
        # A raw file: each rank reads its own box.
        "raw": clrender.render_scene({"volume": sys.argv[2], "raw-dims": [45, 41, 37],
                                      "raw-type": "float32", "size": "48x56",
                                      "iso": ["0.5:0.6:#ff8800"], "shading": "phong"}),
        # An array every rank made: each crops its part.
        "array": clrender.render(field, iso=[(0.4, 0.5, "#3388ff")], size=(64, 48),
                                 blend="max", azimuth=-40),
    }
    r = clrender.Renderer("builtin:marschner-lobb:33", size=(40, 32), termination=0.9)
    for a in (0, 60, 200):
        results["turn%d" % a] = r.render(azimuth=a)
    for name, image in results.items():
        if image is None:
            assert rank > 0, name
            continue
        assert rank == 0, name
        np.save("%s/%s_rgba.npy" % (out, name), np.asarray(image))
        np.save("%s/%s_depth.npy" % (out, name), image.depth)
        if image.value is not None:
            np.save("%s/%s_value.npy" % (out, name), image.value)
    with open("%s/rank%d.json" % (out, rank), "w") as f:
        json.dump({"ranks": ranks, "none": sorted(k for k, v in results.items() if v is None),
                   "volume_loads": r.stats["volume_loads"]}, f)
""")


@pytest.fixture(scope="module")
def work():
    with tempfile.TemporaryDirectory(prefix="clrender_mpi_session_") as d:
        with open(os.path.join(d, "script.py"), "w") as f:
            f.write(SCRIPT)
        z, y, x = np.meshgrid(np.linspace(-1, 1, 37), np.linspace(-1, 1, 41),
                              np.linspace(-1, 1, 45), indexing="ij")
        f = np.exp(-2 * (x ** 2 + (y - 0.2) ** 2 + z ** 2)) + 0.2 * np.sin(4 * x) * np.cos(3 * z)
        f.astype("<f4").tofile(os.path.join(d, "field.raw"))
        yield d


def run_script(work, ranks):
    out = os.path.join(work, "out%d" % ranks)
    os.makedirs(out, exist_ok=True)
    cmd = launch(ranks, [sys.executable, os.path.join(work, "script.py"), out,
                         os.path.join(work, "field.raw")])
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT, env=mpi_env())
    assert r.returncode == 0, r.stdout + r.stderr
    return out


def close_with_same_misses(a, b):
    assert a.shape == b.shape
    assert np.array_equal(np.isnan(a), np.isnan(b))
    assert np.array_equal(np.isinf(a), np.isinf(b))
    fin = np.isfinite(a)
    return float(np.abs(a[fin] - b[fin]).max()) if fin.any() else 0.0


@pytest.fixture(scope="module")
def alone(work):
    return run_script(work, 1)


@pytest.mark.parametrize("ranks", [2, 3, 4])
def test_a_script_under_mpirun_gives_rank_0_the_one_process_images(work, alone, ranks):
    out = run_script(work, ranks)
    names = sorted(f for f in os.listdir(alone) if f.endswith(".npy"))
    assert len(names) == 13, names  # rgba and depth of 6 renders, the value of one
    assert sorted(f for f in os.listdir(out) if f.endswith(".npy")) == names
    for name in names:
        a, b = np.load(os.path.join(alone, name)), np.load(os.path.join(out, name))
        assert close_with_same_misses(a, b) <= 1e-5, name
        if name.endswith("rgba.npy") and not name.startswith("array"):
            assert a[..., 3].max() > 0.05, name + ": blank test image"
        if name.endswith("value.npy"):
            assert np.isfinite(a).mean() > 0.2, name + ": the rays missed"
    for rank in range(ranks):
        with open(os.path.join(out, "rank%d.json" % rank)) as f:
            info = json.load(f)
        assert info["ranks"] == ranks
        assert info["none"] == ([] if rank == 0 else
                                ["array", "raw", "scene", "turn0", "turn200", "turn60"])
        assert info["volume_loads"] == 1  # one load for the Renderer's three frames


# --- The viewer ---------------------------------------------------------------

SERVE_FLAGS = ["--volume", "builtin:coulomb:40", "--size", "64x48", "--azimuth", "20",
               "--port", "0"]


class Served:
    """`clrender serve` on `ranks` ranks, its address read from its first line."""

    def __init__(self, ranks):
        self.proc = subprocess.Popen(launch(ranks, [CLI, "serve"] + SERVE_FLAGS),
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True, env=mpi_env(), start_new_session=True)
        line = self.proc.stdout.readline()
        m = re.match(r"clrender: serving (http://[^/]+)/\?token=([0-9a-f]+)", line)
        assert m, "first line: %r (stderr: %s)" % (line, self.proc.stderr.read()
                                                   if self.proc.poll() is not None else "")
        self.base, self.token = m.group(1), m.group(2)

    def request(self, path, body=None, method="GET"):
        req = urllib.request.Request(self.base + path, data=body, method=method,
                                     headers={"Authorization": "Bearer " + self.token})
        with urllib.request.urlopen(req, timeout=TIMEOUT) as r:
            return r.read()

    def stop(self):
        # SIGINT to the server's process group (mpirun and its ranks).
        os.killpg(self.proc.pid, signal.SIGINT)
        try:
            return self.proc.wait(timeout=120)
        finally:
            if self.proc.poll() is None:
                os.killpg(self.proc.pid, signal.SIGKILL)


def png_pixels(data, work, name):
    path = os.path.join(work, name + ".png")
    with open(path, "wb") as f:
        f.write(data)
    buf = oiio.ImageBuf(path)
    assert not buf.has_error, buf.geterror()
    return buf.get_pixels(oiio.UINT8).astype(int)


def test_the_viewer_under_mpirun_serves_the_one_process_pixels(work):
    frames = {}
    for ranks in (1, 2):
        served = Served(ranks)
        try:
            frames[ranks, "start"] = png_pixels(served.request("/api/render"), work, "s%d" % ranks)
            # The whole volume's, counted over the ranks.
            frames[ranks, "histogram"] = json.loads(served.request("/api/histogram"))
            scene = json.loads(served.request("/api/scene"))
            scene.update({"azimuth": 130, "elevation": -25, "shading": "phong", "step": 0.7})
            served.request("/api/scene", json.dumps(scene).encode(), "PUT")
            frames[ranks, "put"] = png_pixels(served.request("/api/render?width=40&height=36"),
                                              work, "p%d" % ranks)
        finally:
            code = served.stop()
        errors = served.proc.stderr.read()
        # Alone it exits 0; mpirun, interrupted, ends its job (SIGTERM, then
        # SIGKILL) and exits 1 however its ranks did. No rank failed.
        assert code == (0 if ranks == 1 else 1), errors
        assert "clrender" not in errors, errors
    histogram = frames[1, "histogram"]
    assert sum(histogram["bins"]) == 40 ** 3
    assert frames[2, "histogram"] == histogram
    for what in ("start", "put"):
        a, b = frames[1, what], frames[2, what]
        assert a.shape == b.shape
        assert a[..., 3].max() > 10, what + ": blank test image"
        # Floats within 1e-5 round to the same 8-bit value but at a rounding
        # boundary, where they differ by one.
        assert np.abs(a - b).max() <= 1, what
        assert np.mean(a != b) < 0.01, what
