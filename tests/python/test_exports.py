"""The package's namespace: its public names are exactly __all__ (plus dunders), and none is
a module (its own imports are private: clrender.json, clrender.np, clrender.os were public)."""
import types

import clrender


def _public(module):
    """dir(module) less dunders and private (_name) names."""
    return {n for n in dir(module) if not n.startswith("_")}


def test_public_names_are_exactly_all():
    assert len(clrender.__all__) == len(set(clrender.__all__)), "a name twice in __all__"
    public = _public(clrender)
    assert public == set(clrender.__all__), (
        f"public but not in __all__: {sorted(public - set(clrender.__all__))}; "
        f"in __all__ but missing: {sorted(set(clrender.__all__) - public)}")


def test_no_module_is_exported():
    for name in dir(clrender):
        if name.startswith("_"):
            continue
        assert not isinstance(getattr(clrender, name), types.ModuleType), f"clrender.{name}"
    for name in ("json", "np", "numpy", "os", "difflib", "inspect", "tempfile", "threading"):
        assert not hasattr(clrender, name), f"clrender.{name} is exported"


def test_star_import_gives_all():
    names = {}
    exec("from clrender import *", names)
    assert set(names) - {"__builtins__"} == set(clrender.__all__)
