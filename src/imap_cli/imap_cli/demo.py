"""`imap demo`: the pick-and-place of thesis 2.3 / 5.4, end to end, every module a process.

Starts the graph (graphs/imap.yaml: qarm, xarm, fingm, gp, objmod with the scene, camera, imap),
records the run (`imap record`, rosbag2 MCAP), asks the supervisor for /imap/pick_and_place, prints
each operator with its flag and time and a summary (planning vs execution), stops everything, and
succeeds only if the object ends at the target pose (within 1 cm and 5 degrees).

`--unknown-object`: the object is one of the scene's unseen objects (scenes/unknown_can.yaml): first
ObjMod builds its model from the wrist camera's views (/objmod/model_from_views, on the support
under it, around where it stands), then the pick-and-place runs on that model.
"""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from types import SimpleNamespace

import numpy as np

from .record import DRAIN_MAX

POS_TOL, ANGLE_TOL = 0.01, math.radians(5.0)
PLANNING = {"SP_op", "SG_op", "CT_op", "PP_op", "RG_op", "choose"}
UP_WAIT = 300.0   # s for the graph to come up (a loaded machine: six processes importing pinocchio, coal, OMPL)
RECORDED = ("/imap/pick_and_place/_service_event", "/imap/state", "/qarm/state", "/objmod/objects",
            "/gp/plan_path/_service_event", "/xarm/track_path/_service_event")   # waited for
VIEWS_TIMEOUT = 600.0   # s for /objmod/model_from_views (each view: a path, a motion, a capture)


def _distance(p, q) -> float:
    a, b = p.position, q.position
    return math.dist((a.x, a.y, a.z), (b.x, b.y, b.z))


def _pose(xyz_rpy):
    from genom.convert import pose_msg
    from scipy.spatial.transform import Rotation

    m = np.eye(4)
    m[:3, :3], m[:3, 3] = Rotation.from_euler("xyz", xyz_rpy[3:]).as_matrix(), xyz_rpy[:3]
    return pose_msg(m)


def _start(cmd, log):
    from .up import die_with_parent
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True, text=True,
                            preexec_fn=die_with_parent)


def _recorder(bag, log, topics=RECORDED):
    """`imap record bag`, and an event set once it records the `topics` the run needs."""
    from .up import die_with_parent
    proc = subprocess.Popen(["imap", "record", bag], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            start_new_session=True, text=True, preexec_fn=die_with_parent)
    ready, missing = threading.Event(), set(topics)

    def read():
        for line in proc.stdout:
            log.write(line)
            missing.difference_update({t for t in missing if f"+ {t} " in line})
            if not missing:
                ready.set()
    threading.Thread(target=read, daemon=True).start()
    return proc, ready


