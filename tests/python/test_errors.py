"""Bad input raises the documented exception with a one-line message."""
import subprocess
import sys

import numpy as np
import pytest

import clrender


def one_line(excinfo, *words):
    text = str(excinfo.value)
    assert "\n" not in text, text
    for w in words:
        assert w in text, text
    return text


def small():
    return np.arange(4 * 4 * 4, dtype=np.float32).reshape(4, 4, 4)


def test_the_exception_types():
    assert issubclass(clrender.InputError, ValueError)
    assert issubclass(clrender.InputError, clrender.Error)
    assert issubclass(clrender.DeviceError, RuntimeError)
    assert issubclass(clrender.BuildError, clrender.DeviceError)


@pytest.mark.parametrize("array, error, words", [
    (np.zeros((4, 4, 4), np.complex64), TypeError, ["complex"]),
    (np.empty((4, 4, 4), object), TypeError, ["object"]),
    (np.zeros((4, 4, 4), "U3"), TypeError, ["<U3"]),
    (np.zeros((0, 4, 4), np.float32), clrender.InputError, ["empty", "(0, 4, 4)"]),
    (np.zeros((4, 4), np.float32), clrender.InputError, ["3 axes", "(4, 4)"]),
    (np.zeros((4, 1, 4), np.float32), clrender.InputError, ["at least 2 voxels"]),
])
def test_arrays_that_are_refused(array, error, words):
    with pytest.raises(error) as e:
        clrender.render(array, size=(8, 8))
    one_line(e, *words)


def test_non_finite_voxels_are_named():
    a = small()
    a[1, 2, 3] = np.nan
    with pytest.raises(clrender.InputError) as e:
        clrender.render(a, size=(8, 8))
    one_line(e, "x 3, y 2, z 1", "not finite")
    big = np.full((4, 4, 4), 1e300)  # float64 beyond float32: infinite once converted
    with pytest.raises(clrender.InputError) as e, np.errstate(over="ignore"):
        clrender.render(big)
    one_line(e, "not finite")


def test_bad_keywords_and_values():
    with pytest.raises(TypeError) as e:
        clrender.render(small(), azimut=30)
    one_line(e, "azimut", "azimuth")
    with pytest.raises(clrender.InputError) as e:
        clrender.render(small(), azimuth="west")
    one_line(e, "azimuth", "west")
    with pytest.raises(clrender.InputError) as e:
        clrender.render(small(), integral="magic")
    one_line(e, "magic")
    with pytest.raises(clrender.InputError) as e:
        clrender.render(small(), iso=[(1, 1.5, "#ffffff")])
    one_line(e, "opacity", "1.5")
    with pytest.raises(clrender.InputError) as e:
        clrender.render(small(), size=(0, 10))
    one_line(e, "size")
    with pytest.raises(ValueError):
        clrender.render(small(), size=(1, 2, 3))
    with pytest.raises(TypeError) as e:
        clrender.render(small(), no_empty_space_skipping="yes")
    one_line(e, "True or False")
    with pytest.raises(TypeError) as e:
        clrender.render(small(), azimuth=object())
    one_line(e, "azimuth")
    with pytest.raises(clrender.InputError) as e:
        clrender.render(small(), shading="phong", blend="max")
    one_line(e, "blend")


def test_bad_files_and_transfer_functions(tmp_path):
    with pytest.raises(clrender.InputError) as e:
        clrender.render(str(tmp_path / "missing.nrrd"))
    one_line(e, "missing.nrrd")
    with pytest.raises(clrender.InputError) as e:
        clrender.render(small(), tf=str(tmp_path / "missing.json"))
    one_line(e, "missing.json")
    with pytest.raises(clrender.InputError) as e:
        clrender.render(small(), tf={"colors": [[0, 1, 1, 1]], "atenuation": [[0, 1]]})
    one_line(e, "atenuation")
    with pytest.raises(clrender.InputError) as e:
        clrender.TransferFunction(colors=[(0, (2, 0, 0))], attenuation=[(0, 1)])
    one_line(e, "colors[0]")
    with pytest.raises(clrender.InputError) as e:
        clrender.render("builtin:nothing")
    one_line(e, "nothing")
    with pytest.raises(TypeError):
        clrender.render(small(), tf=3)
    with pytest.raises(TypeError):
        clrender.render(42)
    with pytest.raises(clrender.InputError) as e:
        clrender.render("builtin:sphere:8", spacing=(2, 2, 2))
    one_line(e, "spacing")
    with pytest.raises(clrender.InputError) as e:
        clrender.render(small(), spacing=(1, 0, 1))
    one_line(e, "spacing")
    with pytest.raises(clrender.InputError):
        clrender.render_scene({"azimuth": 1, "nonsense": 2})
    with pytest.raises(clrender.InputError) as e:
        clrender.save_image(tmp_path / "x.bmp", np.zeros((4, 4, 4), np.float32))
    one_line(e, "bmp")
    with pytest.raises(clrender.InputError):
        clrender.save_image(tmp_path / "x.png", np.zeros((4, 4, 3), np.float32))


def test_a_device_that_does_not_exist_is_a_device_error():
    with pytest.raises(clrender.DeviceError) as e:
        clrender.render(small(), device="no-such-device-anywhere", size=(8, 8))
    assert isinstance(e.value, RuntimeError)
    one_line(e, "no-such-device-anywhere")
    with pytest.raises(clrender.InputError) as e:
        clrender.render(small(), device_type="toaster", size=(8, 8))
    one_line(e, "toaster")


def test_nothing_brings_the_interpreter_down():
    # The same bad inputs in a fresh interpreter, which must exit normally.
    code = """
import numpy as np, clrender
bad = [lambda: clrender.render(np.zeros((4, 4, 4), complex)),
       lambda: clrender.render(np.zeros((0, 0, 0))),
       lambda: clrender.render(np.zeros((3, 3, 3)), device='nope'),
       lambda: clrender.render('builtin:sphere:1'),
       lambda: clrender.save_image('/nonexistent/x.png', np.zeros((2, 2, 4), np.float32)),
       lambda: clrender.Renderer().render(size=(-1, 3))]
for f in bad:
    try:
        f()
    except (TypeError, ValueError, RuntimeError) as e:
        print(type(e).__name__)
print('done')
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split()[-1] == "done" and len(r.stdout.split()) == 7, r.stdout
