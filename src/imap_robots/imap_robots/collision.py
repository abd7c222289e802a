"""coal helpers: object meshes as BVH models, poses as coal transforms, and the robot's link
geometries placed at a configuration (pinocchio geometry model)."""
from __future__ import annotations

import hashlib
import threading
from collections import OrderedDict

import coal
import numpy as np
import pinocchio as pin

SOLIDS = 256   # obstacle geometries kept by content (a robot's links as the other robot's obstacles, each request)
_solids: OrderedDict = OrderedDict()
_solids_lock = threading.Lock()


def mesh_bvh(vertices, faces) -> coal.BVHModelOBBRSS:
    """A triangle mesh (object frame) as a coal BVH model, its zero-area triangles left out: they
    hold no surface, and coal 3.0.3 finds a sphere anywhere near one (two corners equal) in collision
    with it at the sphere's full radius (the YCB soup can's face 9396, 18 mm from a fingertip, made
    PP_op refuse the hand-over's retreat: gp::start_in_collision)."""
    v = np.ascontiguousarray(vertices, dtype=float)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    a, b, c = (v[f[:, k]] for k in range(3))
    has_area = np.linalg.norm(np.cross(b - a, c - a), axis=1) > 0.0
    f = np.ascontiguousarray(f[has_area]) if has_area.any() else f
    model = coal.BVHModelOBBRSS()
    model.beginModel(len(f), len(v))
    model.addVertices(v)
    model.addTriangles(f)
    model.endModel()
    return model


def solid(vertices, faces):
    """An obstacle's coal geometry: its convex hull (a solid: a link wholly inside it collides)
    when the mesh is convex (boxes: furniture, walls), else its BVH (a surface). Built once per
    mesh content (the last SOLIDS kept: coal geometries are shared, never changed)."""
    return _cached("solid", vertices, faces, _build_solid)


def held_bvh(vertices, faces) -> coal.BVHModelOBBRSS:
    """mesh_bvh of a held object, built once per mesh content (as `solid`)."""
    return _cached("bvh", vertices, faces, mesh_bvh)


def _cached(kind, vertices, faces, build):
    v = np.ascontiguousarray(vertices, dtype=float)
    f = np.ascontiguousarray(faces, dtype=np.int64)
    key = (kind, v.shape, f.shape, hashlib.blake2b(v.tobytes() + f.tobytes(), digest_size=16).digest())
    with _solids_lock:
        if key in _solids:
            _solids.move_to_end(key)
            return _solids[key]
    shape = build(v, f)
    with _solids_lock:
        _solids[key] = shape
        while len(_solids) > SOLIDS:
            _solids.popitem(last=False)
    return shape


def _build_solid(vertices, faces):
    import trimesh

    if trimesh.Trimesh(vertices, faces).is_convex:
        points = coal.StdVec_Vec3s()
        for p in np.asarray(vertices, dtype=float):
            points.append(p)
        return coal.Convex.convexHull(points, False, None)
    return mesh_bvh(vertices, faces)


def transform(pose: np.ndarray) -> coal.Transform3s:
    pose = np.asarray(pose, dtype=float)
    return coal.Transform3s(pose[:3, :3].copy(), pose[:3, 3].copy())


def place_geometries(robot, q, data) -> None:
    """Update data.geom.oMg, the world placement of every collision geometry, for configuration q."""
    pin.forwardKinematics(robot.model, data.model, np.asarray(q, dtype=float))
    pin.updateGeometryPlacements(robot.model, data.model, robot.geom, data.geom)


def geometry_ids(robot, joint_names) -> list[int]:
    """Collision geometries carried by the given joints."""
    joints = {robot.model.getJointId(n) for n in joint_names}
    return [i for i, g in enumerate(robot.geom.geometryObjects) if g.parentJoint in joints]


def collides_any(shape, tf: coal.Transform3s, others, request=None) -> bool:
    """`shape` (a coal geometry at transform `tf`) collides with one of `others`, a list of
    (coal geometry, coal transform): the one "shape against a list of shapes" loop."""
    req = request or coal.CollisionRequest()
    for g, gtf in others:
        if coal.collide(shape, tf, g, gtf, req, coal.CollisionResult()):
            return True
    return False


def collides(robot, data, geom_ids, obj, obj_tf) -> bool:
    """The robot's geometries geom_ids (placed in data) collide with `obj` at obj_tf."""
    return collides_any(obj, obj_tf, [(robot.geom.geometryObjects[i].geometry, pin_to_coal(data.geom.oMg[i]))
                                      for i in geom_ids])


def nearest(robot, data, geom_ids, obj, obj_tf):
    """(distance, point on the robot, point on the object, object's outward normal there),
    for the robot geometry among geom_ids nearest the object."""
    best = None
    req = coal.DistanceRequest()
    for i in geom_ids:
        res = coal.DistanceResult()
        g = robot.geom.geometryObjects[i].geometry
        d = coal.distance(g, pin_to_coal(data.geom.oMg[i]), obj, obj_tf, req, res)
        if best is None or d < best[0]:
            best = (d, np.array(res.getNearestPoint1()), np.array(res.getNearestPoint2()),
                    -np.array(res.normal))
    return best


def pin_to_coal(se3: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(se3.rotation, se3.translation)


def colliding_pairs(model, model_data, geom, geom_data, q, stop_at_first: bool = True):
    """Names of the colliding geometry pairs of a pinocchio geometry model at configuration q."""
    pin.computeCollisions(model, model_data, geom, geom_data, np.asarray(q, dtype=float), stop_at_first)
    out = []
    for k, res in enumerate(geom_data.collisionResults):
        if res.isCollision():
            pair = geom.collisionPairs[k]
            out.append((geom.geometryObjects[pair.first].name, geom.geometryObjects[pair.second].name))
            if stop_at_first:
                break
    return out
