"""The agents a scene file places besides its first robot (thesis 2.4's hand-over): more robots,
by instance name, and a human.

    robots:                      # the second robot's qarm/xarm/fingm instances are qarm2/xarm2/fingm2
      qarm2: {end_effector: gripper3, base: [x, y, theta], arm: [j1, ..., j6]}
    human: {pose: [x, y, theta]}   # a standing human (imap_robots.human), facing theta
"""
from __future__ import annotations

import re

from .errors import ObjmodError

INSTANCE = re.compile(r"^[a-z][a-z0-9_]{0,31}$")


def robots(doc, path: str, robot) -> dict:
    """{instance: RobotStart} of the `robots` mapping (`robot`: scene_file's parser of one)."""
    r = doc.get("robots") or {}
    if not isinstance(r, dict) or not all(isinstance(k, str) and INSTANCE.match(k) for k in r):
        raise ObjmodError("objmod::bad_scene", f"{path}: robots maps instance names (e.g. qarm2) to robots")
    return {k: robot(v, path, f"{path}: robots.{k}") for k, v in r.items()}


def human(doc, path: str, numbers) -> tuple | None:
    """The human's (x, y, theta), None if the scene has none (`numbers`: scene_file's checker)."""
    h = doc.get("human")
    if h is None:
        return None
    if not isinstance(h, dict) or set(h) != {"pose"}:
        raise ObjmodError("objmod::bad_scene", f"{path}: human is {{pose: [x, y, theta]}}")
    return tuple(numbers(f"{path}: human", "pose", h["pose"], 3))
