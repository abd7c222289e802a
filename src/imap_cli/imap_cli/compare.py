"""Field-aware comparison of a recorded reply with a new one (`imap bag reissue`).

Not byte equality: what a reply means is compared, within tolerances.
- positions (geometry_msgs Point / Vector3, a pose's position) within POSITION (1 mm); orientations
  (Quaternion) within ANGLE (0.5 deg of rotation between them); joint values within POSITION (1 mm
  or, in radians, 0.06 deg: inside both);
- qualities (fields named quality* or penalty) within RELATIVE (1e-6, relative); other numbers
  within RELATIVE too, or exactly when integers;
- a path (trajectory_msgs/JointTrajectory) by its joints, its end states and its length (within
  PATH_LENGTH, 1%), not its waypoints nor its timing;
- times are ignored (builtin_interfaces Time and Duration, fields named *seconds*, headers' stamps),
  and the numbers inside a `detail` text (it reports counts and times: the counts are compared in
  their own fields);
- sequences by their length, then element by element; `success`, `exception` and every other
  text or flag exactly.
"""
from __future__ import annotations

import math
import re

import numpy as np

POSITION = 1e-3          # m
ANGLE = math.radians(0.5)
RELATIVE = 1e-6
PATH_LENGTH = 0.01       # relative
NUMBER = re.compile(r"[-+]?\d+(\.\d+)?(e[-+]?\d+)?")


def differences(old, new, field: str = "") -> list[str]:
    """The differences beyond tolerance between two messages (or values) of the same type, each as
    'field: old -> new'; [] when they mean the same."""
    kind = _kind(old)
    if kind == "ignored":
        return []
    if kind == "vector":
        a, b = _vec(old, ("x", "y", "z")), _vec(new, ("x", "y", "z"))
        return [] if np.linalg.norm(a - b) <= POSITION else [f"{field}: {_fmt(a)} -> {_fmt(b)} "
                                                              f"({1000 * np.linalg.norm(a - b):.2f} mm)"]
    if kind == "quaternion":
        a, b = _vec(old, ("x", "y", "z", "w")), _vec(new, ("x", "y", "z", "w"))
        angle = 2 * math.acos(min(1.0, abs(float(a @ b)) / max(np.linalg.norm(a) * np.linalg.norm(b), 1e-12)))
        return [] if angle <= ANGLE else [f"{field}: turned by {math.degrees(angle):.2f} deg"]
    if kind == "trajectory":
        return _trajectory(old, new, field)
    if kind == "message":
        out = []
        for name in old.get_fields_and_field_types():
            if "seconds" in name:
                continue
            out += differences(getattr(old, name), getattr(new, name), f"{field}.{name}" if field else name)
        return out
    if kind == "sequence":
        if len(old) != len(new):
            return [f"{field}: {len(old)} -> {len(new)} elements"]
        if _numbers(old) and _numbers(new):
            return _floats(np.asarray(old, float), np.asarray(new, float), field)
        out = []
        for k, (a, b) in enumerate(zip(old, new)):
            out += differences(a, b, f"{field}[{k}]")
        return out
    if kind == "text":
        if field.rsplit(".", 1)[-1] == "detail":
            old, new = NUMBER.sub("#", old), NUMBER.sub("#", new)
        return [] if old == new else [f"{field}: {old!r} -> {new!r}"]
    if kind == "float":
        return _floats(np.array([old], float), np.array([new], float), field)
    return [] if old == new else [f"{field}: {old!r} -> {new!r}"]


def _kind(value) -> str:
    name = type(value).__name__
    module = type(value).__module__
    if module.startswith("builtin_interfaces") or name in ("Time", "Duration"):
        return "ignored"
    if name in ("Point", "Vector3", "Point32") and module.startswith("geometry_msgs"):
        return "vector"
    if name == "Quaternion" and module.startswith("geometry_msgs"):
        return "quaternion"
    if name == "JointTrajectory" and module.startswith("trajectory_msgs"):
        return "trajectory"
    if hasattr(value, "get_fields_and_field_types"):
        return "message"
    if isinstance(value, str):
        return "text"
    if isinstance(value, float):
        return "float"
    if isinstance(value, (list, tuple, np.ndarray)) or type(value).__name__ == "array":
        return "sequence"
    return "exact"


def _numbers(seq) -> bool:
    return isinstance(seq, np.ndarray) or type(seq).__name__ == "array" or \
        (isinstance(seq, (list, tuple)) and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in seq))


def _floats(a: np.ndarray, b: np.ndarray, field: str) -> list[str]:
    """Numbers: joint values (a JointState's, a trajectory's) within POSITION; the others relative."""
    leaf = field.rsplit(".", 1)[-1].split("[")[0]
    if np.issubdtype(a.dtype, np.integer) and np.issubdtype(b.dtype, np.integer):
        bad = a != b
    elif leaf in ("position", "positions", "velocity", "velocities"):
        bad = np.abs(a - b) > POSITION
    else:
        bad = np.abs(a - b) > RELATIVE * np.maximum(np.abs(a), np.abs(b)) + 1e-12
    bad |= np.isnan(a) != np.isnan(b)
    if not bad.any():
        return []
    k = int(np.flatnonzero(bad)[0])
    where = f"{field}[{k}]" if len(a) > 1 else field
    more = f" (and {int(bad.sum()) - 1} more)" if bad.sum() > 1 else ""
    return [f"{where}: {a[k]:.9g} -> {b[k]:.9g}{more}"]


def _trajectory(old, new, field: str) -> list[str]:
    """A path: its joints, end states and length; not its waypoints or timing."""
    if list(old.joint_names) != list(new.joint_names):
        return [f"{field}.joint_names: {list(old.joint_names)} -> {list(new.joint_names)}"]
    a, b = _states(old), _states(new)
    if len(a) == 0 or len(b) == 0:
        return [] if len(a) == len(b) else [f"{field}: {len(a)} -> {len(b)} points"]
    out = []
    for end, k in (("start", 0), ("end", -1)):
        gap = np.abs(a[k] - b[k])
        if gap.max() > POSITION:
            out.append(f"{field} {end}: {old.joint_names[int(gap.argmax())]} {a[k][gap.argmax()]:.4f} -> "
                       f"{b[k][gap.argmax()]:.4f}")
    la, lb = _length(a), _length(b)
    if abs(la - lb) > PATH_LENGTH * max(la, lb, 1e-9):
        out.append(f"{field} length: {la:.4f} -> {lb:.4f} ({100 * (lb - la) / max(la, 1e-9):+.1f}%)")
    return out


def _states(traj) -> np.ndarray:
    return np.array([list(p.positions) for p in traj.points], float).reshape(len(traj.points), len(traj.joint_names))


def _length(states: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(states, axis=0), axis=1).sum()) if len(states) > 1 else 0.0


def _vec(msg, names) -> np.ndarray:
    return np.array([getattr(msg, n) for n in names], float)


def _fmt(v) -> str:
    return "(" + ", ".join(f"{x:.4f}" for x in v) + ")"
