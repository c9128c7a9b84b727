"""read_volume, save_image, Image, TransferFunction, scenes, slices, turntables."""
import json
import os

import numpy as np
import pytest

import clrender
from conftest import GALLERY, assert_same_image, read_exr, run_cli


def test_read_volume_shares_the_volume_memory_and_renders_as_the_file(cli, tmp_path):
    v = clrender.read_volume("builtin:marschner-lobb:24")
    assert v.shape == (24, 24, 24) and v.dtype == "float32" and v.field == "marschner-lobb"
    a = v.array
    assert a.base is v and not a.flags.writeable and not a.flags.owndata
    assert np.shares_memory(a, v.array)
    assert v.value_range == pytest.approx((float(a.min()), float(a.max())))
    # A raw file through the raw keys, with its spacing.
    data = (np.arange(5 * 6 * 7) % 17).astype(np.int16).reshape(5, 6, 7)
    raw = tmp_path / "v.raw"
    data.byteswap().tofile(raw)
    r = clrender.read_volume(raw, raw_dims=(7, 6, 5), raw_type="int16", raw_endian="big",
                             raw_spacing=(1, 2, 3), spacing_scale=2)
    np.testing.assert_array_equal(r.array, data)
    assert r.spacing == (2, 4, 6) and r.dims == (7, 6, 5)
    with pytest.raises(TypeError):
        clrender.read_volume(raw, azimuth=3)
    # A Volume renders as its file does, and as its array does.
    keys = dict(iso=[(8, 0.5, "#ff8800")], size=(16, 12), azimuth=30)
    from_file = clrender.render(str(raw), raw_dims=(7, 6, 5), raw_type="int16", raw_endian="big",
                                raw_spacing=(1, 2, 3), spacing_scale=2, **keys)
    assert_same_image(clrender.render(r, **keys), from_file, "Volume")
    assert_same_image(clrender.render(r.array, spacing=r.spacing, **keys), from_file, "its array")


def test_images_are_arrays_that_show_themselves_and_save(tmp_path):
    image = clrender.render("builtin:sphere:24", iso=[(0.5, 0.6, "#ff8800")], size=(20, 10),
                            background=(0.1, 0.2, 0.3))
    assert isinstance(image, np.ndarray) and isinstance(image, clrender.Image)
    assert image.shape == (10, 20, 4) and image.dtype == np.float32
    assert image.scene["size"] == "20x10" and image.scene["volume"] == "builtin:sphere:24"
    assert image.stats["samples"] > 0 and image.value is None
    # Arithmetic gives plain arrays: other pixels, not the scene's.
    assert type(image * 2) is np.ndarray and type(image.sum(axis=0)) is np.ndarray
    assert isinstance(image.max(), np.float32)
    assert image[2:, 3:].scene == image.scene  # a view keeps them
    png = image._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert image[:, :, 3]._repr_png_() is None  # not an image any more
    # EXR keeps the floats; the scene goes into the metadata.
    clrender.save_image(tmp_path / "a.exr", image)
    back, _, depth = read_exr(tmp_path / "a.exr", with_depth=True)
    assert_same_image(back, image, "EXR round trip")
    assert image.depth.shape == (10, 20) and np.isfinite(image.depth).any()
    np.testing.assert_array_equal(depth, image.depth)
    import OpenImageIO as oiio
    spec = oiio.ImageInput.open(str(tmp_path / "a.exr")).spec()
    assert json.loads(spec.getattribute("clrender:scene"))["size"] == "20x10"
    # A plain array saves too; PNG over the scene's background is opaque.
    clrender.save_image(tmp_path / "plain.tif", np.zeros((3, 5, 4)))
    clrender.save_image(tmp_path / "b.png", image)
    assert oiio.ImageInput.open(str(tmp_path / "b.png")).read_image()[..., 3].min() == 1.0


def test_the_blend_modes_give_their_values():
    # The ramp s = (x + 1) / 2 seen along x: every ray's maximum is 1.
    image = clrender.render("builtin:ramp:16", blend="max", size=(12, 12), azimuth=90,
                            projection="orthographic")
    assert image.value.shape == (12, 12)
    hit = ~np.isnan(image.value)
    assert hit.sum() > 20
    np.testing.assert_allclose(image.value[hit], 1.0, atol=1e-5)


