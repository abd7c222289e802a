"""An independent dense check of planned paths (tests only): each edge interpolated again, finer
(5 mm, 0.005 rad), with the motion the robot executes (the base turns, drives, turns with the arm
as it was: imap_robots.base, as qarm; then the arm moves linearly in joint space), and every
configuration checked with coal directly: robot links against each obstacle (convex obstacles as
solids), the held object against the obstacles and the links that do not hold it, plus the robot's
own self-collision pairs. Not gP's Checker or Scene."""
import coal
import numpy as np
import pinocchio as pin
import trimesh

from imap_robots.base import turn_drive_turn

STEP = 0.005                               # m and rad between checked configurations


class Independent:
    """Collision of the robot (and a held object) with obstacles, coal queries one by one."""

    def __init__(self, robot, obstacles, held=None):
        self.robot, self.data = robot, robot.data()
        self.obstacles = [(name, self._shape(v, f), coal.Transform3s(P[:3, :3].copy(), P[:3, 3].copy()))
                          for name, v, f, P in obstacles]
        self.held = None
        if held is not None:
            name, v, f, in_tool = held
            self.held = (name, self._shape(v, f), np.asarray(in_tool, float))
        hand = {robot.model.getJointId(j) for j in robot.finger_names + ("j6",)}
        gobj = robot.geom.geometryObjects
        self.links = list(range(len(gobj)))
        self.not_hand = [i for i in self.links if gobj[i].parentJoint not in hand]

    @staticmethod
    def _shape(v, f):
        """Convex obstacles (boxes) as solids, others as triangle surfaces."""
        if trimesh.Trimesh(v, f).is_convex:
            points = coal.StdVec_Vec3s()
            for p in np.asarray(v, float):
                points.append(p)
            return coal.Convex.convexHull(points, False, None)
        m = coal.BVHModelOBBRSS()
        m.beginModel(len(f), len(v))
        m.addVertices(np.ascontiguousarray(v, float))
        m.addTriangles(np.ascontiguousarray(f, np.int64))
        m.endModel()
        return m

    def collisions(self, q):
        """Names of the colliding pairs at q."""
        r, d = self.robot, self.data
        out = [tuple(p) for p in r.collisions(q, d, stop_at_first=False)]   # self-collisions
        pin.forwardKinematics(r.model, d.model, q)
        pin.updateGeometryPlacements(r.model, d.model, r.geom, d.geom)
        gobj = r.geom.geometryObjects
        placed = {i: coal.Transform3s(d.geom.oMg[i].rotation, d.geom.oMg[i].translation) for i in self.links}

        def hit(g1, t1, g2, t2):
            return coal.collide(g1, t1, g2, t2, coal.CollisionRequest(), coal.CollisionResult()) > 0

        for name, shape, tf in self.obstacles:
            out += [(gobj[i].name, name) for i in self.links if hit(gobj[i].geometry, placed[i], shape, tf)]
        if self.held is not None:
            name, shape, in_tool = self.held
            pose = r.frame_pose(q, "tool", d) @ in_tool
            tf = coal.Transform3s(pose[:3, :3].copy(), pose[:3, 3].copy())
            out += [(name, o) for o, s, t in self.obstacles if hit(shape, tf, s, t)]
            out += [(name, gobj[i].name) for i in self.not_hand if hit(shape, tf, gobj[i].geometry, placed[i])]
        return out

    def motion(self, qa, qb):
        """The configurations the robot passes through from qa to qb, every STEP."""
        r = self.robot
        b = r.base_idx
        out, q = [], np.asarray(qa, float)
        legs = turn_drive_turn(q[b], qb[b])
        for pa, pb in zip(legs[:-1], legs[1:]):
            n = int(np.ceil(max(np.hypot(*(pb[:2] - pa[:2])), abs(pb[2] - pa[2])) / STEP)) + 1
            for s in np.linspace(0, 1, n):
                c = q.copy()
                c[b] = pa + s * (pb - pa)
                out.append(c)
        q = q.copy()
        q[b] = legs[-1]
        n = int(np.ceil(np.abs(qb - q).max() / STEP)) + 1
        out += [q + s * (qb - q) for s in np.linspace(0, 1, n)]
        return out

    def path(self, path):
        """(edge, configuration, pairs) of the first collision along the path, or None."""
        for k, (qa, qb) in enumerate(zip(path[:-1], path[1:])):
            for q in self.motion(qa, qb):
                bad = self.collisions(q)
                if bad:
                    return k, q, bad
        return None
