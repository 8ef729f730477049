"""Configuration objects as plain data: dicts, TOML files, readable reprs and pickling.

The configuration classes of `rac._core` (``Scenario``, ``ControllerConfig``,
``Path``, ``SensorModel``, ``ArmParameters``, ``UnstructuredTerms``, ``Disturbance``,
``PayloadEvent`` and whatever else exposes read-write fields) are C++ structs. This
module reads and writes them through their fields, so that

- ``to_dict(obj)`` / ``from_dict(cls, d)`` round-trip exactly (floats are kept to the
  last bit; enums by name; arrays as lists);
- ``save_scenario(sc, "my.toml")`` / ``load_scenario("my.toml")`` round-trip a scenario
  through a TOML file, which ``rac simulate --config my.toml`` runs;
- ``repr(obj)`` lists the fields that differ from the class defaults, e.g.
  ``ControllerConfig(alpha=75.0, K=[200.0, 100.0], ...)``;
- the objects pickle (``__reduce__`` rebuilds them from ``to_dict``), so they travel to
  worker processes.

Unknown keys in a dict or file raise ``ValueError`` naming the key with its full path
(``controller.alfa``); the values are checked by the C++ ``validate()``.
"""

from __future__ import annotations

import enum
import math
import sys
from pathlib import Path as _FsPath
from typing import Any

import numpy as np

from . import _core

#: Version of the TOML/dict layout written by `save_scenario`.
FORMAT_VERSION = 1


def _fields(cls) -> list[str]:
    """Read-write data fields of a binding class, in definition order."""
    names: list[str] = []
    for klass in reversed(cls.__mro__):
        for name, attr in vars(klass).items():
            if name.startswith("_") or not isinstance(attr, property) or attr.fset is None:
                continue
            if name not in names:
                names.append(name)
    return names


def _is_config(obj) -> bool:
    return type(obj).__module__ == _core.__name__ and bool(_fields(type(obj))) and not isinstance(obj, enum.Enum) \
        and not hasattr(type(obj), "__members__")


def _plain(v):
    if hasattr(type(v), "__members__") and hasattr(v, "name"):  # pybind11 enum
        return v.name
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    if _is_config(v):
        return to_dict(v)
    return v


def to_dict(obj) -> dict:
    """Every read-write field of a configuration object, as plain Python data."""
    return {name: _plain(getattr(obj, name)) for name in _fields(type(obj))}


def _assign(obj, d: dict, where: str) -> None:
    fields = _fields(type(obj))
    for key, value in d.items():
        path = f"{where}.{key}" if where else key
        if key not in fields:
            raise ValueError(f"unknown field '{path}' for {type(obj).__name__}; fields are {', '.join(fields)}")
        current = getattr(obj, key)
        if isinstance(value, dict):
            if not _is_config(current):
                raise ValueError(f"field '{path}' is not a table (got a table for a {type(current).__name__})")
            _assign(current, value, path)
            value = current
        elif hasattr(type(current), "__members__"):  # enum by name
            members = type(current).__members__
            if not isinstance(value, str) or value not in members:
                raise ValueError(f"field '{path}' must be one of {', '.join(members)}, got {value!r}")
            value = members[value]
        elif isinstance(current, np.ndarray):
            value = np.asarray(value, dtype=float)
        try:
            setattr(obj, key, value)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"field '{path}': {exc}") from None


def from_dict(cls, d: dict, where: str = ""):
    """A ``cls()`` with the fields of ``d`` (as written by `to_dict`) assigned."""
    obj = cls()
    _assign(obj, d, where)
    return obj


def _rebuild(class_name: str, d: dict):
    return from_dict(getattr(_core, class_name), d)


def _short(v) -> str:
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(_short(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k}: {_short(x)}" for k, x in v.items()) + "}"
    return repr(v)


def _diff(d: dict, ref: dict) -> dict:
    out = {}
    for k, v in d.items():
        r = ref.get(k)
        if isinstance(v, dict) and isinstance(r, dict):
            sub = _diff(v, r)
            if sub:
                out[k] = sub
        elif v != r and not (isinstance(v, float) and isinstance(r, float) and math.isnan(v) and math.isnan(r)):
            out[k] = v
    return out