def _stop(proc, grace: float = 15.0):
    """Interrupt `proc`, then sweep its process group (the modules `imap up` started)."""
    from .up import stop_processes

    stop_processes({"proc": proc}, grace)
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def run_task(graph, params, modules, topics, args, log, log_path, srv, service, req, intro, first=()):
    """Start `graph` with `params`, record it (waiting for `topics`), send the `first` requests
    ((srv, service, request, what it does, its reply's printer)) in turn, then `req` to `service`, stop
    everything: (reply, seconds of the task), or the exit code of a failure to get there."""
    import rclpy

    from .graph import cli_node, spin_until
    from .up import wait_ready

    up = _start(["imap", "up", graph, "--timeout", str(UP_WAIT)] + [x for p in params for x in ("-p", p)], log)
    recorder = None
    try:
        if wait_ready(modules, UP_WAIT):
            print("imap demo: the graph did not come up (see " + log_path + ")", file=sys.stderr)
            return 1
        recorder, recording = _recorder(args.bag, log, topics)
        if not recording.wait(UP_WAIT):
            print("imap demo: the recorder did not find the graph's topics", file=sys.stderr)
            return 1
        node = cli_node("demo")
        client = node.create_client(srv, service)
        if not spin_until(node, client.service_is_ready, UP_WAIT):
            print(f"imap demo: {service} did not appear", file=sys.stderr)
            return 1
        for f_srv, f_service, f_req, what, show in first:
            f_client = node.create_client(f_srv, f_service)
            if not spin_until(node, f_client.service_is_ready, UP_WAIT):
                print(f"imap demo: {f_service} did not appear", file=sys.stderr)
                return 1
            print(what)
            future = f_client.call_async(f_req)
            if not spin_until(node, future.done, VIEWS_TIMEOUT):
                print(f"imap demo: no reply from {f_service} in {VIEWS_TIMEOUT:g} s", file=sys.stderr)
                return 1
            if not show(future.result()):
                return 1
        print(intro)
        t_task = time.monotonic()
        future = client.call_async(req)
        if not spin_until(node, future.done, args.timeout):
            print(f"imap demo: no reply in {args.timeout} s", file=sys.stderr)
            return 1
        rep = future.result()
        task = time.monotonic() - t_task
        time.sleep(1.0)   # the last posters and replies reach the recorder
    finally:
        if recorder is not None:
            _stop(recorder, DRAIN_MAX + 10.0)   # it drains, then writes the bag: never killed before
        _stop(up)
        log.close()
        rclpy.try_shutdown()
    return rep, task


def run(args) -> int:
    from imap_interfaces.srv import PickAndPlace

    root = os.environ.get("IMAP_ROOT", os.getcwd())
    graph = os.path.join(root, "graphs", "imap.yaml")
    log_path = args.log or os.path.join(root, "ros_ws", "log", "demo.log")
    os.makedirs(os.path.dirname(log_path), exist_ok=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.bag)), exist_ok=True)
    log = open(log_path, "w")
    t0 = time.monotonic()
    params = [f"qarm.time_scale:={args.time_scale}", f"objmod.scene:={os.path.abspath(args.scene)}",
              f"objmod.follow_period:={args.follow_period}"]
    params += [f"{m}.end_effector:={args.end_effector}" for m in ("qarm", "xarm", "fingm", "objmod")]   # one robot
    req = PickAndPlace.Request(object_id=args.object, support_id=args.support, seed=args.seed,
                               end_effector=args.end_effector)
    req.target.position.x, req.target.position.y = args.x, args.y
    req.target.orientation.w = 1.0
    goal = f"on {args.support} near ({args.x}, {args.y})"
    if args.pose:
        req.support_id, req.target, goal = "", _pose(args.pose), f"at {args.pose}"
    intro = (f"imap demo: pick {args.object} and place it {goal} "
             f"[scene {os.path.relpath(args.scene, root)}, seed {args.seed}, time scale {args.time_scale}]")
    first = [unknown_object(args)] if args.unknown_object else []
    out = run_task(graph, params, ["qarm", "xarm", "fingm", "gp", "objmod", "camera", "imap"], RECORDED, args, log,
                   log_path, PickAndPlace, "/imap/pick_and_place", req, intro, first)
    if isinstance(out, int):
        return out
    rep, task = out
    print_calls(rep.calls)
    steps = [c.detail for c in rep.calls if c.state in ("regrasp_step", "regrasp_final") and c.flag]
    for i, step in enumerate(steps):
        print(("regrasp: " if i == 0 else "         ") + step)
    return report(args, rep, task, t0, PLANNING)


