"""The module renders the pixels the CLI renders for the same scene, bit for bit."""
import glob
import json
import os

import numpy as np
import pytest

import clrender
from conftest import GALLERY, assert_same_image, read_exr, run_cli

SIZE = "20x16"  # small, and not square: width and height stay apart


def gallery_scenes():
    return sorted(glob.glob(os.path.join(GALLERY, "fig*.json")))


def test_the_gallery_has_its_scenes():
    assert len(gallery_scenes()) >= 20


@pytest.mark.parametrize("scene", gallery_scenes(), ids=os.path.basename)
def test_every_gallery_scene_renders_as_the_cli_renders_it(cli, tmp_path, scene):
    exr = tmp_path / "cli.exr"
    run_cli(cli, "--scene", scene, "--size", SIZE, "-o", exr)
    expected, expected_value, expected_depth = read_exr(exr, with_depth=True)
    image = clrender.render_scene(scene, size=(20, 16))
    assert isinstance(image, np.ndarray) and image.dtype == np.float32
    assert image.shape == (16, 20, 4)
    assert_same_image(image, expected, os.path.basename(scene))
    if expected_value is not None:
        np.testing.assert_array_equal(image.value, expected_value)
    if expected_depth is not None:
        np.testing.assert_array_equal(image.depth, expected_depth)


def row_scenes():
    return sorted(glob.glob(os.path.join(GALLERY, "row*.json")))


@pytest.mark.parametrize("scene", row_scenes(), ids=os.path.basename)
def test_the_gallery_rows_on_a_real_scan_render_as_the_cli_renders_them(cli, tmp_path, scene):
    # MIP, MinIP of a cropped slab, a clipped and a cropped view of Colin27
    # (tools/fetch_sample_data.sh; CI fetches it).
    volume = json.load(open(scene))["volume"]
    if not os.path.exists(os.path.join(os.path.dirname(scene), volume)):
        pytest.skip(f"{volume} absent (bash tools/fetch_sample_data.sh)")
    exr = tmp_path / "cli.exr"
    run_cli(cli, "--scene", scene, "--size", SIZE, "-o", exr)
    expected, expected_value, expected_depth = read_exr(exr, with_depth=True)
    image = clrender.render_scene(scene, size=(20, 16))
    assert_same_image(image, expected, os.path.basename(scene))
    if expected_value is not None:
        np.testing.assert_array_equal(image.value, expected_value)
    np.testing.assert_array_equal(image.depth, expected_depth)


def test_keywords_mean_what_the_flags_mean(cli, tmp_path):
    # Tuples, colours, lights, a camera and switches through the keywords,
    # against the same flags on the command line.
    exr = tmp_path / "cli.exr"
    run_cli(cli, "--volume", "builtin:marschner-lobb:40", "--iso", "0.5:0.4:#ffaa33",
            "--iso", "0.3:0.2:0.1,0.5,1", "--shading", "phong", "--light", "0.3,0.4,1:#ffeedd:0.8",
            "--light", "0,0,-1:0.5:world", "--silhouette", "exact", "--step", "0.7",
            "--eye", "2,1.5,3", "--look-at", "0,0.1,0", "--up", "0,1,0", "--fov", "40",
            "--no-empty-space-skipping", "--termination", "1", "--size", "24x18", "-o", exr)
    expected, _ = read_exr(exr)
    image = clrender.render(
        "builtin:marschner-lobb:40", iso=[(0.5, 0.4, "#ffaa33"), (0.3, 0.2, (0.1, 0.5, 1))],
        shading="phong", light=[((0.3, 0.4, 1), "#ffeedd", 0.8), ((0, 0, -1), 0.5, "world")],
        silhouette="exact", step=0.7, eye=(2, 1.5, 3), look_at=(0, 0.1, 0), up=(0, 1, 0), fov=40,
        no_empty_space_skipping=True, termination=1, size=(24, 18))
    assert_same_image(image, expected, "keywords")
    # The text forms of the flags are accepted too.
    again = clrender.render(
        "builtin:marschner-lobb:40", iso=["0.5:0.4:#ffaa33", "0.3:0.2:0.1,0.5,1"],
        shading="phong", light=["0.3,0.4,1:#ffeedd:0.8", "0,0,-1:0.5:world"], silhouette="exact",
        step="0.7", eye="2,1.5,3", look_at="0,0.1,0", fov="40", no_empty_space_skipping=True,
        termination=1, size="24x18")
    assert_same_image(again, expected, "text forms")


