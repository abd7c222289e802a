"""camera: the wrist depth camera of thesis 5.2.3 (the stereo pair whose views ObjMod fuses into an
object model, Fig. 5.4), simulated, as a GenoM module.

`imap list --gen camera` prints its declaration (the GenoM .gen text, rendered from `component`).

A capture renders the world as it is: ObjMod's models and furniture (/objmod/poses and
/objmod/meshes) and the objects of the simulation nobody has modelled yet (/objmod/unseen), ray
cast with Embree (depth.py) from the camera frame of the robot's current state (/qarm/state, the
URDF's `camera` frame), then the sensor's noise (noise.py). The robot's own body is not rendered.
The image goes in the reply and on the posters depth (sensor_msgs/Image 32FC1, metres), info
(sensor_msgs/CameraInfo) and pose (the optical frame in the world).
"""
from __future__ import annotations

import time
from types import SimpleNamespace

import numpy as np
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import CameraInfo, Image, JointState

from genom import ETHER, Activity, BadInput, Component, GenomError, Input, Poster, Task, convert
from imap_core.raycast import Caster
from imap_interfaces.msg import Objects
from imap_interfaces.srv import Capture
from imap_robots import load

from .depth import Intrinsics, render, world_mesh
from .noise import NoiseModel

MAX_PIXELS = 1920 * 1080


def init(m):
    p = m.params
    if not (8 <= p.width and 8 <= p.height and p.width * p.height <= MAX_PIXELS and 1.0 <= p.fov_deg <= 150.0):
        raise RuntimeError(f"camera: width x height {p.width} x {p.height} (8.. and at most {MAX_PIXELS} pixels) "
                           f"and fov_deg {p.fov_deg} (1..150) out of range")
    m.ids = SimpleNamespace(robot=load(p.end_effector), k=Intrinsics.from_fov(p.width, p.height, p.fov_deg),
                            noise=NoiseModel(p.sigma_per_m, p.grazing_deg, p.dropout, p.quantum),
                            world_key=None, caster=None, captures=0)
    m.write("info", info_msg(m.ids.k, m.module.node.get_clock().now().to_msg()))   # known before any capture
    return m.ids


def _world(a):
    """The caster of the world as it is now, rebuilt only when a model, its mesh or its pose changed."""
    models, unseen, flat = a.read("poses"), a.read("unseen"), a.read("meshes")
    meshes = {(x.id, x.revision): x for x in (flat.objects if flat else [])}
    parts, key = [], []
    for obj in (models.objects if models else []):
        whole = meshes.get((obj.id, obj.revision))
        if whole is not None:
            parts.append((obj, whole))
    for obj in (unseen.objects if unseen else []):
        parts.append((obj, obj))
    key = tuple((o.id, o.revision, tuple(convert.pose_matrix(o.pose).ravel().round(9))) for o, _ in parts)
    if key != a.ids.world_key:
        mesh = world_mesh([(*convert.mesh_of(w), convert.pose_matrix(o.pose)) for o, w in parts])
        a.ids.caster = Caster(mesh) if len(mesh.faces) else None
        a.ids.world_key = key
    return a.ids.caster


def camera_pose(robot, state: JointState) -> np.ndarray:
    """The optical frame in the world for a robot state (joints the robot lacks are ignored)."""
    return robot.frame_pose(convert.known_configuration(robot, state), "camera")


def image_msg(depth: np.ndarray, stamp, frame: str = "camera") -> Image:
    img = Image(height=depth.shape[0], width=depth.shape[1], encoding="32FC1", is_bigendian=0,
                step=depth.shape[1] * 4)
    img.header.stamp, img.header.frame_id = stamp, frame
    img.data = np.ascontiguousarray(depth, dtype="<f4").tobytes()
    return img


def depth_of(img: Image) -> np.ndarray:
    """The (H, W) float depth of a 32FC1 image message (the inverse of image_msg)."""
    if img.encoding != "32FC1":
        raise ValueError(f"depth image encoding {img.encoding!r}: 32FC1 expected")
    dtype = ">f4" if img.is_bigendian else "<f4"
    return np.frombuffer(bytes(img.data), dtype=dtype).reshape(img.height, img.width).astype(float)


def info_msg(k: Intrinsics, stamp, frame: str = "camera") -> CameraInfo:
    info = CameraInfo(width=k.width, height=k.height, distortion_model="plumb_bob", d=[0.0] * 5)
    info.header.stamp, info.header.frame_id = stamp, frame
    info.k = [float(x) for x in k.K.ravel()]
    info.r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    info.p = [k.fx, 0.0, k.cx, 0.0, 0.0, k.fy, k.cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return info


def intrinsics_of(info: CameraInfo) -> Intrinsics:
    return Intrinsics(int(info.width), int(info.height), info.k[0], info.k[4], info.k[2], info.k[5])


def capture(a):
    t0 = time.perf_counter()
    state = a.expect("state")
    if state is None:
        raise GenomError("camera::no_robot_state", f"nothing received on /{a.params.qarm}/state yet")
    pose = camera_pose(a.ids.robot, state)
    view = render(_world(a), pose, a.ids.k, a.params.near, a.params.far)
    with a.lock:
        a.ids.captures += 1
        seed = a.req.seed or a.ids.captures
    depth = view.depth if a.req.noiseless else a.ids.noise.apply(view.depth, view.cos_incidence, seed)
    stamp = a.module.node.get_clock().now().to_msg()
    r = a.rep
    r.depth, r.info, r.camera_pose = image_msg(depth, stamp), info_msg(a.ids.k, stamp), convert.pose_msg(pose)
    r.returns, r.seconds = int(np.isfinite(depth).sum()), time.perf_counter() - t0
    r.detail = f"{r.returns} of {depth.size} pixels returned ({'noiseless' if a.req.noiseless else f'seed {seed}'})"
    a.write("depth", r.depth)
    a.write("info", r.info)
    stamped = PoseStamped(pose=r.camera_pose)
    stamped.header.stamp, stamped.header.frame_id = stamp, "world"
    a.write("pose", stamped)
    return ETHER


def check_capture(c):
    if c.req.seed > 2**31:
        raise BadInput(f"seed {c.req.seed} beyond 2^31")


component = Component(
    name="camera",
    parameters={"end_effector": "gripper3", "qarm": "qarm", "objmod": "objmod",
                "width": 320, "height": 240, "fov_deg": 60.0, "near": 0.1, "far": 4.0,
                "sigma_per_m": NoiseModel.sigma_per_m, "grazing_deg": NoiseModel.grazing_deg,
                "dropout": NoiseModel.dropout, "quantum": NoiseModel.quantum},
    init=init,
    inputs=[Input("state", "/{qarm}/state", JointState, at_start=True),
            Input("poses", "/{objmod}/poses", Objects, at_start=True),
            Input("meshes", "/{objmod}/meshes", Objects, at_start=True),
            Input("unseen", "/{objmod}/unseen", Objects, at_start=True)],
    posters=[Poster("depth", Image), Poster("info", CameraInfo), Poster("pose", PoseStamped)],
    tasks=[Task("capture", period=0.01)],
    services=[
        Activity("capture", Capture, task="capture", interrupts=["capture"], validate=check_capture,
                 throws=["no_robot_state"], codels={"start": capture}),
    ],
)


def main(args=None):
    from genom import main as run

    run(component, args)
