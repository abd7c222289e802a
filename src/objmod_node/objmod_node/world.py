"""ObjMod's internal data (SDI): the object models by id and the objects attached to the tool.

Every operation checks everything before it changes anything: a refusal leaves the world as it
was. An attached object follows the tool frame with the pose it had relative to the tool at the
moment it was attached (the grasp of thesis 2.3, Fig. 2.3: "attach in ObjMod").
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
        self.attached: dict[str, np.ndarray] = {}   # id -> object pose in the tool frame (4x4)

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

    def attach(self, id: str, tool_pose) -> np.ndarray:
        """Fix the object to the tool where it is now; returns its pose in the tool frame.
        `tool_pose` None: the robot's state is not known (yet)."""
        model = self.get(id)
        if model.fixed:
            raise ObjmodError("objmod::fixed", f"{id!r} is part of the scene (furniture): it cannot be attached")
        self._not_attached(id, "attaching it again")
        if tool_pose is None:
            raise ObjmodError("objmod::no_robot_state", "nothing received on the qarm state poster yet")
        offset = np.linalg.inv(np.asarray(tool_pose, float)) @ model.pose
        self.attached[id] = offset
        return offset

    def detach(self, id: str, pose=None) -> np.ndarray:
        """The object stays where it is (or goes to `pose`); returns its pose."""
        model = self.get(id)
        if id not in self.attached:
            raise ObjmodError("objmod::not_attached", f"{id!r} is not attached to the tool")
        del self.attached[id]
        if pose is not None:
            model = self.models[id] = model.moved(pose)
        return model.pose

    def follow(self, tool_pose) -> list[str]:
        """Move the attached objects with the tool; the ids that moved (beyond MOVE_TOLERANCE)."""
        moved = []
        for id, offset in self.attached.items():
            pose = np.asarray(tool_pose, float) @ offset
            if _moved(self.models[id].pose, pose):
                self.models[id] = self.models[id].moved(pose)
                moved.append(id)
        return moved


def _moved(a, b) -> bool:
    return bool(np.linalg.norm(a[:3, 3] - b[:3, 3]) > MOVE_TOLERANCE[0] or rotation_angle(a, b) > MOVE_TOLERANCE[1])
