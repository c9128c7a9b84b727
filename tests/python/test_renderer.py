"""clrender.Renderer keeps the uploaded volume and tables between frames."""
import numpy as np
import pytest

import clrender
from conftest import assert_same_image


def blob(n=20):
    z, y, x = np.mgrid[-1:1:n * 1j, -1:1:n * 1j, -1:1:n * 1j]
    # Off centre and elongated: turning the camera changes the picture.
    return np.exp(-3 * ((x - 0.3) ** 2 + 2 * y * y + 0.5 * z * z)).astype(np.float32)


def test_a_camera_change_costs_one_launch_and_a_transfer_function_change_no_upload():
    r = clrender.Renderer(blob(), iso=[(0.5, 0.5, "#ff8800")], size=(24, 24))
    first = r.render()
    s = r.stats
    assert (s["volume_uploads"], s["volume_loads"], s["transfer_function_sets"],
            s["table_builds"], s["renders"]) == (1, 1, 1, 1, 1)
    turned = r.render(azimuth=40, elevation=10, zoom=1.3)
    s = r.stats
    assert (s["volume_uploads"], s["table_builds"], s["renders"]) == (1, 1, 2)
    assert s["table_rebuilt"] is False
    assert not np.array_equal(turned, first)
    # A new transfer function: handed over and its table built; the volume stays.
    r.set(tf=clrender.TransferFunction(colors=[(0, (1, 1, 1))], attenuation=[(0, 0), (1, 5)]))
    r.render()
    s = r.stats
    assert (s["volume_uploads"], s["transfer_function_sets"], s["table_builds"]) == (1, 2, 2)
    assert s["table_rebuilt"] is True
    # The step does not touch the scale-invariant table.
    r.render(step=0.25)
    assert r.stats["table_builds"] == 2
    # A new volume is uploaded.
    r.set(blob(16))
    r.render()
    assert r.stats["volume_uploads"] == 2


def test_frames_of_a_renderer_equal_one_shot_renders():
    iso = [(0.4, 0.5, "#3366ff")]
    r = clrender.Renderer(blob(), iso=iso, size=(20, 16))
    for a in (0, 90, 200):
        assert_same_image(r.render(azimuth=a), clrender.render(blob(), iso=iso, azimuth=a,
                                                               size=(20, 16)), f"azimuth {a}")


def test_keys_of_render_are_for_one_frame_and_set_keeps_them():
    r = clrender.Renderer(blob(), iso=[(0.5, 0.5, "#ffffff")], size=(16, 16))
    base = r.render()
    r.render(azimuth=90)
    assert_same_image(r.render(), base, "after a one-frame change")
    assert r.scene["azimuth"] == 0
    r.set(azimuth=90)
    assert r.scene["azimuth"] == 90
    turned = r.render()
    assert not np.array_equal(turned, base)
    r.set(azimuth=None)  # back to the default
    assert_same_image(r.render(), base, "reset")
    # A per-frame transfer function, then the renderer's own again.
    r.render(tf="mri")
    assert_same_image(r.render(), base, "after a one-frame transfer function")
    with pytest.raises(TypeError):
        r.render(volume=blob())
    r.set(eye=(3, 0, 0), look_at=(0, 0, 0))
    with pytest.raises(clrender.InputError):
        r.set(eye=None)


def test_an_array_changed_in_place_is_taken_when_set_again():
    a = blob()
    r = clrender.Renderer(a, iso=[(0.5, 0.5, "#ffffff")], size=(16, 16))
    before = r.render()
    a[:, :, : a.shape[2] // 2] = 0  # the caller's own array, changed
    r.set(a)
    after = r.render()
    assert r.stats["volume_uploads"] == 2
    assert not np.array_equal(before, after)
    assert_same_image(after, clrender.render(a.copy(), iso=[(0.5, 0.5, "#ffffff")], size=(16, 16)),
                      "after set()")


def test_the_device_and_the_volume():
    r = clrender.Renderer("builtin:sphere:24", size=(8, 8))
    r.render()
    assert r.stats["device"]
    v = r.volume
    assert isinstance(v, clrender.Volume) and v.shape == (24, 24, 24) and v.field == "sphere"


def test_several_devices_give_the_one_device_image():
    """Device fission (sub_devices) and a device list render sort-last
    (docs/scaling.md) and give the one-device image."""
    one = clrender.Renderer("builtin:coulomb:32", size=(40, 72), azimuth=30)
    expected = one.render()
    for keys in ({"sub_devices": 2}, {"device": ","}):
        r = clrender.Renderer("builtin:coulomb:32", size=(40, 72), azimuth=30, **keys)
        got = r.render()
        assert ", " in r.stats["device"], keys
        assert np.abs(np.asarray(got, np.float64) - np.asarray(expected, np.float64)).max() <= 1e-5, keys


def test_the_blocked_voxel_layout_and_prefetching_give_the_same_image():
    """voxel_layout="blocked" and prefetch_distance (docs/api.md,
    "Locality") change where and when voxels are read, never the image."""
    a = blob(37)
    keys = dict(size=(24, 20), azimuth=40, elevation=20, iso=[(0.5, 0.5, "#ffffff")])
    linear = clrender.Renderer(a, prefetch_distance=0, **keys)
    expected = linear.render()
    assert linear.stats["voxel_layout"] == "linear"
    blocked = clrender.Renderer(a, voxel_layout="blocked", prefetch_distance=4, **keys)
    got = blocked.render()
    assert blocked.stats["voxel_layout"] == "blocked"
    assert np.array_equal(np.asarray(got), np.asarray(expected))