def unknown_object(args):
    """The request that builds the unseen object's model from views: the region is the support under
    it and where it stands (what a user who saw it there would give), the rest ObjMod's defaults."""
    from imap_interfaces.srv import ModelFromViews
    from objmod_node import scene_file

    scene = scene_file.load(args.scene)
    part = next((p for p in scene.unseen if p.id == args.object), None)
    if part is None:
        raise SystemExit(f"imap demo: {args.object!r} is not an unseen object of {args.scene} "
                         f"(unseen: {[p.id for p in scene.unseen]})")
    v = part.vertices @ part.pose[:3, :3].T + part.pose[:3, 3]
    centre = (v.min(0) + v.max(0)) / 2
    support = min((p for p in scene.fixed if p.support), key=lambda p: abs(
        (p.vertices @ p.pose[:3, :3].T + p.pose[:3, 3])[:, 2].max() - v[:, 2].min()))
    req = ModelFromViews.Request(id=args.object, support=support.id, views=args.views, seed=args.seed)
    req.point.x, req.point.y = float(centre[0]), float(centre[1])
    req.size.x = req.size.y = 0.2
    req.size.z = 0.3

    def show(rep) -> bool:
        if not rep.success:
            print(f"model_from_views: {rep.exception}: {rep.detail}", file=sys.stderr)
            return False
        print(f"model_from_views: {rep.detail} in {rep.seconds:.1f} s (motions {rep.motion_seconds:.1f} s, "
              f"captures {rep.capture_seconds:.2f} s, fusion {rep.fusion_seconds:.2f} s)")
        return True
    return (ModelFromViews, "/objmod/model_from_views", req,
            f"imap demo: {args.object} is unseen: ObjMod builds its model from views on {support.id} "
            f"around ({centre[0]:.2f}, {centre[1]:.2f})", show)


def report(args, rep, task: float, t0: float, planning_ops, passed: bool = True, task_note: str = "",
           pose_note: str = "", **fields) -> int:
    """Print the task's outcome and write its summary: exit 0 only if it succeeded, `passed` (the
    task's own condition) and the object ended within POS_TOL / ANGLE_TOL of the target."""
    from genom.convert import quaternion
    from imap_core.poses import quaternion_angle

    planning = sum(c.seconds for c in rep.calls if c.name in planning_ops)
    motion = sum(c.seconds for c in rep.calls if c.name not in planning_ops)
    d = _distance(rep.final_pose, rep.target_pose)
    ang = quaternion_angle(quaternion(rep.final_pose), quaternion(rep.target_pose))
    ok = rep.success and passed and d <= POS_TOL and ang <= ANGLE_TOL   # refused steps on the way are the machine's
    wall = time.monotonic() - t0
    p = rep.final_pose.position
    print(f"task: {'done' if rep.success else rep.exception + ': ' + rep.detail}{task_note} in {task:.1f} s "
          f"(planning {planning:.1f} s, execution {motion:.1f} s); whole demo {wall:.1f} s")
    print(f"object at ({p.x:.3f}, {p.y:.3f}, {p.z:.3f}): {d * 1000:.1f} mm and {math.degrees(ang):.2f} deg "
          f"from the target{pose_note} -> {'OK' if ok else 'FAILED'}; recorded {args.bag}")
    write_summary(args, rep, ok=ok, **fields, distance=d, angle=ang, task_seconds=task, wall_seconds=wall,
                  planning_seconds=planning, execution_seconds=motion)
    return 0 if ok else 1


def print_calls(calls, width: int = 14) -> None:
    print(f"{'state':<{width}} {'operator':<8} {'flag':<5} {'s':>7}  detail")
    for c in calls:
        note = c.exception + (": " if c.exception and c.detail else "") + c.detail
        print(f"{c.state:<{width}} {c.name:<8} {str(c.flag).lower():<5} {c.seconds:7.2f}  {note[:90]}")


def write_summary(args, rep, **fields) -> None:
    """The run as a rerun recording next to the bag, and the summary as JSON (--json)."""
    from .view import run as view

    view(SimpleNamespace(bag=args.bag, rrd=None, spawn=False))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"success": bool(rep.success), "exception": rep.exception, **fields, "bag": args.bag,
                       "calls": [{"state": c.state, "name": c.name, "flag": c.flag, "seconds": c.seconds,
                                  "exception": c.exception} for c in rep.calls]}, f, indent=1)
