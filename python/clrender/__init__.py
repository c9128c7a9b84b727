"""clrender: scale-invariant volume rendering (Kraus 2005) on OpenCL.

    import numpy as np, clrender
    z, y, x = np.mgrid[-1:1:64j, -1:1:64j, -1:1:64j]
    image = clrender.render(np.sqrt(x*x + y*y + z*z), iso=[(0.6, 0.5, "#ff8800")],
                            azimuth=30, size=(256, 256))
    clrender.save_image("ball.png", image)

Every keyword of render() is a key of the scene format (docs/scene_format.md),
the CLI's long flag with '_' for '-' (--spacing-scale is spacing_scale): the
names, defaults and help come from the library's key table, so every CLI
option is reachable and a new one appears here by itself. The API reference
is docs/python.md.
"""

import difflib as _difflib
import inspect as _inspect
import json as _json
import os as _os
import tempfile as _tempfile

import numpy as _np

from . import _clrender
from ._clrender import BuildError, DeviceError, Error, InputError, Volume

__all__ = [
    "render", "render_scene", "read_volume", "save_image", "devices", "presets",
    "scene_keys", "ranks", "Renderer", "TransferFunction", "Image", "Volume",
    "Error", "InputError", "DeviceError", "BuildError",
]

__version__ = _clrender.__version__


class _Key:
    """One key of the scene format, as Python sees it."""

    def __init__(self, name, kind, help_text, value_type, default_text):
        self.name = name                  # the scene key, "spacing-scale"
        self.python = name.replace("-", "_")  # the keyword, "spacing_scale"
        self.kind = kind                  # value, list, vector3, switch
        self.help = help_text
        self.value_type = value_type      # FLOAT, INT, TEXT or ""
        self.default_text = default_text  # a default Scene's value, as text


_KEYS = [_Key(*k) for k in _clrender.scene_keys()]
_BY_PYTHON = {k.python: k for k in _KEYS}

# Keywords whose Python form the key table cannot say: the image size as a
# (width, height) pair, and `output`, which render() writes only when given.
_SIZE, _OUTPUT = "size", "output"


def scene_keys():
    """The scene format's keys: [(keyword, scene key, kind, help)], in its order."""
    return [(k.python, k.name, k.kind, k.help) for k in _KEYS]


# --- Python values to the keys' text form ---------------------------------------

def _is_number(v):
    return isinstance(v, (int, float, _np.integer, _np.floating)) and not isinstance(v, (bool, _np.bool_))


def _number(v):
    if isinstance(v, (int, _np.integer)):
        return str(int(v))
    return repr(float(v))  # the shortest text that reads back to the same double


def _part(v):
    if isinstance(v, (str, _os.PathLike)):
        return _os.fspath(v)
    if _is_number(v):
        return _number(v)
    if isinstance(v, (tuple, list, _np.ndarray)):
        return ",".join(_part(p) for p in v)
    raise TypeError(f"cannot use {type(v).__name__} {v!r} here")


def _item(v):
    """One value: a flat sequence of numbers is R,G,B or X,Y,Z; another
    sequence is the ':'-separated parts of the text form ("VALUE:OPACITY:COLOR")."""
    if isinstance(v, (tuple, list, _np.ndarray)):
        if all(_is_number(p) for p in v):
            return ",".join(_number(p) for p in v)
        return ":".join(_part(p) for p in v)
    return _part(v)


def _is_list_of_items(value):
    """A list key's value: a sequence of items, or one item given alone (a
    string, or a sequence with a number in it or both strings and
    sequences: (0.5, 0.4, "#ff8800"), ((0, 0, 1), "#ffffff"))."""
    if isinstance(value, (str, _os.PathLike)):
        return False
    parts = list(value)
    if any(_is_number(p) for p in parts):
        return False
    strings = any(isinstance(p, (str, _os.PathLike)) for p in parts)
    sequences = any(isinstance(p, (tuple, list, _np.ndarray)) for p in parts)
    return not (strings and sequences)


def _reset(key):
    """The texts that set `key` back to a default Scene's value (None: none do)."""
    if key.kind == "list":
        return []
    if key.kind == "switch":
        return ["false"]
    if key.default_text == "":
        if key.kind == "vector3":
            return None
        if key.value_type == "INT":
            return ["0"]
    return [key.default_text]


