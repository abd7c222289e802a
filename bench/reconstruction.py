"""Object models from views (issue 18, thesis 5.2.3), through the real graph: qarm, xarm, gP, ObjMod
and the camera as processes. Per object standing unseen on the living table, for each seed:
/objmod/model_from_views (the arm moves to every view), then /gp/plan_grasp on the reconstruction,
and the grasp checked on the TRUE mesh (its contacts' distance to it, force closure with its true
normals: gp_node.force_closure's hull test).

    source env.sh && ROS_DOMAIN_ID=<yours> python bench/reconstruction.py [--seeds 3]

Columns (medians over the seeds): views taken, cells given up, capture ms a view (the camera's
reply to ObjMod), fusion ms a view (integration; the surface once), motion s (paths and motions
between views, simulated at --time-scale), symmetric Hausdorff distance and volume error against
the true mesh (objmod_node.accuracy), facets, and the grasp found on the model: its quality, the
largest distance of its contacts to the true surface, whether it is in force closure on the true
mesh. Writes bench/reconstruction_results.txt. The thesis gives no figures for its NBV module.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np
import rclpy
import trimesh
from geometry_msgs.msg import Point, Vector3

from genom import convert
from genom.module import POSTER_QOS
from gp_node.force_closure import hull_force_closure
from imap_cli.graph import cli_node, spin_until
from imap_cli.running import Running
from imap_interfaces.msg import Objects
from imap_interfaces.srv import LoadScene, ModelFromViews, PlanGrasp
from objmod_node import scene_file
from objmod_node.accuracy import hausdorff, volume_error

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OBJECTS = [("soup_can", "005_tomato_soup_can", 0.0), ("mug", "025_mug", 0.0), ("bleach", "021_bleach_cleanser", 0.6),
           ("drill", "035_power_drill", 1.2)]
GRAPH = """modules:
  qarm: {package: qarm_sim_node, executable: qarm_sim_node, component: "qarm_sim_node.node:component",
         parameters: {scene: %(scene)s, time_scale: %(scale)s}}
  xarm: {package: xarm_node, executable: xarm_node, component: "xarm_node.node:component"}
  gp: {package: gp_node, executable: gp_node, component: "gp_node.node:component"}
  objmod: {package: objmod_node, executable: objmod_node, component: "objmod_node.node:component",
           parameters: {scene: %(scene)s}}
  camera: {package: camera_node, executable: camera_node, component: "camera_node.node:component"}
"""
SCENE = """robot: {end_effector: gripper3, base: [0.0, 0.0, 0.0]}
fixed:
  - {id: living_table, box: [0.8, 0.8, 0.72], xyz: [1.4, 0.0, 0.36], support: true}
unseen:
  - {id: %(id)s, source: "ycb:%(ycb)s", on: living_table, xy: [-0.25, -0.1], yaw: %(yaw)s}
