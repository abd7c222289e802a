"""Models as imap_interfaces/ObjectModel messages, in the three forms of ObjMod's posters:
light (no mesh: /objmod/poses), with the mesh as flat arrays (/objmod/meshes) and whole (also the
shape_msgs/Mesh: /objmod/objects). A mesh's messages are built once per mesh (a Mesh of 8k
points takes ~80 ms, its flat arrays ~0.1 ms): a moved model reuses them, only its pose changes."""
from __future__ import annotations

from geometry_msgs.msg import Point, Vector3

from imap_interfaces.msg import ObjectModel
from genom import convert

from .model import Model

LIGHT, FLAT, WHOLE = "light", "flat", "whole"


class MessageCache:
    def __init__(self):
        self._meshes = {}   # id -> (vertices array, Mesh message or None, flat arrays)

    def _cached(self, model: Model):
        cached = self._meshes.get(model.id)
        if cached is None or cached[0] is not model.vertices:
            cached = self._meshes[model.id] = [model.vertices, None, convert.flat_mesh(model.vertices, model.faces)]
        return cached

    def mesh(self, model: Model):
        cached = self._cached(model)
        if cached[1] is None:
            cached[1] = convert.mesh_msg(model.vertices, model.faces)
        return cached[1]

    def forget_others(self, ids) -> None:
        for id in set(self._meshes) - set(ids):
            del self._meshes[id]

    def model_msg(self, model: Model, in_tool=None, form: str = WHOLE, holders=None) -> ObjectModel:
        """`in_tool`: the pose of an attached object in the tool frame (None: not attached);
        `form`: LIGHT (no mesh), FLAT (its flat arrays) or WHOLE (flat arrays and shape_msgs/Mesh);
        `holders`: {robot: pose in its tool} of the robots holding it, its leader first."""
        c, axes = model.center, model.axes
        msg = ObjectModel(
            id=model.id, source=model.source, pose=convert.pose_msg(model.pose),
            mass=float(model.mass), center_of_mass=Point(x=float(c[0]), y=float(c[1]), z=float(c[2])),
            inertia=[float(x) for x in model.inertia.reshape(-1)],
            principal_axes=[Vector3(x=float(a[0]), y=float(a[1]), z=float(a[2])) for a in axes.T],
            principal_moments=[float(x) for x in model.moments], fixed=model.fixed, support=model.support,
            revision=model.revision)
        if form != LIGHT:
            msg.vertices, msg.triangles = self._cached(model)[2]
        if form == WHOLE:
            msg.mesh = self.mesh(model)
        if in_tool is not None:
            msg.attached, msg.pose_in_tool = True, convert.pose_msg(in_tool)
        for robot, offset in (holders or {}).items():
            msg.held_by.append(robot)
            msg.poses_in_tools.append(convert.pose_msg(offset))
        return msg
