"""numpy arrays in: layouts, dtypes, zero copy."""
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import clrender
from conftest import assert_same_image

KEYS = dict(iso=[(40, 0.5, "#ff8800"), (80, 0.4, "#3366ff")], azimuth=25, elevation=15,
            size=(24, 20))


def field(nz=10, ny=12, nx=14):
    # Integer values in [0, 120]: exact in every dtype tested. Off centre on
    # every axis, so that flipping one changes the picture.
    z, y, x = np.meshgrid(np.linspace(-1, 1, nz), np.linspace(-1, 1, ny), np.linspace(-1, 1, nx),
                          indexing="ij")
    blob = np.exp(-((x - 0.2) ** 2 + 2 * (y + 0.1) ** 2 + 3 * (z - 0.3) ** 2))
    return np.round(120 * blob).astype(np.uint8)


def test_c_order_fortran_order_and_strided_views_give_one_image():
    c = field()
    reference = clrender.render(c, **KEYS)
    assert reference[..., 3].max() > 0.3
    fortran = np.asfortranarray(c)
    assert not fortran.flags.c_contiguous
    assert_same_image(clrender.render(fortran, **KEYS), reference, "Fortran order")
    # A strided view: every other voxel of a larger array.
    big = np.zeros((20, 24, 28), np.uint8)
    big[::2, ::2, ::2] = c
    view = big[::2, ::2, ::2]
    assert not view.flags.c_contiguous
    assert_same_image(clrender.render(view, **KEYS), reference, "strided view")
    # Reversed axes are a different volume, transposed back the same one.
    transposed = np.ascontiguousarray(c.transpose(2, 1, 0)).transpose(2, 1, 0)
    assert_same_image(clrender.render(transposed, **KEYS), reference, "transposed view")
    # The renderer used the array's values, not its memory order: flipping z
    # changes the picture.
    assert not np.array_equal(clrender.render(c[::-1], **KEYS), reference)


@pytest.mark.parametrize("dtype", ["int16", "uint16", "float32", "float64", "int32", "int8",
                                   ">u2", ">f4", "float16"])
def test_dtypes_of_the_same_values_agree(dtype):
    values = field()
    reference = clrender.render(values, **KEYS)
    image = clrender.render(values.astype(dtype), **KEYS)
    np.testing.assert_allclose(image, reference, atol=1e-6, rtol=0)


@pytest.mark.parametrize("dtype", ["uint8", "int16", "uint16", "float32"])
def test_kept_types_in_c_order_are_used_without_a_copy(dtype):
    array = field().astype(dtype)
    volume = clrender.Volume(array)
    assert volume.dtype == dtype
    assert np.shares_memory(volume.array, array)
    assert volume.array.flags.writeable is False
    assert volume.shape == array.shape and volume.dims == array.shape[::-1]
    # The volume keeps the array alive.
    address = array.__array_interface__["data"][0]
    del array
    assert volume.array.__array_interface__["data"][0] == address
    assert volume.array.sum() > 0


@pytest.mark.parametrize("make", [lambda a: a.astype(np.float64), np.asfortranarray,
                                  lambda a: a.astype(">u2"), lambda a: a.astype(bool)])
def test_other_layouts_are_copied_into_a_kept_type(make):
    array = make(field())
    volume = clrender.Volume(array)
    assert not np.shares_memory(volume.array, array)
    assert volume.dtype in ("uint8", "uint16", "float32")
    np.testing.assert_array_equal(volume.array, np.asarray(array, volume.array.dtype))


def resident_growth_mib(layout):
    """Resident memory a Renderer holding a 64 MiB uint8 volume adds, in a
    fresh process (64 MiB blocks are always fresh mappings in glibc, so
    they show in VmRSS once touched)."""
    code = textwrap.dedent(f"""
        import numpy as np, clrender
        def rss():
            with open("/proc/self/status") as f:
                return next(int(l.split()[1]) for l in f if l.startswith("VmRSS")) / 1024
        # prefetch_distance=0: the 64 MiB volume would otherwise get the
        # prefetching kernel (from 64 MiB on), whose first build's compiler
        # memory would count as the Renderer's.
        keys = dict(size=(4, 4), iso=[(3, 0.5, "#ffffff")], prefetch_distance=0)
        clrender.render(np.zeros((8, 8, 8), np.uint8), **keys)  # programs built
        a = np.zeros((256, 512, 512), np.uint8)
        a[1:-1, 1:-1, 1:-1] = 7
        a = np.asfortranarray(a) if "{layout}" == "fortran" else a
        before = rss()
        r = clrender.Renderer(a, **keys)
        r.render()
        print(rss() - before)
    """)
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=dict(os.environ))
    assert r.returncode == 0, r.stderr
    return float(r.stdout.strip().splitlines()[-1])


def test_a_c_order_array_costs_no_host_copy():
    # A Renderer holding a C-order array adds the device's copy (PoCL keeps
    # device buffers in host memory) and small tables; a Fortran-order one
    # also the C-order copy made on the host. Before the library's volumes
    # shared their voxels, Renderer::set_volume kept a deep copy of the
    # Volume: 64 MiB more for both, over the bound below.
    c_order = resident_growth_mib("c")
    fortran = resident_growth_mib("fortran")
    print(f"resident growth: C order {c_order:.1f} MiB, Fortran order {fortran:.1f} MiB")
    assert fortran - c_order > 56, (c_order, fortran)
    assert c_order < 64 + 40, c_order
