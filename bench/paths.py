"""Path planning benchmark (PP_op, thesis 5.3.4): random transit queries in the kitchen scene.

    source env.sh && python bench/paths.py [--queries 100] [--budget 5] [--scene scenes/kitchen.yaml]

Start and goal: random collision-free whole-robot configurations (base anywhere in the room, arm
anywhere within its limits, fingers open), every object of the scene an obstacle. RRTConnect plans
each query from scratch; PRM answers the same queries from one roadmap of the scene, learnt first
for --learn seconds (a query that does not connect to it learns more, within its budget, and that
time counts). Time per query includes the shortcutting and the dense re-check of the returned path
(PRM's paths are checked at the dense resolution as they are planned). Medians, this machine.
"""
from __future__ import annotations

import argparse
import os
import time

import numpy as np

from gp_node.path_planning import PathError, PathPlanner
from imap_robots import load
from imap_robots.scene import Scene
from objmod_node import scene_file

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def random_free(robot, checker, rng, lo, hi):
    while True:
        q = robot.neutral()
        q[robot.base_idx] = rng.uniform([lo[0], lo[1], -np.pi], [hi[0], hi[1], np.pi])
        q[robot.arm_idx] = rng.uniform(robot.lower[robot.arm_idx], robot.upper[robot.arm_idx])
        if checker.free(q):
            return q


def run(planner, queries, name, budget):
    times, lengths, states, fails, answered = [], [], [], 0, 0
    for k, (a, b) in enumerate(queries):
        t = time.perf_counter()
        try:
            res = planner.plan(a, b, name, budget, seed=k)
        except PathError as e:
            fails += 1
            if os.environ.get("VERBOSE"):
                print("  ", name, k, e)
            continue
        times.append(time.perf_counter() - t)
        if os.environ.get("VERBOSE"):
            print("  ", name, k, f"{times[-1] * 1e3:.0f} ms", {n: round(v * 1e3) for n, v in planner.timing.items()})
        planner.timing.clear()
        answered += res.planner == name
        lengths.append(res.length)
        states.append(len(res.path))
    return np.array(times), fails, np.median(lengths), np.median(states), answered


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queries", type=int, default=100)
    ap.add_argument("--budget", type=float, default=5.0)
    ap.add_argument("--scene", default=os.path.join(ROOT, "scenes", "kitchen.yaml"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--learn", type=float, default=120.0, help="s of PRM learning before its queries")
    args = ap.parse_args()
    world = scene_file.load(args.scene)
    robot = load(world.robot_start.end_effector)
    obstacles = scene_file.to_obstacles(world)
    obstacles += [(p.id, p.vertices, p.faces, p.pose) for p in world.objects if not p.fixed]
    pts = np.concatenate([v @ P[:3, :3].T + P[:3, 3] for _, v, _, P in obstacles])[:, :2]
    lo, hi = pts.min(0), pts.max(0)
    planner = PathPlanner(robot, Scene(robot, obstacles), (tuple(lo), tuple(hi)))
    rng = np.random.default_rng(args.seed)
    queries = [(random_free(robot, planner.checker, rng, lo, hi), random_free(robot, planner.checker, rng, lo, hi))
               for _ in range(args.queries)]
    print(f"scene {os.path.relpath(args.scene, ROOT)}: {len(obstacles)} obstacles, "
          f"{len(planner.checker.scene.geom.collisionPairs)} collision pairs; {args.queries} random "
          f"transit queries (base and arm), budget {args.budget:g} s")
    print(f"{'planner':<22} {'median ms':>10} {'p90 ms':>8} {'success':>8} {'states':>7} {'length':>7}")
    t, fails, length, states, _ = run(planner, queries, "rrt_connect", args.budget)
    print(f"{'rrt_connect':<22} {np.median(t) * 1e3:10.1f} {np.percentile(t, 90) * 1e3:8.1f} "
          f"{100 * (1 - fails / len(queries)):7.1f}% {states:7.0f} {length:7.2f}")
    roadmap = planner.roadmap(queries[0][0], move_base=True)
    roadmap.learn(args.learn)
    learnt = roadmap.milestones(), roadmap.prm.edgeCount()
    t, fails, length, states, answered = run(planner, queries, "prm", args.budget)
    print(f"{'prm (roadmap learnt)':<22} {np.median(t) * 1e3:10.1f} {np.percentile(t, 90) * 1e3:8.1f} "
          f"{100 * (1 - fails / len(queries)):7.1f}% {states:7.0f} {length:7.2f}")
    print(f"PRM roadmap: {learnt[0]} milestones, {learnt[1]} edges learnt in {args.learn:g} s; "
          f"{roadmap.milestones()} milestones after the queries; {answered} queries answered by the roadmap, "
          f"{len(queries) - fails - answered} by RRTConnect (an end the roadmap did not connect)")

if __name__ == "__main__":
    main()