def _value_repr(v) -> str:
    if isinstance(v, list) and len(v) > 2 and all(isinstance(r, list) and len(r) == len(v) for r in v):
        diag = [v[i][i] for i in range(len(v))]
        if all(v[i][j] == 0 for i in range(len(v)) for j in range(len(v)) if i != j):
            return f"diag({_short(diag)})"
    return _short(v)


def config_repr(obj) -> str:
    """``ClassName(field=value, ...)`` listing the fields that differ from ``ClassName()``;
    nested configuration objects are shown the same way."""
    cls = type(obj)
    try:
        ref = cls()
    except Exception:  # a class without a default constructor: list everything
        ref = None
    parts = []
    for name in _fields(cls):
        v = getattr(obj, name)
        r = getattr(ref, name) if ref is not None else None
        if _is_config(v):
            if ref is None or to_dict(v) != to_dict(r):
                parts.append(f"{name}={config_repr(v)}")
            continue
        pv, pr = _plain(v), _plain(r) if ref is not None else None
        if ref is None or _diff({"x": pv}, {"x": pr}):
            parts.append(f"{name}={_value_repr(pv)}")
    return f"{cls.__name__}(" + ", ".join(parts) + ")"


def _install() -> None:
    """Attach __repr__ and __reduce__ to the configuration classes that lack them."""
    for name in dir(_core):
        cls = getattr(_core, name)
        if not isinstance(cls, type) or hasattr(cls, "__members__") or not _fields(cls):
            continue
        if name in ("Controller", "Plant", "ControlOutput"):
            continue  # objects with state, not configurations
        try:
            cls()
        except Exception:
            continue
        if "__repr__" not in vars(cls):
            cls.__repr__ = config_repr
        if "__getstate__" not in vars(cls) and "__reduce__" not in vars(cls) and "__setstate__" not in vars(cls):
            cls.__reduce__ = lambda self, _n=name: (_rebuild, (_n, to_dict(self)))
        if "__eq__" not in vars(cls):
            cls.__eq__ = lambda a, b: type(a) is type(b) and to_dict(a) == to_dict(b)
            cls.__hash__ = None


_install()


def _scenario_default_start() -> None:
    """``rac.Scenario()`` starts where the paper's scenario does: at rest, with the task
    error e(0) = (45, 26) mm on its (default) path, elbow up (docs/errata.md, A7 and C10).
    The C++ default, q = 0, is a singular configuration (q2 = 0) from which the default
    gains diverge within 0.1 s. An explicit ``q0=`` keyword wins."""
    cls = _core.Scenario
    if getattr(cls, "_rac_default_start", False):
        return
    original = cls.__init__

    def __init__(self, *args, **kwargs):
        original(self, *args, **kwargs)
        if "q0" not in kwargs and not args:
            try:
                self.q0 = _core.initial_state_for_error(self.arm, self.path)
            except ValueError:  # a path out of reach: keep the C++ default
                pass

    __init__.__doc__ = (original.__doc__ or "") + "\n\n" + (_scenario_default_start.__doc__ or "")
    cls.__init__ = __init__
    cls._rac_default_start = True


_scenario_default_start()


# ---- TOML -----------------------------------------------------------------------------------

