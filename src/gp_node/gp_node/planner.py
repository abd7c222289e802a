"""The grasp planner (thesis Alg. 7): generate, filter cheapest first, rank, place the robot.

1. grasp frames on the inertial axes (Alg. 8) and their contact points (Alg. 9 or 10);
2. the end effector can reach the contacts (opening, finger range);
3. force closure (Li, vectorised over all candidates);
4. in generation order: the hand is collision-free (at the grasp, and, whole-robot, pre-shaped along
   the approach line the robot will execute and opened there to let go: approach_line), then
   (whole-robot mode) a base placement, the arm's IK and a collision-free robot from which the arm
   can make the straight approach and lift; the first `collect` that pass are kept;
5. quality: Ferrari-Canny L1 x facet penalty, the hold quality (l1_batch: the force at the mass
   centre the grasp resists in every direction: gravity and a carry's accelerations act there, the
   task wrench space of 3.1 [Borst 04], and 3.2's "grasp near the mass centre"), and the robust
   quality (robust_quality: the expected hold quality under contact, normal and friction
   perturbations) that ranks them best first.
The seed drives every random choice, free hand or whole robot: the frames' perturbations
(frames.perturbed), the base placements and the robust quality's draws; the same seed gives the
same grasps.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from imap_core.inertia import Inertia, inertia
from imap_robots import collision
from imap_robots.scene import Scene

from . import approach_line, barrett, gripper3
from .force_closure import li_force_closure
from .frames import grasp_frames, support_frame_batches
from .hand_obstacles import COLLIDES, FREE, UNKNOWN
from .l1_batch import l1_qualities
from .motions import APPROACH, LIFT
from .obstacles import placed
from .linf_batch import linf_qualities
from .quality import facet_penalty
from imap_core.raycast import Caster
from .reach import HandChecker, arm_frames, base_placements, clear_bases, reach
from .robust_quality import robust_l1

BARRETT_SPREADS = (0.0, np.pi / 2)
BARRETT_SPINS = 4   # the closing direction Y across each of the two other axes: two spins (0, pi)
                    # left it along one only (the soup can lengthwise, in the open fingers, from 4 of 6)


@dataclass
class Grasp:
    frame: np.ndarray          # 4x4 grasp (tool) frame in the world
    contacts: np.ndarray       # (3, 3) world
    normals: np.ndarray        # (3, 3) world, into the object
    faces: np.ndarray          # (3,)
    fingers: np.ndarray        # finger values of the contact generator
    quality: float
    quality_l1: float
    penalty: float
    quality_linf: float = 0.0
    quality_robust: float = 0.0   # expected hold quality under perturbations: the ranking value
    quality_hold: float = 0.0     # the hold quality (l1_batch: the force at the mass centre resisted)
    configuration: np.ndarray | None = None


@dataclass
class Counts:
    generated: int = 0
    within_stroke: int = 0
    force_closure: int = 0
    collision_free: int = 0
    reachable: int = 0
    seconds: dict = field(default_factory=dict)

    def summary(self) -> str:
        return (f"{self.generated} generated, {self.within_stroke} within the end effector's reach, "
                f"{self.force_closure} force-closure, {self.collision_free} collision-free, "
                f"{self.reachable} reachable")

    def add(self, other: "Counts") -> None:
        """Add another search's counts and seconds to these (the components of Alg. 15, 16)."""
        for name in ("generated", "within_stroke", "force_closure", "collision_free", "reachable"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        for name, s in other.seconds.items():
            self.seconds[name] = self.seconds.get(name, 0.0) + s


@dataclass
class ObjectModel:
    """What the planner needs of an object, built once per mesh (object frame)."""

    mesh: object
    inertia: Inertia
    extents: np.ndarray
    caster: Caster
    bvh: object

    @classmethod
    def build(cls, mesh, mass_properties: Inertia | None = None, bvh=None):
        """`mass_properties`, `bvh`: those published or built with the mesh already (ObjMod's,
        gp_node.world's), else computed here."""
        return cls(mesh, *_axes_and_extents(mesh, mass_properties), Caster(mesh),
                   collision.mesh_bvh(mesh.vertices, mesh.faces) if bvh is None else bvh)

    def part(self, mesh) -> "ObjectModel":
        """A component of this object (thesis Alg. 15) as the source of grasp frames: its own
        inertial axes, extents and vertices, but this object's surface for the contacts."""
        return ObjectModel(mesh, *_axes_and_extents(mesh), self.caster, self.bvh)


def _axes_and_extents(mesh, inert: Inertia | None = None) -> tuple[Inertia, np.ndarray]:
    """The mesh's inertial properties (computed unless given) and its sizes along its principal axes."""
    inert = inertia(mesh) if inert is None else inert
    local = (mesh.vertices - inert.center) @ inert.axes
    return inert, local.max(0) - local.min(0)


FIELDS = ("frames", "points", "normals", "faces", "fingers", "valid")


def concatenate(parts) -> gripper3.Contacts:
    return gripper3.Contacts(*(np.concatenate([getattr(p, f) for p in parts]) for f in FIELDS))


def candidate_batches(robot, obj: ObjectModel, displacements: int = 2, tilts: int = 1, spins: int = 4,
                      rng=None):
    """The candidates in generation order (Alg. 8), in batches: for the gripper one per frame
    position (the mass centre first), for the Barrett hand one per spread, its frames moved along
    their X onto the mass centre (barrett.mass_centred), centred across their closing axis
    (barrett.centred_frames) and standing off (barrett.standoff_frames).
    `rng` perturbs the frames (frames.perturbed; None: the bare grid)."""
    if robot.end_effector == "gripper3":
        frames = grasp_frames(obj.inertia, obj.extents, displacements=displacements, tilts=tilts, spins=spins,
                              rng=rng)
        per = len(frames) // (1 + 6 * displacements)       # frames per position
        for i in range(0, len(frames), per):
            yield gripper3.contacts(obj.caster, frames[i:i + per])
        return
    frames = grasp_frames(obj.inertia, obj.extents, displacements=1, tilts=0, spins=BARRETT_SPINS, rng=rng)
    frames = barrett.mass_centred(frames, obj.inertia.center)
    frames = barrett.standoff_frames(barrett.centred_frames(frames, obj.mesh.vertices), obj)
    for s in BARRETT_SPREADS:
        yield barrett.contacts(obj.caster, frames, robot, s)


TIP_CLEARANCE = gripper3.R_F + 0.001   # m: fingertip centres this far inside the far end (support_frame_batches)


def later_batches(robot, obj: ObjectModel, down, rng=None):
    """The later candidates (frames.support_frame_batches: approached from above, more tilts,
    spins and displacements), one batch per frame position. `down`: the world's downward vertical
    in the object frame. The Barrett hand's frames stand off as its first ones (barrett.standoff_frames),
    each at both spreads: an upright mug, wider than the open hand, is taken by its wall or handle
    only from frames away from its mass centre, which the first ones do not reach."""
    clearance = TIP_CLEARANCE if robot.end_effector == "gripper3" else 0.0
    for frames in support_frame_batches(obj.inertia, obj.extents, obj.mesh.vertices, down,
                                        tip_clearance=clearance, rng=rng):
        if robot.end_effector == "gripper3":
            yield gripper3.contacts(obj.caster, frames)
        else:
            frames = barrett.standoff_frames(frames, obj)
            yield concatenate([barrett.contacts(obj.caster, frames, robot, s) for s in BARRETT_SPREADS])


def candidates(robot, obj: ObjectModel, displacements: int = 2, tilts: int = 1, spins: int = 4):
    return concatenate(list(candidate_batches(robot, obj, displacements, tilts, spins)))


def plan(robot, obj: ObjectModel, object_pose: np.ndarray, obstacles=(), *, free_hand=False,
         seed: int = 0, collect: int = 20, friction: float = 0.5, time_budget: float = 0.0,
         start=None, m: int = 8, later: bool = True, part: ObjectModel | None = None,
         way_in: int = 0) -> tuple[list[Grasp], Counts]:
    """Grasps of `obj` at `object_pose` among `obstacles` [(name, v, f, pose)] (or their geometry
    built once: (name, obstacles.ObstacleGeometry, None, pose)), best first.

    As Alg. 7: candidates are taken in generation order (mass centre first, least tilted first)
    through the filters until `collect` grasps pass them all (or the time budget runs out); their
    quality ranks them. Candidates are generated batch by batch, so that generation stops too.

    `later`: if the first frames (Alg. 8's defaults) gave force-closure candidates but none passed
    the collision and reach filters (an obstacle or the support in the way), the later frames of
    later_batches (from above, more orientations and positions) are tried too. An object for which
    no first frame gave a force-closure grasp is left alone (too big or too small for the hand).

    `part` (ObjectModel.part): the frames come from that component of the object (Alg. 15); the
    contacts, collisions and quality are still the whole object's.

    `way_in` (free hand): the hand is checked at that many samples of the approach line and opened
    there too, as the whole robot's are (approach_line): the grasps a hand-over (IGP_op: FINE) or a
    regrasp (RG_op: SAMPLES) will execute by a straight approach, wherever the robot then stands."""
    t0 = time.perf_counter()
    counts = Counts()
    sec = dict.fromkeys(("generate", "force_closure", "quality", "collision", "reach"), 0.0)
    pose = np.asarray(object_pose, float)
    hand = scene = None
    found = []                                      # (candidate, configuration)
    source = obj if part is None else part
    rng = np.random.default_rng(seed)
    check_lines = not free_hand or way_in            # the approach line and the release (approach_line)
    samples = way_in if free_hand else approach_line.SAMPLES
    batches = candidate_batches(robot, source, rng=rng)
    down = np.linalg.inv(pose[:3, :3]) @ np.array([0.0, 0.0, -1.0])
    first = True
    while len(found) < max(1, collect) and not (time_budget and time.perf_counter() - t0 > time_budget):
        ta = time.perf_counter()
        c = next(batches, None)
        if c is None and first and later and not found and counts.force_closure:
            first, batches = False, later_batches(robot, source, down, rng)
            c = next(batches, None)
        if c is None:
            break
        counts.generated += len(c.valid)
        c = c.take(c.valid)
        counts.within_stroke += len(c.valid)
        tb = time.perf_counter()
        c = c.take(li_force_closure(c.points, c.normals, friction))
        counts.force_closure += len(c.valid)
        tc = time.perf_counter()
        sec["generate"] += tb - ta
        sec["force_closure"] += tc - tb
        if not len(c.valid):
            continue
        if hand is None:      # the obstacles placed (their geometry built once: obstacles.py), scratch data
            shapes = placed(obstacles)
            hand = HandChecker(robot, [(obj.bvh, collision.transform(pose))] +
                               [(g.bvh, collision.transform(p)) for _, g, p in shapes],
                               [(n, g, None, p) for n, g, p in shapes])
            concave = [(g.mesh, p) for _, g, p in shapes if not g.convex]
            if not free_hand:
                skip = {"object": list(robot.finger_names)}
                scene = Scene(robot, [(n, g.bvh, None, p) for n, g, p in shapes] +
                              [("object", obj.bvh, None, pose)], skip)
                data = scene.data()
                bases = base_placements((pose @ np.append(obj.inertia.center, 1))[:3], rng, start=start)
                bases = clear_bases(robot, scene, bases, data)
                to_arm = arm_frames(robot, bases)
        ta = time.perf_counter()
        keep = np.flatnonzero(palm_clear(robot, hand, obj, pose, c.frames, concave)
                              & ~surface_crossed(obj, hand, c.frames, c.fingers))
        states = hand.obstacle_states(pose @ c.frames[keep], c.fingers[keep])
        lines = np.full(len(keep), FREE) if not check_lines else \
            approach_line.line_states(hand, pose @ c.frames[keep], c.fingers[keep], samples)   # the way in (executed)
        sec["collision"] += time.perf_counter() - ta
        for k, state, line in zip(keep, states, lines):
            if time_budget and time.perf_counter() - t0 > time_budget:
                break
            if state == COLLIDES or line == COLLIDES:
                continue
            ta = time.perf_counter()
            frame = pose @ c.frames[k]
            along = hand.obstacles if line == UNKNOWN else hand.obstacles[:1]
            free = hand.free(frame, c.fingers[k], obstacles=state == UNKNOWN) and (not check_lines or (
                approach_line.line_free(hand, frame, c.fingers[k], along, samples)
                and approach_line.release_free(hand, frame, c.fingers[k], hand.obstacles[:1], samples)))
            sec["collision"] += time.perf_counter() - ta
            if not free:
                continue
            counts.collision_free += 1
            q = None
            if scene is not None:
                tb = time.perf_counter()
                q = reach(robot, scene, frame, c.fingers[k], bases, data=data, to_arm=to_arm,
                          lines=(-APPROACH * frame[:3, 2], (0.0, 0.0, LIFT)))   # PP_op's approach and lift
                sec["reach"] += time.perf_counter() - tb
                if q is None:
                    continue
            counts.reachable += 1
            found.append((c.take([k]), q))
            if len(found) >= max(1, collect):
                break
    tq = time.perf_counter()
    found, sec["robust"] = _grasps(obj, pose, found, friction, m, rng)
    sec["quality"] = time.perf_counter() - tq          # both qualities; "robust": the robust one
    found.sort(key=lambda g: -g.quality_robust)  # holds best against gravity and the carry's
                                                 # accelerations; breaks the plain quality's mirror ties
    counts.seconds = dict(sec, total=time.perf_counter() - t0)
    return found, counts


def palm_clear(robot, hand, obj, pose, frames, meshes) -> np.ndarray:
    """Cheap first pass of the collision filter, over all candidates at once: the palm's centre
    must not be inside the object or an obstacle mesh [(trimesh, pose)] (embree point-in-mesh
    tests; convex obstacles are left to hand_obstacles)."""
    palm = hand.placements(robot.open_fingers())[0][:, 3]          # palm centre, tool frame
    centres = np.einsum("ij,njk,k->ni", pose, frames, palm)
    inside = obj.caster.mesh.contains((np.linalg.inv(pose) @ centres.T).T[:, :3])
    for mesh, p in meshes:
        inside |= mesh.contains((np.linalg.inv(p) @ centres.T).T[:, :3])
    return ~inside


def surface_crossed(obj, hand, frames, fingers) -> np.ndarray:
    """(N,) the hand at `frames` (object frame) certainly collides with the object: a space diagonal
    of one of its boxes (the palm, the finger plates; reach.HandChecker.box_diagonals) crosses the
    object's surface (one embree batch for all candidates; a diagonal lies inside its box). On the
    YCB mug this is ~80% of the hands in collision, which coal is then not asked about."""
    ends = hand.box_diagonals(frames, fingers)
    if ends is None:
        return np.zeros(len(frames), bool)
    seg = ends[:, :, 1] - ends[:, :, 0]
    length = np.linalg.norm(seg, axis=-1)
    hit, _, _, dist = obj.caster.first(ends[:, :, 0].reshape(-1, 3), (seg / length[..., None]).reshape(-1, 3))
    return (hit & (dist < length.ravel())).reshape(length.shape).any(1)


def _grasps(obj, pose, found, mu, m, rng) -> tuple[list[Grasp], float]:
    """The collected candidates as grasps in the world, with their quality (L1 x penalty), hold
    quality and robust quality (the expected hold quality, robust_quality.robust_l1, drawn from
    `rng`); and the seconds of the latter."""
    if not found:
        return [], 0.0
    from .gripper3 import R_F

    c = concatenate([k for k, _ in found])
    l1, hold = l1_qualities(c.points, c.normals, obj.inertia.center, obj.inertia.radius, mu, m, hold=True)
    penalty = facet_penalty(obj.mesh, c.points, c.faces, min_radius=R_F)
    t = time.perf_counter()
    _, robust = robust_l1(obj.caster, c.points, c.normals, obj.inertia.center, obj.inertia.radius, mu, rng,
                          hold=True)
    t = time.perf_counter() - t
    rot = pose[:3, :3]
    return [Grasp(frame=pose @ c.frames[i], contacts=(rot @ c.points[i].T).T + pose[:3, 3],
                  normals=(rot @ c.normals[i].T).T, faces=c.faces[i], fingers=c.fingers[i],
                  quality=float(l1[i] * penalty[i]), quality_l1=float(l1[i]), penalty=float(penalty[i]),
                  quality_robust=float(robust[i]), quality_hold=float(hold[i]), configuration=q)
            for i, (_, q) in enumerate(found)], t


def with_linf(obj: ObjectModel, pose, grasp: Grasp, mu: float, m: int = 4) -> Grasp:
    """Set the L-infinity measure (Ferrari-Canny Q_inf, thesis 1.9: the Minkowski sum of the
    contacts' wrench sets; linf_batch, exact without a hull), for the reply's grasps only, with
    m = 4 edges per friction cone, the value replies have always carried (m = 8 costs 3-4x)."""
    centre = pose[:3, :3] @ obj.inertia.center + pose[:3, 3]
    grasp.quality_linf = float(linf_qualities(grasp.contacts[None], grasp.normals[None], centre,
                                              obj.inertia.radius, mu, m)[0])
    return grasp
