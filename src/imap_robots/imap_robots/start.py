"""A robot instance's (or the human's) start pose from a scene file (objmod_node.scene_file's `robot` for the first
robot, `robots.<instance>` for the others), read without loading the scene's meshes: qarm starts
there. ObjMod validates the whole file when it loads the scene."""
from __future__ import annotations

import os

import numpy as np
import yaml


def _read(path: str) -> tuple[str, dict]:
    if not os.path.isabs(path) and not os.path.exists(path) and "IMAP_ROOT" in os.environ:
        path = os.path.join(os.environ["IMAP_ROOT"], path)   # as ObjMod finds it
    with open(path) as f:
        return path, yaml.safe_load(f) or {}


def human_start(path: str) -> np.ndarray:
    """The human's (x, y, theta) in the scene file (`human: {pose: [x, y, theta]}`); ValueError if absent."""
    path, doc = _read(path)
    pose = np.asarray((doc.get("human") or {}).get("pose", ()), float)
    if pose.shape != (3,) or not np.isfinite(pose).all():
        raise ValueError(f"{path}: no human: {{pose: [x, y, theta]}}")
    return pose


def scene_start(path: str, instance: str, first: str = "qarm") -> tuple[np.ndarray, np.ndarray | None]:
    """(base (x, y, theta), arm j1..j6 or None) of `instance` in the scene file; ValueError if absent."""
    path, doc = _read(path)
    spec = doc.get("robot") if instance == first else (doc.get("robots") or {}).get(instance)
    if not isinstance(spec, dict):
        raise ValueError(f"{path}: no robot {instance!r} (robot: the first, robots.<instance>: the others)")
    base = np.asarray(spec.get("base", (0.0, 0.0, 0.0)), float)
    arm = np.asarray(spec["arm"], float) if "arm" in spec else None
    if base.shape != (3,) or (arm is not None and arm.shape != (6,)):
        raise ValueError(f"{path}: {instance}: base is [x, y, theta], arm [j1..j6]")
    return base, arm