def _toml_key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() else '"' + k.replace('"', '\\"') + '"'


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)  # shortest repr that round-trips
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):  # an inline table (inside an array: an arm description's joints)
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def dumps_toml(d: dict, _prefix: str = "") -> str:
    """A nested dict of scalars, strings, lists and dicts as TOML text."""
    lines = [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            name = f"{_prefix}.{_toml_key(k)}" if _prefix else _toml_key(k)
            lines += ["", f"[{name}]", dumps_toml(v, name).rstrip("\n")]
    return "\n".join(lines).strip("\n") + "\n"


def loads_toml(text: str) -> dict:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python 3.9, 3.10
        import tomli as tomllib
    return tomllib.loads(text)


def scenario_to_dict(sc: "_core.Scenario", name: str = "") -> dict:
    """The file layout: ``format``, ``rac_version``, optional ``name`` and the ``[scenario]`` table."""
    from ._version import __version__

    d: dict[str, Any] = {"format": FORMAT_VERSION, "rac_version": __version__}
    if name:
        d["name"] = name
    d["scenario"] = to_dict(sc)
    return d


def scenario_from_dict(d: dict, source: str = "scenario", base_dir=None) -> tuple[Any, str]:
    """Inverse of `scenario_to_dict`: (validated Scenario, name). ValueError names a bad key.
    A ``[scenario]`` table with ``kind = "arm"`` is a scenario on an N-joint arm
    (:class:`rac.arm_scenario.ArmScenario`; a URDF path in it is relative to `base_dir`)."""
    if not isinstance(d, dict) or "scenario" not in d or not isinstance(d["scenario"], dict):
        raise ValueError(f"{source}: no [scenario] table (write one with `rac scenarios --toml NAME`)")
    extra = set(d) - {"format", "rac_version", "name", "scenario"}
    if extra:
        raise ValueError(f"{source}: unknown top-level key '{sorted(extra)[0]}'")
    fmt = d.get("format", FORMAT_VERSION)
    if not isinstance(fmt, int) or fmt > FORMAT_VERSION or fmt < 1:
        raise ValueError(f"{source}: format {fmt!r} is not supported (this rac reads format <= {FORMAT_VERSION})")
    name = d.get("name", "")
    if not isinstance(name, str):
        raise ValueError(f"{source}: 'name' must be a string, got {name!r}")
    if d["scenario"].get("kind") == "arm":
        from .arm_scenario import ArmScenario

        try:
            sc = ArmScenario.from_dict({k: v for k, v in d["scenario"].items()}, name, base_dir).validate()
        except (ValueError, TypeError) as exc:
            raise ValueError(f"{source}: {exc}") from None
        return sc, name
    sc = from_dict(_core.Scenario, d["scenario"], "scenario")
    try:
        sc.validate()
    except ValueError as exc:
        raise ValueError(f"{source}: {exc}") from None
    return sc, name


def save_scenario(sc, path, name: str = "") -> _FsPath:
    """Write ``sc`` (a ``rac.Scenario`` of either arm) as a TOML file that `load_scenario`
    (and ``rac simulate --config``) reads back bit for bit; a URDF path is written relative
    to the file's folder. TypeError for anything that is not a scenario (a name: use
    ``rac.save_scenario(rac.scenario(name), path)``)."""
    from .arm_scenario import ArmScenario

    p = _FsPath(path)
    if isinstance(sc, ArmScenario):
        from ._version import __version__

        sc.validate()
        d = {"format": FORMAT_VERSION, "rac_version": __version__}
        if name or sc.name:
            d["name"] = name or sc.name
        d["scenario"] = sc.to_dict(base_dir=p.parent)
        head = (f"# rac scenario on an N-joint arm. Run it with `rac simulate --config {p.name}`;\n"
                "# units: SI (m, kg, s, rad, N m). Unknown keys are an error.\n")
        _write_atomic(p, head + dumps_toml(d))
        return p
    if not isinstance(sc, _core.Scenario):
        hint = f" (a name: rac.save_scenario(rac.scenario({sc!r}), path))" if isinstance(sc, str) else ""
        raise TypeError(f"save_scenario takes a rac.Scenario, got {type(sc).__name__}{hint}")
    head = ("# rac scenario: every field of rac.Scenario. Run it with `rac simulate --config "
            f"{p.name}`;\n# units: SI (m, kg, s, rad, N m). Unknown keys are an error.\n")
    _write_atomic(p, head + dumps_toml(scenario_to_dict(sc, name)))
    return p


def _write_atomic(p: _FsPath, text: str) -> None:
    """Write to a temporary name beside `p`, then rename: an interrupted write leaves the old file."""
    import os
    import tempfile

    fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=str(p.parent) if str(p.parent) else ".")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, p)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def load_scenario(path) -> "_core.Scenario":
    """Read a scenario written by `save_scenario` (or by hand); ValueError names a bad key."""
    return load_scenario_named(path)[0]


def load_scenario_named(path) -> tuple["_core.Scenario", str]:
    """(Scenario, name) from a TOML file."""
    p = _FsPath(path)
    try:
        text = p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"cannot read scenario file '{p}': {exc}") from None
    try:
        d = loads_toml(text)
    except Exception as exc:  # tomllib.TOMLDecodeError
        raise ValueError(f"{p}: not valid TOML ({exc})") from None
    return scenario_from_dict(d, str(p), base_dir=p.parent)
