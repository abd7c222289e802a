"""The control task's finiteness check of a request: which float fields hold NaN or infinity.

A request may carry a 16k-face mesh (`geometry_msgs/Point[]`): walking every field of every
element in Python dominated the kit's validation (issue 17). The check is made by column instead:
each message type's float fields are found once from `get_fields_and_field_types` (types without
any float field at any depth, e.g. `shape_msgs/MeshTriangle`, are skipped whole); a sequence of
messages is checked one field at a time over all its elements (one list comprehension, one
`numpy.isfinite`); float arrays (`float64[]`, numpy- or array.array-backed) in one numpy call.
Paths are built only for the values found bad.
"""
from __future__ import annotations

import functools
import importlib

import numpy as np

FLOATS = ("float", "double")
MAX_NAMED = 20  # bad fields named at most (a mesh full of NaN would name every vertex)


def _base(ftype: str) -> tuple[str, bool]:
    """'sequence<double, 3>' -> ('double', True); 'double[3]' -> ('double', True); 'double' -> (.., False)."""
    if ftype.startswith("sequence<"):
        return ftype[len("sequence<"):].split(",")[0].rstrip(">").strip(), True
    if ftype.endswith("]"):
        return ftype.split("[")[0], True
    return ftype, False


def _message_class(name: str):
    pkg, _, typ = name.partition("/")
    if "/" in typ:  # pkg/msg/Type
        typ = typ.split("/")[-1]
    return getattr(importlib.import_module(f"{pkg}.msg"), typ)


@functools.lru_cache(maxsize=None)
def _plan(cls) -> tuple:
    """(field, kind, sub-class) for the fields of `cls` that can hold a float, at any depth.

    kind: 'float' (a scalar), 'floats' (an array), 'msg' (a message), 'msgs' (a sequence of them)."""
    plan = []
    for name, ftype in cls.get_fields_and_field_types().items():
        base, many = _base(ftype)
        if base in FLOATS:
            plan.append((name, "floats" if many else "float", None))
        elif "/" in base:
            sub = _message_class(base)
            if _plan(sub):
                plan.append((name, "msgs" if many else "msg", sub))
    return tuple(plan)


@functools.lru_cache(maxsize=None)
def _column(name: str):
    """`items -> [m.<name> for m in items]`, compiled once per field name: a literal attribute
    access is about twice as fast as getattr(m, name) on rosidl messages."""
    if not name.isidentifier():
        raise ValueError(f"not a field name: {name!r}")
    return eval(f"lambda items: [m.{name} for m in items]")  # noqa: S307  (an identifier only)


def _bad(items: list, cls, where) -> list[str]:
    """Bad field paths among `items` (messages of `cls`); `where(k)` is item k's path prefix."""
    bad = []
    for name, kind, sub in _plan(cls):
        if kind == "float":
            values = np.array(_column(name)(items), dtype=float)
            bad += [f"{where(k)}{name}" for k in np.flatnonzero(~np.isfinite(values))]
        elif kind == "floats":
            arrays = _column(name)(items)
            values = np.concatenate([np.asarray(a, dtype=float).ravel() for a in arrays])
            wrong = np.flatnonzero(~np.isfinite(values))
            if len(wrong):
                ends = np.cumsum([len(a) for a in arrays])
                bad += [f"{where(k)}{name}" for k in np.unique(np.searchsorted(ends, wrong, side="right"))]
        elif kind == "msg":
            bad += _bad(_column(name)(items), sub,
                        lambda k, name=name: f"{where(k)}{name}.")
        else:
            seqs = _column(name)(items)
            flat = [x for seq in seqs for x in seq]
            if flat:
                starts = np.r_[0, np.cumsum([len(s) for s in seqs])]
                bad += _bad(flat, sub, lambda k, name=name, starts=starts: _element(where, name, starts, k))
        if len(bad) > MAX_NAMED:
            break
    return bad


def _element(where, name: str, starts, k: int) -> str:
    parent = int(np.searchsorted(starts, k, side="right")) - 1
    return f"{where(parent)}{name}[{k - starts[parent]}]."


def non_finite_fields(msg, prefix: str = "") -> list[str]:
    """Paths of the float fields (at any depth) that hold NaN or infinity, e.g.
    'mesh.vertices[12].x' (at most MAX_NAMED of them, then '...')."""
    bad = _bad([msg], type(msg), lambda k: prefix)
    return bad[:MAX_NAMED] + (["..."] if len(bad) > MAX_NAMED else [])