def test_transfer_functions_from_points_dicts_presets_and_files(tmp_path):
    points = dict(colors=[(0, (0.2, 0.4, 1)), (1, "#ff3300")], attenuation=[(0, 0), (1, 4)],
                  isosurfaces=[(0.5, 0.3, "#ffffff")], domain=(0, 1))
    tf = clrender.TransferFunction(**points)
    doc = tf.to_dict()
    path = tmp_path / "tf.json"
    path.write_text(json.dumps(doc))
    keys = dict(size=(16, 16), azimuth=20)
    a = clrender.render("builtin:sphere:24", tf, **keys)
    assert_same_image(clrender.render("builtin:sphere:24", doc, **keys), a, "dict")
    assert_same_image(clrender.render("builtin:sphere:24", str(path), **keys), a, "file")
    assert_same_image(clrender.render("builtin:sphere:24", clrender.TransferFunction.from_dict(doc),
                                      **keys), a, "from_dict")
    assert "mri" in clrender.presets()
    preset = clrender.render("builtin:sphere:24", "mri", **keys)
    assert_same_image(clrender.render("builtin:sphere:24", tf_preset="mri", **keys), preset, "preset")
    assert not np.array_equal(preset, a)
    # iso adds to the function's own isosurfaces, as the flag does.
    more = clrender.render("builtin:sphere:24", tf, iso=[(0.8, 0.5, (0, 1, 0))], **keys)
    assert not np.array_equal(more, a)


def test_render_scene_from_a_dict_and_a_path(tmp_path):
    scene = {"volume": "builtin:hydrogen:32", "iso": ["0.05:0.4:#ff8800"], "size": "18x12",
             "azimuth": 30, "output": str(tmp_path / "not_written.png")}
    image = clrender.render_scene(scene)
    assert image.shape == (12, 18, 4)
    assert not (tmp_path / "not_written.png").exists()
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(scene))
    assert_same_image(clrender.render_scene(path), image, "scene file")
    turned = clrender.render_scene(path, azimuth=60, output=tmp_path / "written.png")
    assert (tmp_path / "written.png").exists() and not np.array_equal(turned, image)
    assert_same_image(clrender.render_scene(tmp_path / "written.png"), turned,
                      "the scene an image records")


def test_slices_turntables_and_timed_frames():
    s = clrender.render("builtin:coulomb:32", slice="z:0.5", isolines=8, size=(20, 20))
    assert s.shape == (20, 20, 4) and s[..., 3].min() == 1.0  # opaque
    frames = clrender.render("builtin:sphere:16", iso=[(0.5, 0.5, "#ffffff")], turntable=4,
                             size=(10, 10), eye=(3, 0.5, 0), look_at=(0, 0, 0))
    assert isinstance(frames, list) and len(frames) == 4
    assert frames[1].scene["eye"] != frames[0].scene["eye"]
    assert_same_image(frames[2], clrender.render_scene(frames[2].scene), "a turntable frame")
    timed = clrender.render("builtin:sphere:16", frames=3, size=(10, 10))
    assert len(timed.stats["timed_kernel_ms"]) == 3 and len(timed.stats["timed_wall_ms"]) == 3
    with pytest.raises(clrender.InputError):
        clrender.render("builtin:sphere:16", turntable=3, output="x.png")


def test_devices_keys_and_signature():
    devices = clrender.devices()
    assert devices and {"name", "platform", "type", "version"} <= devices[0].keys()
    keys = {k[0] for k in clrender.scene_keys()}
    assert {"spacing_scale", "look_at", "no_empty_space_skipping", "tf_preset"} <= keys
    assert "spacing_scale" in clrender.render.__doc__
    assert clrender.__version__


def test_the_readme_example_runs(tmp_path, monkeypatch):
    # The README's Python section, as written, and its picture's example.
    from conftest import SOURCE_DIR
    text = open(os.path.join(SOURCE_DIR, "README.md")).read()
    section = text[text.index("\n## Python\n"):]
    code = section[section.index("```python\n") + 10:section.index("```\n", 10)]
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "blobs.png").exists()
    import subprocess
    import sys
    r = subprocess.run([sys.executable, os.path.join(SOURCE_DIR, "examples/python/render_volume.py"),
                        str(tmp_path / "example.png")], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    import OpenImageIO as oiio
    readme = oiio.ImageInput.open(str(tmp_path / "blobs.png")).read_image()
    example = oiio.ImageInput.open(str(tmp_path / "example.png")).read_image()
    np.testing.assert_array_equal(readme, example)
