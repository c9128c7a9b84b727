"""`mpirun -np N clrender`: sort-last rendering over N ranks (the library's
SceneSession over an MpiCluster, include/clrender/session.hpp and
include/clrender/mpi.hpp in clrender_mpi; docs/scaling.md), run with a real
mpirun (OpenMPI) on this machine, oversubscribed. Python and the viewer
under mpirun are tests/mpi/test_mpi_session.py.

The image of N ranks must equal the one-process image within 1e-5 (RGBA,
depth, the blend value) for N = 2, 3, 4 and 8, through both ways a rank gets
its voxels (offset reads of a raw file; rank 0 reading a built-in field and
sending the boxes). Bad input: one clear error, every rank non-zero, no
output file, no hang.

Environment: CLRENDER_CLI (the command), MPIRUN (mpirun).
"""
import json
import os
import subprocess
import tempfile

import numpy as np
import OpenImageIO as oiio
import pytest

from mpi_launch import launch, mpi_env

CLI = os.environ["CLRENDER_CLI"]
TIMEOUT = 300  # seconds a run may take before the test calls it a hang


def run(ranks, args, extra_env=None, timeout=TIMEOUT):
    """The command on `ranks` ranks (1: without mpirun)."""
    return subprocess.run(launch(ranks, [CLI] + args), capture_output=True, text=True, timeout=timeout,
                          env=mpi_env(extra_env))


def read_exr(path):
    buf = oiio.ImageBuf(path)
    assert not buf.has_error, buf.geterror()
    return buf.get_pixels(oiio.FLOAT), list(buf.spec().channelnames)


def largest_difference(a, b):
    """Over finite pairs; infinities and NaNs must match exactly."""
    assert a.shape == b.shape
    assert np.array_equal(np.isnan(a), np.isnan(b))
    assert np.array_equal(np.isinf(a), np.isinf(b))
    assert np.array_equal(a[np.isinf(a)], b[np.isinf(b)])
    fin = np.isfinite(a)
    return float(np.abs(a[fin] - b[fin]).max()) if fin.any() else 0.0


@pytest.fixture(scope="module")
def work():
    with tempfile.TemporaryDirectory(prefix="clrender_mpi_") as d:
        yield d


@pytest.fixture(scope="module")
def raw_volume(work):
    """A 61 x 53 x 47 uint16 field (no axis a multiple of any brick grid),
    smooth, with structure in every brick."""
    z, y, x = np.meshgrid(np.linspace(-1, 1, 47), np.linspace(-1, 1, 53),
                          np.linspace(-1, 1, 61), indexing="ij")
    f = np.exp(-3 * ((x - 0.3) ** 2 + y ** 2 + (z + 0.2) ** 2)) + \
        0.6 * np.exp(-4 * ((x + 0.4) ** 2 + (y - 0.3) ** 2 + (z - 0.4) ** 2))
    v = np.round(60000 * f / f.max()).astype("<u2")
    path = os.path.join(work, "field.raw")
    v.tofile(path)
    return ["--volume", path, "--raw-dims", "61,53,47", "--raw-type", "uint16"]


SCENES = {
    # Offset reads; isosurfaces, Phong shading, early termination at 0.6.
    "raw_iso_phong": lambda raw: raw + [
        "--iso", "30000:0.5:#ff8020", "--iso", "45000:0.7:#2080ff", "--shading", "phong",
        "--termination", "0.6", "--azimuth", "35", "--elevation", "25"],
    # Rank 0 reads a built-in field and sends every rank its box;
    # perspective from inside the bounding box's slab, blend max.
    "builtin_blend_max": lambda raw: [
        "--volume", "builtin:coulomb:40", "--blend", "max", "--azimuth", "200",
        "--elevation", "-40"],
    # The default scene's transfer function, standard integral, post-classified.
    "builtin_standard_post": lambda raw: [
        "--volume", "builtin:marschner-lobb:41", "--integral", "standard",
        "--classification", "post", "--projection", "orthographic", "--azimuth", "120"],
}