def test_clipping_cropping_and_depth_keywords_mean_what_the_flags_mean(cli, tmp_path):
    # Keys added to the library after the module (issue 15) are keywords
    # without a change to the module.
    exr = tmp_path / "cli.exr"
    run_cli(cli, "--volume", "builtin:sphere:40", "--iso", "0.4:0.6:#ffaa33", "--iso",
            "0.8:0.5:#3366ff", "--clip", "1,0.2,0,0.1", "--clip", "0,0,-1,0.5",
            "--crop", "-0.8,0.9,-1,0.7,-1,1", "--depth-threshold", "0.3", "--azimuth", "40",
            "--size", "22x18", "-o", exr)
    expected, _, expected_depth = read_exr(exr, with_depth=True)
    image = clrender.render("builtin:sphere:40", iso=[(0.4, 0.6, "#ffaa33"), (0.8, 0.5, "#3366ff")],
                            clip=[(1, 0.2, 0, 0.1), (0, 0, -1, 0.5)],
                            crop=(-0.8, 0.9, -1, 0.7, -1, 1), depth_threshold=0.3, azimuth=40,
                            size=(22, 18))
    assert_same_image(image, expected, "clip and crop")
    assert expected_depth is not None and np.isfinite(expected_depth).any()
    np.testing.assert_array_equal(image.depth, expected_depth)
    unclipped = clrender.render("builtin:sphere:40", iso=[(0.4, 0.6, "#ffaa33")], azimuth=40,
                                size=(22, 18))
    assert not np.array_equal(unclipped, image)


def test_an_array_renders_as_the_same_voxels_read_from_a_raw_file(cli, tmp_path):
    # Anisotropic spacing and a non-cubic uint16 grid pin the conventions:
    # the array is [z, y, x], spacing and origin are (x, y, z), as --raw-dims
    # X,Y,Z and --raw-spacing SX,SY,SZ.
    rng = np.random.default_rng(7)
    nz, ny, nx = 6, 9, 13
    z, y, x = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    array = (1000 * np.sin(x / 3.0) * np.cos(y / 4.0) + 300 * z + 2000
             + rng.integers(0, 50, (nz, ny, nx))).astype(np.uint16)
    raw = tmp_path / "v.raw"
    array.tofile(raw)
    exr = tmp_path / "cli.exr"
    flags = ["--azimuth", "35", "--elevation", "25", "--iso", "2500:0.5:#33aaff",
             "--size", "22x17"]
    run_cli(cli, "--volume", raw, "--raw-dims", f"{nx},{ny},{nz}", "--raw-type", "uint16",
            "--raw-spacing", "0.5,1.25,3", *flags, "-o", exr)
    expected, _ = read_exr(exr)
    image = clrender.render(array, spacing=(0.5, 1.25, 3), azimuth=35, elevation=25,
                            iso=[(2500, 0.5, "#33aaff")], size=(22, 17))
    assert_same_image(image, expected, "array")
    assert image[..., 3].max() > 0.3  # something was rendered
    # The same file through raw keywords of the module.
    from_raw = clrender.render(str(raw), raw_dims=(nx, ny, nz), raw_type="uint16",
                               raw_spacing=(0.5, 1.25, 3), azimuth=35, elevation=25,
                               iso=[(2500, 0.5, "#33aaff")], size=(22, 17))
    assert_same_image(from_raw, expected, "raw keywords")


def test_every_cli_flag_is_a_keyword(cli):
    # The keywords come from the key table that makes the flags: every long
    # flag of --help but the command's own is a parameter of render().
    import inspect
    import re
    import subprocess
    text = subprocess.run([cli, "--help"], capture_output=True, text=True).stdout
    flags = set(re.findall(r"--([a-z][a-z0-9-]*)", text))
    own = {"help", "scene", "save-scene", "list-devices", "list-presets", "quiet"}
    parameters = inspect.signature(clrender.render).parameters
    missing = sorted(f for f in flags - own if f.replace("-", "_") not in parameters)
    assert not missing, f"flags without a keyword: {missing}"
    assert len(flags - own) >= 40
    assert parameters["size"].default == (512, 512)
    assert parameters["integral"].default == "scale-invariant"
    assert parameters["step"].default == 0.5
    assert parameters["azimuth"].default == 0


def test_an_image_records_its_scene_and_the_cli_renders_it_again(cli, tmp_path):
    image = clrender.render("builtin:sphere:32", iso=[(0.5, 0.6, "#ff8800")], azimuth=20,
                            size=(18, 14))
    path = tmp_path / "py.exr"
    clrender.save_image(path, image)
    exr = tmp_path / "again.exr"
    run_cli(cli, "--scene", path, "-o", exr)
    again, _ = read_exr(exr)
    assert_same_image(image, again, "the scene recorded by save_image")