def _texts(key, value):
    label = key.python
    if value is None:
        return _reset(key)
    try:
        if key.kind == "switch":
            if not isinstance(value, (bool, _np.bool_)):
                raise TypeError(f"{label}: expects True or False, got {value!r}")
            return ["true" if value else "false"]
        if key.kind == "list":
            return [_item(v) for v in value] if _is_list_of_items(value) else [_item(value)]
        if key.kind == "vector3":
            if isinstance(value, str):
                return [value]
            return [_part(p) for p in value]
        if key.python == _SIZE and isinstance(value, (tuple, list)):
            if len(value) != 2:
                raise ValueError(f"size: expects (width, height), got {value!r}")
            return ["x".join(_part(p) for p in value)]
        return [_item(value)]
    except TypeError as e:
        if str(e).startswith(label + ":"):
            raise
        raise TypeError(f"{label}: {e}") from None


def _unknown(name, where):
    close = _difflib.get_close_matches(name, list(_BY_PYTHON) + ["volume", "tf", "spacing", "origin"], 1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    return TypeError(f"{where}() got an unexpected keyword argument '{name}'{hint}")


def _values(keys, where):
    """[(scene key, texts)] from keyword arguments."""
    values = []
    for name, value in keys.items():
        key = _BY_PYTHON.get(name)
        if key is None or name in ("volume", "tf"):
            raise _unknown(name, where)
        texts = _texts(key, value)
        if texts is not None:
            values.append((key.name, texts))
    return values


# --- Transfer functions ------------------------------------------------------------

def presets():
    """The built-in transfer functions: {name: description}."""
    return dict(_clrender.builtin_presets())


class TransferFunction:
    """A transfer function from points, in the JSON format of
    docs/transfer_function_format.md (validated by the library).

    colors:      [(x, color)], color (r, g, b) in [0, 1] or "#rrggbb"
    attenuation: [(x, tau)]
    isosurfaces: [(value, opacity, color)], value in data units
    domain:      (lo, hi) in data units; None: the volume's value range
    positions:   "normalized" (x in [0, 1] of the domain) or "data"
    """

    def __init__(self, colors, attenuation, isosurfaces=(), domain=None, positions="normalized"):
        def color(c):
            return c if isinstance(c, str) else [float(v) for v in c]

        doc = {}
        if domain is not None:
            doc["domain"] = [float(domain[0]), float(domain[1])]
        doc["positions"] = positions
        doc["colors"] = [{"x": float(x), "rgb": color(c)} for x, c in colors]
        doc["attenuation"] = [{"x": float(x), "tau": float(t)} for x, t in attenuation]
        if isosurfaces:
            doc["isosurfaces"] = [{"value": float(v), "opacity": float(a), "color": color(c)}
                                  for v, a, c in isosurfaces]
        self._json = _json.dumps(doc)
        _clrender.check_transfer_function(self._json, "TransferFunction")

    @classmethod
    def from_dict(cls, doc):
        """One from a dict in the JSON format (or a ParaView preset list)."""
        tf = cls.__new__(cls)
        tf._json = _json.dumps(doc)
        _clrender.check_transfer_function(tf._json, "TransferFunction")
        return tf

    def to_dict(self):
        return _json.loads(self._json)

    def __repr__(self):
        return f"clrender.TransferFunction.from_dict({self._json})"


def _tf_values(tf):
    """The keys `tf` sets: a file, the JSON inline, or a preset (the other cleared)."""
    if tf is None:
        return []
    if isinstance(tf, TransferFunction):
        return [("tf-preset", [""]), ("tf", [tf._json])]
    if isinstance(tf, (dict, list)):
        return [("tf-preset", [""]), ("tf", [_json.dumps(tf)])]
    if isinstance(tf, (str, _os.PathLike)):
        text = _os.fspath(tf)
        if text in presets() and not _os.path.exists(text):
            return [("tf", [""]), ("tf-preset", [text])]
        return [("tf-preset", [""]), ("tf", [text])]
    raise TypeError(f"tf: expects a path, a preset name, a dict or a clrender.TransferFunction, "
                    f"got {type(tf).__name__}")


# --- Volumes ---------------------------------------------------------------------------

def _volume_of(volume, spacing, origin):
    """(a Volume or None, [scene values]) for render's `volume` argument."""
    if isinstance(volume, (str, _os.PathLike)):
        if spacing is not None or origin is not None:
            raise InputError("spacing, origin: only for arrays (a file has its own; raw files: "
                             "raw_spacing; any volume: spacing_scale)")
        return None, [("volume", [_os.fspath(volume)])]
    if isinstance(volume, Volume):
        if spacing is not None or origin is not None:
            raise InputError("spacing, origin: a clrender.Volume has its own")
        return volume, []
    if isinstance(volume, _np.ndarray) or hasattr(volume, "__array__"):
        array = _np.asarray(volume)
        return Volume(array, (1, 1, 1) if spacing is None else tuple(spacing),
                      (0, 0, 0) if origin is None else tuple(origin)), []
    raise TypeError(f"volume: expects a numpy array [z, y, x], a path, 'builtin:NAME[:N]' or a "
                    f"clrender.Volume, got {type(volume).__name__}")


def read_volume(path, **raw_options):
    """A volume file (.nrrd, .nhdr, .nii, .nii.gz, .mhd, .mha; headerless raw
    with raw_dims, raw_type, raw_endian, raw_spacing) or builtin:NAME[:N],
    as a clrender.Volume: .array (no copy, [z, y, x], read-only), .spacing,
    .origin (x, y, z), .dtype, .value_range. spacing_scale scales it."""
    for name in raw_options:
        if not (name.startswith("raw_") or name == "spacing_scale") or name not in _BY_PYTHON:
            raise _unknown(name, "read_volume")
    scene = _clrender.Scene()
    scene.apply([("volume", [_os.fspath(path)])] + _values(raw_options, "read_volume"))
    return Volume._load(scene)


# --- Images --------------------------------------------------------------------------------

class Image(_np.ndarray):
    """A rendered image: float32 (height, width, 4), linear premultiplied RGBA,
    row 0 at the top. A numpy array (use it as one) that also carries
    .scene (the scene that made it, a dict), .stats (the render's costs),
    .value (blend max/min/average: the data value per pixel, else None) and
    .depth (camera-space depth where the opacity reaches depth_threshold,
    +inf where it never does; None for the slice view), and
    shows itself in Jupyter (_repr_png_: 8-bit sRGB as save_image writes it,
    over the scene's background if it has one)."""

    def __array_finalize__(self, obj):
        self.scene = getattr(obj, "scene", None)
        self.stats = getattr(obj, "stats", None)
        self.value = getattr(obj, "value", None)
        self.depth = getattr(obj, "depth", None)

    def __array_wrap__(self, out, context=None, *args):
        # Arithmetic and reductions make other pixels: a plain array (or
        # scalar), without the scene that save_image would record.
        out = _np.asarray(out)
        return out[()] if out.ndim == 0 else out

    def _repr_png_(self):
        if self.ndim != 3 or self.shape[2] != 4:
            return None
        with _tempfile.TemporaryDirectory() as folder:
            path = _os.path.join(folder, "image.png")
            save_image(path, self)
            with open(path, "rb") as f:
                return f.read()


def _image(rgba, planes, stats, scene_json):
    image = rgba.view(Image)
    image.scene = _json.loads(scene_json)
    image.stats = stats
    image.value = planes.get("value")
    image.depth = planes.get("depth")
    return image


def save_image(path, image, background=None):
    """Writes `image` ((height, width, 4) linear premultiplied float RGBA, row 0
    at the top) by extension: .png (8-bit sRGB, straight alpha, or composited
    over `background` (r, g, b[, a]), by default the image's scene's), .exr,
    .tif (32-bit float; EXR also the image's depth as channel Z and the
    blend modes' value channel).
    A clrender.Image records its scene in the file, as the CLI does, so
    `clrender --scene FILE` renders it again."""
    scene = getattr(image, "scene", None)
    if background is None and scene and scene.get("background"):
        background = [float(c) for c in str(scene["background"]).split(",")]
    rgba = _np.asarray(image)
    if rgba.dtype.kind not in "fiub":
        raise TypeError(f"image: expects real numbers, got {rgba.dtype}")
    planes = {name: getattr(image, name, None) for name in ("value", "depth")}
    _clrender.write_image(_os.fspath(path), rgba, planes, background,
                          _json.dumps(scene, separators=(",", ":")) if scene else "")


# --- Rendering ---------------------------------------------------------------------------------

def ranks():
    """(rank, ranks) of this process: under `mpirun -np N python3 script.py`
    (N > 1) every render is sort-last over the N ranks, each holding its part
    of the volume; rank 0 gets the image and the others None. (0, 1) alone."""
    return _clrender.ranks()


def devices():
    """Every OpenCL device: [{platform, name, type, version, compute_units, ...}]."""
    return _clrender.list_devices()


class Renderer:
    """Keeps a scene's volume and tables on the device between frames.

        r = clrender.Renderer(volume, tf, size=(256, 256))
        for a in range(0, 360, 10):
            frames.append(r.render(azimuth=a))   # one kernel launch each

    render(**keys) renders with those keys changed for that frame only;
    set(...) changes the renderer's own scene. The volume is loaded and
    uploaded, and the transfer function loaded, only when the keys that
    decide them change (or set() is given them again): turning the camera
    or changing settings costs one launch, a new transfer function a table
    build. stats counts what happened. One frame at a time: threads that
    share a Renderer take turns; give each thread its own to render in
    parallel.
    """

    def __init__(self, volume=None, tf=None, *, spacing=None, origin=None, **keys):
        self._scene = _clrender.Scene()
        self._core = _clrender.SceneRenderer()
        self._last = None
        self.set(volume, tf, spacing=spacing, origin=origin, **keys)

    @classmethod
    def _from_scene(cls, scene):
        r = cls.__new__(cls)
        r._scene = scene
        r._core = _clrender.SceneRenderer()
        r._last = None
        return r

    def set(self, volume=None, tf=None, *, spacing=None, origin=None, **keys):
        """Changes the renderer's scene: a new volume (array, path, builtin or
        clrender.Volume), transfer function or any keys (None resets a key to
        its default)."""
        for name, value in keys.items():
            key = _BY_PYTHON.get(name)
            if value is None and key and _reset(key) is None and self._scene.value_text(key.name):
                # No key turns an explicit camera back into an orbit.
                raise InputError(f"{name}: cannot be unset once set (make a new Renderer)")
        values = _values(keys, "set")
        given = None
        if volume is not None:
            given, volume_values = _volume_of(volume, spacing, origin)
            values = volume_values + values
        elif spacing is not None or origin is not None:
            raise InputError("spacing, origin: give them with the volume")
        values += _tf_values(tf)
        scene = self._scene.copy()
        scene.apply(values)
        self._scene = scene
        if volume is not None:
            self._core.set_volume(given)
        if tf is not None:
            self._core.reload_transfer_function()
        return self

    @property
    def scene(self):
        """The renderer's scene as a dict of the scene format."""
        return _json.loads(self._scene.to_json())

    @property
    def volume(self):
        """The volume last rendered (a clrender.Volume), or None."""
        return self._core.volume()

    @property
    def stats(self):
        """Counts since the renderer was made (volume_loads, volume_uploads,
        transfer_function_loads, transfer_function_sets, device_opens,
        table_builds, renders), the device, and the last
        frame's kernel_ms, samples, table_ms, table_rebuilt, voxel_layout,
        wall_ms."""
        out = dict(self._core.counters())
        out["device"] = self._core.device()
        if self._last:
            out.update(self._last)
        return out

    def render(self, **keys):
        """An Image of the scene with `keys` changed for this frame (tf
        included; a new volume is set()). With slice=AXIS[:POSITION] the slice
        view; with turntable=N a list of N frames; with frames=N, N more
        timed renders (stats['timed_kernel_ms'], ['timed_wall_ms']); with
        output=PATH the image is also written (as the CLI does, with its
        scene; not with turntable)."""
        output = keys.pop(_OUTPUT, None)
        for name in ("volume", "spacing", "origin"):
            if name in keys:
                raise TypeError(f"render(): {name} is the renderer's; change it with set()")
        values = _tf_values(keys.pop("tf", None)) + _values(keys, "render")
        scene = self._scene
        if values:
            scene = scene.copy()
            scene.apply(values)
        if output is not None:
            if scene.value_text("turntable") not in ("", "0"):
                raise InputError("output: not with turntable (write the frames with save_image)")
            scene = scene.copy()
            scene.apply([("output", [_os.fspath(output)])])
        rendered = self._core.render(scene)
        if rendered is None:
            # Under mpirun this rank helped render; rank 0 has the image.
            self._core.take_timings()
            return None
        frames = [_image(*f) for f in rendered]
        self._last = dict(frames[-1].stats)
        kernel_ms, wall_ms = self._core.take_timings()
        if kernel_ms:
            self._last["timed_kernel_ms"] = kernel_ms
            self._last["timed_wall_ms"] = wall_ms
            frames[-1].stats = dict(self._last)
        if scene.value_text("turntable") not in ("", "0"):
            return frames
        image = frames[0]
        if output is not None:
            save_image(output, image)
        return image


def render(volume, tf=None, *, spacing=None, origin=None, **keys):
    return Renderer(volume, tf, spacing=spacing, origin=origin).render(**keys)


def render_scene(scene, **keys):
    """The image of a scene: a path to a scene file (or an image that records
    one), or a dict in the scene format (relative paths relative to the
    working directory); `keys` override it as flags override --scene. A scene's
    own `output` is not written; output=PATH is."""
    if isinstance(scene, dict):
        parsed = _clrender.Scene.parse(_json.dumps(scene), "scene", "")
    elif isinstance(scene, (str, _os.PathLike)):
        parsed = _clrender.Scene.read(_os.fspath(scene))
    else:
        raise TypeError(f"scene: expects a path or a dict, got {type(scene).__name__}")
    return Renderer._from_scene(parsed).render(**keys)


# --- Signatures and help from the key table -----------------------------------------------------

def _default(key):
    """A key's default as a Python value, for signatures and help."""
    text = key.default_text
    if key.python == _OUTPUT or (text == "" and key.kind != "switch"):
        return () if key.kind == "list" else None
    if key.kind == "switch":
        return False
    if key.python == _SIZE:
        return tuple(int(v) for v in text.split("x"))
    if key.value_type in ("INT", "FLOAT") and key.kind == "value":
        number = float(text)
        return int(number) if number.is_integer() else number
    return text


def _keyword_parameters(skip=()):
    P = _inspect.Parameter
    return [P(k.python, P.KEYWORD_ONLY, default=_default(k))
            for k in _KEYS if k.python not in skip]


def _keys_help():
    lines = []
    for k in _KEYS:
        if k.python in ("volume", "tf"):
            continue
        lines.append(f"    {k.python} = {_default(k)!r}: {k.help}")
    return "\n".join(lines)


_P = _inspect.Parameter
render.__signature__ = _inspect.Signature(
    [_P("volume", _P.POSITIONAL_OR_KEYWORD), _P("tf", _P.POSITIONAL_OR_KEYWORD, default=None),
     _P("spacing", _P.KEYWORD_ONLY, default=None), _P("origin", _P.KEYWORD_ONLY, default=None)]
    + _keyword_parameters(skip=("volume", "tf")))
render.__doc__ = f"""Renders a volume; returns a clrender.Image, float32 (height, width, 4),
linear premultiplied RGBA, row 0 at the top (as the CLI's EXR files).

volume: a numpy array indexed [z, y, x] (x fastest; any order or strides;
    uint8, int16, uint16, float32 used in place when C-contiguous, other real
    types converted to float32), a file path, "builtin:NAME[:N]", or a
    clrender.Volume (read_volume).
tf: a transfer-function file, a dict in its JSON format, a preset name
    (presets()) or a clrender.TransferFunction; None: the default for the volume.
spacing, origin: (x, y, z) of an array volume; (1, 1, 1) and (0, 0, 0).

Every other keyword is a scene key (docs/scene_format.md), the CLI flag with
'_' for '-'. Numbers, strings, tuples: size=(width, height) or "WxH",
iso=[(value, opacity, color)] with color (r, g, b) or "#rrggbb" (or
"VALUE:OPACITY:COLOR"), eye=(x, y, z), light=[(dx, dy, dz)] or
[((dx, dy, dz), "#rrggbb", intensity, "world")]. With slice=... the slice
view, turntable=N a list of frames, output=PATH also writes the image. Bad
input raises clrender.InputError (a ValueError) or TypeError, device failures
clrender.DeviceError (a RuntimeError).

Keys and their defaults:
{_keys_help()}
"""
render_scene.__signature__ = _inspect.Signature(
    [_P("scene", _P.POSITIONAL_OR_KEYWORD)] + _keyword_parameters(skip=("volume", "tf")))