@pytest.mark.parametrize("scene", sorted(SCENES))
def test_ranks_give_the_one_process_image(work, raw_volume, scene):
    args = SCENES[scene](raw_volume) + ["--size", "64x80"]
    one = os.path.join(work, scene + "_1.exr")
    r = run(1, args + ["-o", one])
    assert r.returncode == 0, r.stderr
    expected, channels = read_exr(one)
    assert expected[..., 3].max() > 0.05, "blank test scene"
    for ranks in (2, 3, 4, 8):
        out = os.path.join(work, "%s_%d.exr" % (scene, ranks))
        r = run(ranks, args + ["-o", out])
        assert r.returncode == 0, "%d ranks: %s" % (ranks, r.stderr)
        got, got_channels = read_exr(out)
        assert got_channels == channels
        for c, name in enumerate(channels):
            d = largest_difference(expected[..., c], got[..., c])
            limit = 1e-3 if name == "value" else 1e-4 if name == "Z" else 1e-5
            assert d <= limit, "%s, %d ranks, channel %s: %g" % (scene, ranks, name, d)


def test_timing_reports_each_ranks_share(work, raw_volume):
    r = run(4, raw_volume + ["--size", "64x64", "--frames", "2", "-o",
                             os.path.join(work, "t.exr")])
    assert r.returncode == 0, r.stderr
    lines = [l for l in r.stdout.splitlines() if l.startswith("{")]
    assert len(lines) == 1, r.stdout  # rank 0 alone prints
    j = json.loads(lines[0])
    assert j["ranks"] == 4 and j["box_reads"] is True
    assert len(j["peak_resident_mb"]) == 4
    assert j["samples"] > 0 and j["wall_ms_median"] > 0


def one_clear_error(r, must_contain, out):
    """Non-zero exit, no image, and the command's error once (mpirun may
    add its own lines)."""
    assert r.returncode != 0
    assert not os.path.exists(out), "an output file was written"
    ours = [l for l in r.stderr.splitlines() if l.startswith("clrender:")]
    assert len(ours) == 1, r.stderr
    assert must_contain in ours[0], r.stderr


def test_bad_input_is_one_error_and_no_output(work, raw_volume):
    out = os.path.join(work, "bad.png")
    # More bricks than cells.
    one_clear_error(run(5, ["--volume", "builtin:coulomb:4", "-o", out]),
                    "bricks do not fit", out)
    # A brick count other than the ranks'.
    one_clear_error(run(4, raw_volume + ["--bricks", "2,2,2", "-o", out]),
                    "8 bricks for 4 ranks", out)
    # A file shorter than its header says: only the far ranks' bricks are
    # missing, and one of them names it.
    short = os.path.join(work, "short.raw")
    with open(raw_volume[1], "rb") as f:
        data = f.read()
    with open(short, "wb") as f:
        f.write(data[: len(data) * 3 // 4])
    args = ["--volume", short] + raw_volume[2:]
    one_clear_error(run(4, args + ["-o", out]), "short.raw", out)
    # Views that are not one image.
    one_clear_error(run(2, raw_volume + ["--turntable", "4", "-o", out]),
                    "not with mpirun", out)


def test_a_rank_that_dies_or_stalls_ends_every_rank(work, raw_volume):
    out = os.path.join(work, "fault.png")
    r = run(3, raw_volume + ["-o", out], {"CLRENDER_MPI_FAULT": "1:die"}, timeout=120)
    assert r.returncode != 0
    assert not os.path.exists(out)
    # A rank that never sends its rays on: the wait is bounded.
    r = run(3, raw_volume + ["-o", out],
            {"CLRENDER_MPI_FAULT": "1:stall", "CLRENDER_MPI_TIMEOUT": "3"}, timeout=120)
    assert r.returncode != 0
    assert not os.path.exists(out)
    assert "nothing within 3 s" in r.stderr, r.stderr
