"""The `imap` command: `ros2`-like verbs for this graph (there is no ros2 CLI in the wheels)."""
from __future__ import annotations

import argparse
import sys


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="imap", description=__doc__)
    sub = p.add_subparsers(dest="verb", required=True)

    c = sub.add_parser("call", help="call a request: imap call /gp/plan_grasp '{object_id: mug}'")
    c.add_argument("service")
    c.add_argument("type", nargs="?", help="pkg/srv/Type (optional: found in the graph)")
    c.add_argument("values", nargs="?", default="", help="the request as YAML")
    c.add_argument("--timeout", type=float, default=None, help="s to wait for the reply")
    c.add_argument("--discovery", type=float, default=10.0, help="s to wait for the service")

    e = sub.add_parser("echo", help="print a poster's last value: imap echo /qarm/state")
    e.add_argument("topic")
    e.add_argument("--follow", "-f", action="store_true", help="keep printing every value")
    e.add_argument("--count", "-n", type=int, default=None, help="print this many values")
    e.add_argument("--timeout", type=float, default=10.0)
    e.add_argument("--discovery", type=float, default=10.0)

    ls = sub.add_parser("list", help="modules, their requests and posters")
    ls.add_argument("--wait", type=float, default=3.0, help="s at most to let discovery settle")
    ls.add_argument("--gen", metavar="MODULE", default=None,
                    help="print MODULE's declaration as GenoM .gen text (a graph's instance name, "
                         "or pkg.module:component)")
    ls.add_argument("--graph", default=None, help="with --gen: the graph file naming MODULE "
                                                  "(default: every graphs/*.yaml)")

    u = sub.add_parser("up", help="start a graph of modules (Ctrl-C stops them all)")
    u.add_argument("graph", nargs="?", help="graph file (default graphs/imap.yaml)")
    u.add_argument("--single-process", action="store_true", help="spin all in one executor")
    u.add_argument("-p", "--param", action="append", metavar="MODULE.PARAM:=VALUE",
                   help="set a module parameter, e.g. -p qarm.time_scale:=4.0")
    u.add_argument("--timeout", type=float, default=60.0, help="s to wait for modules to answer")

    f = sub.add_parser("fsm", help="print a supervisor state machine: imap fsm pick_and_place")
    f.add_argument("machine", nargs="?", default="pick_and_place")

    r = sub.add_parser("record", help="record posters and requests: imap record bags/run.mcap")
    r.add_argument("file")
    r.add_argument("--duration", type=float, default=None, help="s to record (default: until Ctrl-C)")
    r.add_argument("--topics", nargs="+", default=None, help="only these topics (default: all)")

    b = sub.add_parser("bag", help="recorded runs: imap bag info|play|reissue bags/run.mcap")
    b.add_argument("action", choices=["info", "play", "reissue"])
    b.add_argument("file")
    b.add_argument("--rate", type=float, default=1.0, help="play: recorded time per wall second")
    b.add_argument("--topics", nargs="+", default=None, help="play: only these topics (default: all)")
    b.add_argument("--delay", type=float, default=0.5, help="play: s between creating publishers and the first message")
    b.add_argument("--hold", action="store_true", help="play: keep the latched posters after the end, until Ctrl-C")
    b.add_argument("--modules", default="gp", help="reissue: the modules whose requests are sent again (gp,objmod)")
    b.add_argument("--graph", default=None, help="reissue: the graph file they come from (default graphs/imap.yaml)")
    b.add_argument("-p", "--param", action="append", metavar="MODULE.PARAM:=VALUE",
                   help="reissue: set a module parameter, e.g. -p gp.friction:=0.8")
    b.add_argument("--attach", action="store_true", help="reissue: to the live modules (none started)")
    b.add_argument("--report", default=None, help="reissue: write the comparison as JSON")
    b.add_argument("--timeout", type=float, default=120.0, help="reissue: s for a module to start or answer")

    v = sub.add_parser("view", help="a recorded run as a rerun recording: imap view bags/run.mcap")
    v.add_argument("bag")
    v.add_argument("--rrd", default=None, help="the .rrd to write (default: the bag's path with .rrd)")
    v.add_argument("--spawn", action="store_true", help="also show it in a live rerun viewer")
    v.add_argument("--diff", default=None, metavar="REPORT",
                   help="an `imap bag reissue --report` of this bag: its changed replies beside the recorded ones")

    d = sub.add_parser("demo", help="pick-and-place end to end, recorded: imap demo --object soup_can")
    d.add_argument("--object", default="soup_can")
    d.add_argument("--support", default="kitchen_table", help="where to place it (a support of the scene)")
    d.add_argument("--x", type=float, default=0.0, help="near this point of the support (world x, y)")
    d.add_argument("--y", type=float, default=1.75)
    d.add_argument("--pose", type=float, nargs=6, metavar=("X", "Y", "Z", "ROLL", "PITCH", "YAW"), default=None,
                   help="the target pose itself (world; instead of --support, --x, --y)")
    d.add_argument("--scene", default="scenes/kitchen.yaml")
    d.add_argument("--end-effector", default="gripper3")
    d.add_argument("--seed", type=int, default=1)
    d.add_argument("--time-scale", type=float, default=4.0, help="simulated robot time per wall second")
    d.add_argument("--follow-period", type=float, default=0.25, help="s between ObjMod's updates of a held object")
    d.add_argument("--bag", default=None, help="default bags/<task>.mcap (to the human: bags/hand_over_human.mcap)")
    d.add_argument("--task", choices=("pick_and_place", "hand_over"), default="pick_and_place",
                   help="hand_over: robot 1 hands the object to robot 2 (graphs/handover.yaml)")
    d.add_argument("--receiver", default="qarm2", help="hand_over: the receiving robot instance, or human "
                   "(the human takes it and keeps it)")
    d.add_argument("--json", default=None, help="also write the summary here")
    d.add_argument("--log", default=None, help="the modules' output (default ros_ws/log/demo.log)")
    d.add_argument("--timeout", type=float, default=None, help="s for the task's reply (180; hand_over 600)")
    d.add_argument("--unknown-object", action="store_true",
                   help="the object is unseen (scenes/unknown_can.yaml): ObjMod first builds its model from the "
                        "wrist camera's views (/objmod/model_from_views), then the pick-and-place runs on it")
    d.add_argument("--views", type=int, default=0, help="--unknown-object: views to take (0: until coverage)")

    w = sub.add_parser("wait", help="wait until modules answer: imap wait gp qarm")
    w.add_argument("modules", nargs="+")
    w.add_argument("--timeout", type=float, default=30.0)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    if args.verb == "call":
        from .call import run
    elif args.verb == "echo":
        from .echo import run
    elif args.verb == "list":
        from .listing import run
    elif args.verb == "record":
        from .record import run
    elif args.verb == "bag" and args.action == "play":
        from .play import run
    elif args.verb == "bag" and args.action == "reissue":
        from .reissue import run
    elif args.verb == "bag":
        from .baginfo import run
    elif args.verb == "view":
        from .view import run
    elif args.verb == "up":
        from .up import run
    elif args.verb == "demo":
        human = args.task == "hand_over" and args.receiver == "human"
        if args.unknown_object and args.scene == "scenes/kitchen.yaml":
            args.scene = "scenes/unknown_can.yaml"
        unknown = "_unknown_object" if args.unknown_object else ""
        args.bag = args.bag or f"bags/{args.task}{'_human' if human else ''}{unknown}.mcap"
        args.timeout = args.timeout or (600.0 if args.task == "hand_over" else 180.0)
        if args.task == "hand_over":
            from .demo_hand_over import run
        else:
            from .demo import run
    elif args.verb == "fsm":
        from imap_node.fsm import MACHINES, render

        if args.machine not in MACHINES:
            print(f"unknown machine {args.machine!r} (one of {', '.join(MACHINES)})", file=sys.stderr)
            return 2
        print(render(args.machine))
        return 0
    else:
        from .up import run_wait as run
    try:
        return run(args)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
