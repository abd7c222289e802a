"""ObjMod's internal data (SDI): the object models by id and the objects attached to a robot's tool.

Every operation checks everything before it changes anything: a refusal leaves the world as it
was. An attached object follows the tool frame with the pose it had relative to the tool at the
moment it was attached (the grasp of thesis 2.3, Fig. 2.3: "attach in ObjMod"). Several robots may
hold one object (the two-hand hold of a hand-over, thesis 2.4): it follows the first that took it
(its leader) while it holds it, then the next.
"""
from __future__ import annotations

import numpy as np

from imap_core.poses import rotation_angle

from .errors import ObjmodError
from .model import Model

MOVE_TOLERANCE = (1e-4, 1e-3)  # m, rad: smaller motions of an attached object are not republished


class World:
    def __init__(self):
        self.models: dict[str, Model] = {}
        self.attached: dict[str, np.ndarray] = {}   # id -> object pose in its leader's tool frame (4x4)
        self.holders: dict[str, dict[str, np.ndarray]] = {}   # id -> {robot: pose in its tool}, leader first

    def get(self, id: str) -> Model:
        if id not in self.models:
            raise ObjmodError("objmod::unknown_object", f"no object {id!r} (known: {sorted(self.models)})")
        return self.models[id]

    def _not_attached(self, id: str, doing: str):
        if id in self.attached:
            raise ObjmodError("objmod::attached", f"{id!r} is attached to the tool: detach it before {doing}")

    def load(self, model: Model) -> None:
        """Add a model, or replace the one of that id."""
        self._not_attached(model.id, "replacing it")
        self.models[model.id] = model

    def replace(self, models: list[Model]) -> None:
        """A new world (a scene): refused while an object is attached."""
        if self.attached:
            raise ObjmodError("objmod::attached", f"{sorted(self.attached)} attached to the tool: "
                              "detach before loading a scene")
        self.models = {m.id: m for m in models}

    def set_pose(self, id: str, pose) -> None:
        model = self.get(id)
        self._not_attached(id, "moving it")
        self.models[id] = model.moved(pose)

    def attach(self, id: str, tool_pose, robot: str = "qarm") -> np.ndarray:
        """Fix the object to `robot`'s tool where it is now; returns its pose in the tool frame.
        Held by another robot already: both hold it (it keeps following the first).
        `tool_pose` None: the robot's state is not known (yet)."""
        model = self.get(id)
        if model.fixed:
            raise ObjmodError("objmod::fixed", f"{id!r} is part of the scene (furniture): it cannot be attached")
        if robot in self.holders.get(id, {}):
            raise ObjmodError("objmod::attached", f"{id!r} is attached to {robot}'s tool: detach it before "
                              "attaching it again")
        if tool_pose is None:
            raise ObjmodError("objmod::no_robot_state", f"nothing received on the {robot} state poster yet")
        offset = np.linalg.inv(np.asarray(tool_pose, float)) @ model.pose
        self.holders.setdefault(id, {})[robot] = offset
        self.attached.setdefault(id, offset)
        return offset

    def detach(self, id: str, pose=None, robot: str = "") -> np.ndarray:
        """`robot` lets go (""; every robot holding it): the object stays where it is (or goes to `pose`),
        or follows the robot still holding it; returns its pose."""
        model = self.get(id)
        held = self.holders.get(id, {})
        if not held or (robot and robot not in held):
            by = f" (held by {', '.join(held)})" if held else ""
            whose = f"{robot}'s" if robot else "a"
            raise ObjmodError("objmod::not_attached", f"{id!r} is not attached to {whose} tool{by}")
        for r in ([robot] if robot else list(held)):
            del held[r]
        if held:
            self.attached[id] = next(iter(held.values()))
        else:
            del self.attached[id], self.holders[id]
        if pose is not None:
            model = self.models[id] = model.moved(pose)
        return model.pose

    def leader(self, id: str) -> str:
        """The robot whose tool the object follows ("" if none holds it)."""
        return next(iter(self.holders.get(id, {})), "")

    def follow(self, tool_pose, robot: str | None = None) -> list[str]:
        """Move the objects `robot` leads (None: every attached object) with its tool; the ids that moved
        (beyond MOVE_TOLERANCE)."""
        moved = []
        for id, offset in self.attached.items():
            if robot is not None and self.leader(id) != robot:
                continue
            pose = np.asarray(tool_pose, float) @ offset
            if _moved(self.models[id].pose, pose):
                self.models[id] = self.models[id].moved(pose)
                moved.append(id)
        return moved


def _moved(a, b) -> bool:
    return bool(np.linalg.norm(a[:3, 3] - b[:3, 3]) > MOVE_TOLERANCE[0] or rotation_angle(a, b) > MOVE_TOLERANCE[1])
