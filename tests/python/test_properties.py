"""Analytic answers and the paper's properties through the module."""
import math

import numpy as np
import pytest

import clrender


def constant_tf(tau):
    return clrender.TransferFunction(colors=[(0, (1, 1, 1))], attenuation=[(0, tau), (1, tau)])


def test_a_constant_slab_under_the_standard_integral_has_alpha_one_minus_exp_tau_l():
    # Orthographic along -z through a box of depth L = (nz - 1) dz: every ray
    # through the box's inside crosses all of it, alpha = 1 - exp(-tau L).
    nz, ny, nx = 11, 7, 9
    spacing = (1.0, 1.0, 0.3)
    depth = (nz - 1) * spacing[2]
    tau = math.log(2.0) / depth  # alpha 1/2
    image = clrender.render(np.zeros((nz, ny, nx), np.float32), constant_tf(tau), spacing=spacing,
                            integral="standard", classification="post", projection="orthographic",
                            termination=1, size=(33, 33))
    alpha = image[16, 16, 3]
    assert alpha == pytest.approx(0.5, abs=2e-6)
    inside = image[..., 3] > 0.4
    assert inside.sum() > 20
    np.testing.assert_allclose(image[..., 3][inside], 0.5, atol=2e-6)
    # Premultiplied white: colour equals alpha.
    np.testing.assert_allclose(image[..., 0][inside], image[..., 3][inside], atol=1e-6)


@pytest.mark.parametrize("classification", ["post", "preintegrated"])
def test_a_ramp_along_the_first_axis_is_seen_along_z(classification):
    # Scale-invariant, constant tau_d = c: alpha = 1 - exp(-c V), V the ray's
    # total variation in the normalised domain (docs/theory.md §2.4). The ramp runs
    # along axis 0 of the array, which is z: V = 1 seen along z (azimuth 0),
    # V = 0 seen along x (azimuth 90).
    nz, ny, nx = 16, 8, 8
    ramp = np.broadcast_to(np.arange(nz, dtype=np.float32)[:, None, None], (nz, ny, nx))
    c = 1.5
    keys = dict(classification=classification, projection="orthographic", termination=1,
                size=(33, 33))
    along_z = clrender.render(ramp, constant_tf(c), azimuth=0, **keys)
    assert along_z[16, 16, 3] == pytest.approx(1 - math.exp(-c), abs=2e-5)
    along_x = clrender.render(ramp, constant_tf(c), azimuth=90, **keys)
    assert along_x[..., 3].max() == pytest.approx(0.0, abs=1e-6)


def coulomb_like(n=24):
    z, y, x = np.mgrid[-1:1:n * 1j, -1:1:n * 1j, -1:1:n * 1j]
    return (1.0 / np.sqrt(x * x + y * y + z * z + 0.05)
            + 0.5 / np.sqrt((x - 0.5) ** 2 + (y + 0.3) ** 2 + z * z + 0.02)).astype(np.float32)


def test_scale_invariance_through_spacing():
    # The same array at spacing 1 and 10 under the same camera framing: equal
    # images under the scale-invariant integral, different under the standard.
    array = coulomb_like()
    tf = clrender.TransferFunction(colors=[(0, (0.2, 0.4, 1)), (1, (1, 0.3, 0.1))],
                                   attenuation=[(0, 0), (0.3, 2), (1, 6)],
                                   isosurfaces=[(3.0, 0.4, "#ff2600")])
    keys = dict(azimuth=30, elevation=20, size=(32, 32))
    small = clrender.render(array, tf, spacing=(1, 1, 1), **keys)
    large = clrender.render(array, tf, spacing=(10, 10, 10), **keys)
    assert small[..., 3].max() > 0.3
    np.testing.assert_allclose(small, large, atol=2e-5)
    small_std = clrender.render(array, tf, spacing=(1, 1, 1), integral="standard", **keys)
    large_std = clrender.render(array, tf, spacing=(10, 10, 10), integral="standard", **keys)
    assert np.abs(small_std - large_std).max() > 0.05
    # spacing_scale is the same operation as multiplying the spacing.
    scaled = clrender.render(array, tf, spacing=(1, 1, 1), spacing_scale=10, integral="standard",
                             **keys)
    np.testing.assert_array_equal(scaled, large_std)
