"""ROS messages to and from plain dicts (YAML); the finiteness check of float fields is `finite.py`.

There is no rosidl_runtime_py in the wheels; this is the small part of it the CLI and the kit need.
"""
from __future__ import annotations

import array
import importlib

import numpy as np

from .finite import non_finite_fields  # noqa: F401  (the check lives in finite.py)


def import_type(name: str):
    """'pkg/srv/Type' or 'pkg/msg/Type' -> the Python class."""
    parts = name.split("/")
    if len(parts) != 3:
        raise ValueError(f"not an interface type name: {name!r}")
    return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])


def type_name(cls) -> str:
    """The class of a message/service -> 'pkg/msg/Type'."""
    mod = cls.__module__.split(".")
    return f"{mod[0]}/{mod[1]}/{cls.__name__}"


def _is_message(value) -> bool:
    return hasattr(value, "get_fields_and_field_types")


def to_dict(msg) -> dict:
    """A message -> nested dict of plain Python values (lists, floats, ints, str, bool)."""
    out = {}
    for name in msg.get_fields_and_field_types():
        out[name] = _to_plain(getattr(msg, name))
    return out


def _to_plain(value):
    if _is_message(value):
        return to_dict(value)
    if isinstance(value, (np.ndarray, array.array)):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_to_plain(v) for v in value]
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, np.generic):
        return value.item()
    return value


def from_dict(cls_or_msg, values: dict | None):
    """Build (or fill) a message from a nested dict; unknown fields raise ValueError."""
    msg = cls_or_msg() if isinstance(cls_or_msg, type) else cls_or_msg
    values = values or {}
    if not isinstance(values, dict):
        raise ValueError(f"{type(msg).__name__}: expected a mapping, got {values!r}")
    fields = msg.get_fields_and_field_types()
    for key, val in values.items():
        if key not in fields:
            raise ValueError(f"{type(msg).__name__} has no field {key!r} (fields: {', '.join(fields)})")
        current = getattr(msg, key)
        setattr(msg, key, _from_plain(current, fields[key], val, f"{type(msg).__name__}.{key}"))
    return msg


def _from_plain(current, ftype: str, val, where: str):
    if _is_message(current):
        return from_dict(type(current)(), val)
    if ftype.startswith("sequence<") or ftype.endswith("]"):
        if not isinstance(val, (list, tuple)):
            raise ValueError(f"{where}: expected a list, got {val!r}")
        inner = ftype[len("sequence<"):].split(",")[0].rstrip(">") if ftype.startswith("sequence<") \
            else ftype.split("[")[0]
        if "/" in inner:  # a sequence of messages
            cls = import_type(inner.replace("/", "/msg/", 1) if inner.count("/") == 1 else inner)
            return [from_dict(cls(), v) for v in val]
        return [_coerce(inner, v, where) for v in val]
    return _coerce(ftype, val, where)


def _coerce(ftype: str, val, where: str):
    try:
        if ftype in ("float", "double"):
            return float(val)
        if ftype == "boolean":
            if not isinstance(val, bool):
                raise ValueError
            return val
        if ftype.startswith(("int", "uint")) or ftype in ("octet", "byte", "char"):
            if isinstance(val, bool) or (isinstance(val, float) and not val.is_integer()):
                raise ValueError
            return int(val)
        if ftype.startswith(("string", "wstring")):
            return str(val)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: {val!r} is not a valid {ftype}") from None
    return val


def to_yaml(msg) -> str:
    """Block-style YAML as `ros2 topic echo` prints it, lists of numbers on one line."""
    import yaml

    class Dumper(yaml.SafeDumper):
        pass

    def represent_list(dumper, data):
        flow = all(not isinstance(v, (dict, list)) for v in data)
        return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)

    Dumper.add_representer(list, represent_list)
    return yaml.dump(to_dict(msg), Dumper=Dumper, sort_keys=False, default_flow_style=False,
                     width=100)


def from_yaml(cls, text: str):
    import yaml

    values = yaml.safe_load(text) if text and text.strip() else {}
    return from_dict(cls, values)

