"""IK benchmark (issue 3): success rate and time of the PA10-6C's analytic IK on random reachable
poses (tool poses of random configurations, base included), per end effector.

    source env.sh && python bench/ik.py [--poses 1000] [--runs 5]

Prints one row per end effector: medians over runs of the success rate and of the per-pose time
(one call per pose, seeded at zero), and the time per pose when all poses go in one batch.
"""
import argparse
import time

import numpy as np

from imap_robots import load


def run(robot, n, rng):
    qs = [robot.random_configuration(rng) for _ in range(n)]
    poses = [robot.frame_pose(q, "tool") for q in qs]
    times, ok = [], 0
    for q, pose in zip(qs, poses):
        t = time.perf_counter()
        arm = robot.arm_ik(pose, q[robot.base_idx], np.zeros(6))[0]
        times.append(time.perf_counter() - t)
        if not np.isnan(arm).any():
            q2 = q.copy()
            q2[robot.arm_idx] = arm
            ok += np.abs(robot.frame_pose(q2, "tool") - pose).max() < 1e-6
    # batch: every pose from the same base pose
    base = qs[0][robot.base_idx]
    same_base = []
    for q in qs:
        q = q.copy()
        q[robot.base_idx] = base
        same_base.append(robot.frame_pose(q, "tool"))
    t = time.perf_counter()
    robot.arm_ik(np.array(same_base), base)
    batch = (time.perf_counter() - t) / n
    return ok / n, float(np.median(times)), batch


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--poses", type=int, default=1000)
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    print(f"PA10-6C analytic IK, {args.poses} random reachable poses, median of {args.runs} runs")
    print(f"{'end effector':<14}{'success %':>10}{'median ms/pose':>16}{'batch us/pose':>15}")
    for ee in ("gripper3", "barrett"):
        robot = load(ee)
        rows = [run(robot, args.poses, np.random.default_rng(seed)) for seed in range(args.runs)]
        succ, med, batch = (np.median([r[i] for r in rows]) for i in range(3))
        print(f"{ee:<14}{100 * succ:>10.2f}{med * 1e3:>16.3f}{batch * 1e6:>15.1f}")


if __name__ == "__main__":
    main()