"""


def call(node, srv, name, timeout, **fields):
    client = node.create_client(srv, name)
    if not spin_until(node, client.service_is_ready, 60):
        raise RuntimeError(f"{name} did not appear")
    future = client.call_async(srv.Request(**fields))
    if not spin_until(node, future.done, timeout):
        raise RuntimeError(f"no reply from {name} in {timeout} s")
    node.destroy_client(client)
    return future.result()


def latest_model(node, id):
    got = []
    sub = node.create_subscription(Objects, "/objmod/objects", lambda m: got.append(m), POSTER_QOS)
    spin_until(node, lambda: got and any(o.id == id for o in got[-1].objects), 30)
    node.destroy_subscription(sub)
    return next(o for o in got[-1].objects if o.id == id)


def one(node, scene_path, id, seed):
    scene = scene_file.load(scene_path)
    part = next(p for p in scene.unseen if p.id == id)
    v_true = part.vertices @ part.pose[:3, :3].T + part.pose[:3, 3]
    centre = (v_true.min(0) + v_true.max(0)) / 2
    if not call(node, LoadScene, "/objmod/load_scene", 60, path=scene_path).success:
        raise RuntimeError("load_scene failed")
    t = time.perf_counter()
    rep = call(node, ModelFromViews, "/objmod/model_from_views", 1200, id=id, support="living_table", seed=seed,
               point=Point(x=float(centre[0]), y=float(centre[1])), size=Vector3(x=0.25, y=0.25, z=0.3))
    wall = time.perf_counter() - t
    if not rep.success:
        return dict(ok=False, why=f"{rep.exception}: {rep.detail}")
    obj = latest_model(node, id)
    v, f = convert.mesh_of(obj)
    pose = convert.pose_matrix(obj.pose)
    v = v @ pose[:3, :3].T + pose[:3, 3]
    true = trimesh.Trimesh(v_true, part.faces)
    out = dict(ok=True, views=rep.views_taken, refused=rep.views_unreachable, wall=wall,
               capture_ms=rep.capture_seconds / rep.views_taken * 1e3,
               fusion_ms=rep.fusion_seconds / rep.views_taken * 1e3, motion=rep.motion_seconds,
               hausdorff=hausdorff(v, f, v_true, part.faces) * 1e3,
               volume=volume_error(trimesh.Trimesh(v, f), true) * 100, facets=len(f))
    grasp = call(node, PlanGrasp, "/gp/plan_grasp", 300, object_id=id, seed=seed)
    if grasp.success:
        contacts = np.array([[c.x, c.y, c.z] for c in grasp.grasp.contacts])
        closest, dist, tri = trimesh.proximity.closest_point(true, contacts)
        out.update(quality=grasp.grasp.quality, contact_mm=dist.max() * 1e3,
                   closure=bool(hull_force_closure(closest[None], -true.face_normals[tri][None], 0.5)[0]))
    else:
        out.update(quality=float("nan"), contact_mm=float("nan"), closure=False, grasp_why=grasp.exception)
    return out


def render_ms(scene_path: str, runs: int = 20) -> float:
    """The camera's own cost of one 320 x 240 capture of the scene (in process: ray cast + noise),
    median of `runs`, from 0.45 m above the unseen object."""
    from camera_node.depth import Intrinsics, render, world_mesh
    from camera_node.noise import NoiseModel
    from imap_core.raycast import Caster
    from objmod_node import views

    scene = scene_file.load(scene_path)
    caster = Caster(world_mesh([(p.vertices, p.faces, p.pose) for p in scene.objects + scene.unseen]))
    v = scene.unseen[0].vertices @ scene.unseen[0].pose[:3, :3].T + scene.unseen[0].pose[:3, 3]
    centre = (v.min(0) + v.max(0)) / 2
    pose = views.look_at(centre + [-0.3, 0.0, 0.34], centre)
    k, noise, out = Intrinsics.from_fov(320, 240, 60), NoiseModel(), []
    for i in range(runs):
        t = time.perf_counter()
        view = render(caster, pose, k)
        noise.apply(view.depth, view.cos_incidence, i + 1)
        out.append(time.perf_counter() - t)
    return float(np.median(out)) * 1e3


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--time-scale", type=float, default=8.0)
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "reconstruction_results.txt"))
    args = ap.parse_args()
    tmp = tempfile.mkdtemp(prefix="imap_reconstruction_")
    scenes = {}
    for id, ycb, yaw in OBJECTS:
        scenes[id] = os.path.join(tmp, f"{id}.yaml")
        with open(scenes[id], "w") as fh:
            fh.write(SCENE % {"id": id, "ycb": ycb, "yaw": yaw})
    graph = os.path.join(tmp, "graph.yaml")
    with open(graph, "w") as fh:
        fh.write(GRAPH % {"scene": scenes[OBJECTS[0][0]], "scale": args.time_scale})
    rows = []
    with Running(["imap", "up", graph, "--timeout", "300"], timeout=300):
        node = cli_node("reconstruction_bench")
        try:
            for id, ycb, _ in OBJECTS:
                runs = [one(node, scenes[id], id, seed) for seed in range(1, args.seeds + 1)]
                rows.append((id, ycb, runs))
                print(id, [{k: (round(v, 2) if isinstance(v, float) else v) for k, v in r.items()} for r in runs],
                      flush=True)
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
    med = lambda runs, k: float(np.median([r[k] for r in runs if r["ok"]])) if any(r["ok"] for r in runs) else float("nan")  # noqa: E731
    head = (f"{'object':<22} {'ok':>3} {'views':>5} {'given up':>8} {'capture ms':>10} {'fusion ms':>9} {'motion s':>8} "
            f"{'Hausdorff mm':>12} {'volume %':>8} {'facets':>6} {'quality':>7} {'contact mm':>10} {'closure':>7}")
    lines = [f"bench/reconstruction.py --seeds {args.seeds} --time-scale {args.time_scale} "
             f"({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}); medians over the seeds; "
             "targets: Hausdorff <= 5 mm, volume within 10 %, capture < 100 ms",
             f"the camera's own capture (320 x 240, ray cast + noise, in process, median of 20): "
             f"{render_ms(scenes[OBJECTS[0][0]]):.1f} ms; 'capture ms' below is ObjMod's request to the reply", head]
    for id, ycb, runs in rows:
        ok = [r for r in runs if r["ok"]]
        closure = sum(r.get("closure", False) for r in ok)
        lines.append(f"{ycb:<22} {len(ok):>3} {med(runs, 'views'):>5.0f} {med(runs, 'refused'):>8.0f} "
                     f"{med(runs, 'capture_ms'):>10.1f} {med(runs, 'fusion_ms'):>9.1f} {med(runs, 'motion'):>8.1f} "
                     f"{med(runs, 'hausdorff'):>12.2f} {med(runs, 'volume'):>+8.1f} {med(runs, 'facets'):>6.0f} "
                     f"{med(runs, 'quality'):>7.3f} {med(runs, 'contact_mm'):>10.2f} {closure:>4}/{len(ok)}")
        for r in runs:
            if not r["ok"]:
                lines.append(f"    failed: {r['why']}")
    text = "\n".join(lines)
    print(text)
    with open(args.out, "w") as fh:
        fh.write(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
