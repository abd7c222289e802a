"""`imap demo --task hand_over`: the hand-over of thesis 2.4 (Fig. 2.6), end to end, every module a
process: robot 1 takes the object from the living-room table and hands it to robot 2, which puts it
on the kitchen table (graphs/handover.yaml, scenes/handover.yaml); with `--receiver human`, to the
human, who takes it (its take_after parameter: TAKE_AFTER s after the offer) and keeps it. Recorded
like the pick-and-place demo (demo.py); succeeds only if the object ends at the receiver's target
(1 cm, 5 degrees; the human: in its hand where it was presented) after a hand-over (not the
fallback), with both attaches and the giver's detach after the receiver's attach.
"""
from __future__ import annotations

import os
import time

from .demo import PLANNING, print_calls, report, run_task

MODULES = ["qarm", "xarm", "fingm", "qarm2", "xarm2", "fingm2", "gp", "objmod", "imap", "human"]
PLANNING_OPS = PLANNING | {"IGP_op", "EC_op"}
RECORDED = ("/imap/hand_over/_service_event", "/imap/state", "/qarm/state", "/qarm2/state", "/objmod/objects")
HUMAN, TAKE_AFTER = "human", 2.0   # s the demo's human waits after the offer before it takes the object


def handed(calls, receiver: str = "qarm2") -> bool:
    """Both attaches, and the giver's detach after the receiver's attach (successful calls, in order)."""
    order = [c.state for c in calls if c.flag]
    took = "h_attach" if receiver == HUMAN else "r_attach"
    return all(s in order for s in ("g_attach", took, "g_detach")) and order.index(took) < order.index("g_detach")


def run(args) -> int:
    from imap_interfaces.srv import HandOver

    root = os.environ.get("IMAP_ROOT", os.getcwd())
    graph = os.path.join(root, "graphs", "handover.yaml")
    scene = os.path.abspath("scenes/handover.yaml" if args.scene == "scenes/kitchen.yaml" else args.scene)
    log_path = args.log or os.path.join(root, "ros_ws", "log", "demo_hand_over.log")
    os.makedirs(os.path.dirname(log_path), exist_ok=True)
    os.makedirs(os.path.dirname(os.path.abspath(args.bag)), exist_ok=True)
    log = open(log_path, "w")
    t0 = time.monotonic()
    params = [f"{q}.{k}:={v}" for q in ("qarm", "qarm2") for k, v in (("time_scale", args.time_scale), ("scene", scene))]
    params += [f"objmod.scene:={scene}", f"objmod.follow_period:={args.follow_period}", f"human.scene:={scene}"]
    human = args.receiver == HUMAN
    req = HandOver.Request(object_id=args.object, giver="qarm", receiver=args.receiver, seed=args.seed)
    if human:   # the human keeps it; it takes it by itself TAKE_AFTER s after the offer
        params.append(f"human.take_after:={TAKE_AFTER}")
        then = f"who takes it after {TAKE_AFTER:g} s and keeps it"
    else:
        req.support_id = args.support
        req.target.position.x, req.target.position.y, req.target.orientation.w = args.x, args.y, 1.0
        then = f"which puts it on {args.support} near ({args.x}, {args.y})"
    intro = (f"imap demo: qarm hands {args.object} to {args.receiver}, {then} [scene "
             f"{os.path.relpath(scene, root)}, seed {args.seed}, time scale {args.time_scale}]")
    topics = RECORDED + (("/human/pose", "/human/hand") if human else ())
    out = run_task(graph, params, MODULES, topics, args, log, log_path, HandOver, "/imap/hand_over", req, intro)
    if isinstance(out, int):
        return out
    rep, task = out
    print_calls(rep.calls, 16)
    passed = handed(rep.calls, args.receiver)
    return report(args, rep, task, t0, PLANNING_OPS, passed=passed and not rep.fallback,
                  task_note=" (fallback)" if rep.fallback else "", pose_note=f", handed over: {passed}",
                  fallback=rep.fallback, handed=passed)
