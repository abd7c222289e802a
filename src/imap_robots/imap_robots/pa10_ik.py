"""Closed-form inverse kinematics of the PA10-6C (spherical wrist), vectorised over poses.

With the standard DH table of `params.PA10_DH`, joints 4-6 intersect at the wrist centre
p_w = p - d6 z6. Joint 1 points the arm's plane at p_w (shoulder front/back), joints 2-3 are a
planar two-link chain (a2, d4) reaching p_w (elbow up/down), and R_36 = Rz(q4) Ry(q5) Rz(q6) is a
ZYZ Euler triple (wrist flip): up to 8 solutions. Joint limits are applied with 2 pi shifts of the
joints whose range exceeds one turn; every solution is checked by forward kinematics.
"""
from __future__ import annotations

import numpy as np

from . import params as P

DH = np.array(P.PA10_DH)
LIMITS = np.array(P.ARM_LIMITS)
D1, A2, D4, D6 = DH[0, 0], DH[1, 1], DH[3, 0], DH[5, 0]


def dh_transforms(q: np.ndarray, rows=range(6)) -> np.ndarray:
    """Product of the DH transforms of `rows` for configurations q (N, 6) -> (N, 4, 4)."""
    q = np.atleast_2d(q)
    out = np.broadcast_to(np.eye(4), (len(q), 4, 4)).copy()
    for i in rows:
        d, a, alpha, offset = DH[i]
        th = q[:, i] + offset
        ct, st, ca, sa = np.cos(th), np.sin(th), np.cos(alpha), np.sin(alpha)
        t = np.zeros((len(q), 4, 4))
        t[:, 0, 0], t[:, 0, 1], t[:, 0, 2], t[:, 0, 3] = ct, -st * ca, st * sa, a * ct
        t[:, 1, 0], t[:, 1, 1], t[:, 1, 2], t[:, 1, 3] = st, ct * ca, -ct * sa, a * st
        t[:, 2, 1], t[:, 2, 2], t[:, 2, 3] = sa, ca, d
        t[:, 3, 3] = 1.0
        out = out @ t
    return out


def forward(q: np.ndarray) -> np.ndarray:
    """Flange pose in the arm base frame (DH frame 6 in frame 0), (N, 4, 4)."""
    return dh_transforms(q)


def _wrap_into_limits(q: np.ndarray, seed: np.ndarray) -> np.ndarray:
    """Shift each joint by -2pi, 0 or 2pi to be within limits and nearest the seed; NaN if none."""
    shifts = np.array([-2 * np.pi, 0.0, 2 * np.pi])
    cand = q[..., None] + shifts                                    # (..., 6, 3)
    ok = np.abs(cand) <= LIMITS[:, None] + 1e-12
    dist = np.where(ok, np.abs(cand - seed[..., None]), np.inf)
    best = np.take_along_axis(cand, dist.argmin(-1)[..., None], -1)[..., 0]
    return np.where(ok.any(-1), best, np.nan)


def solutions(target: np.ndarray, seed: np.ndarray | None = None) -> np.ndarray:
    """All (up to 8) IK solutions of flange poses `target` (N, 4, 4) in the arm base frame.

    Returns (N, 8, 6) ordered (shoulder, elbow, wrist flip); unreachable or out-of-limits
    solutions are NaN rows."""
    target = np.asarray(target, dtype=float).reshape(-1, 4, 4)
    n = len(target)
    seed = np.zeros((n, 6)) if seed is None else np.broadcast_to(np.asarray(seed, float), (n, 6))
    rot, pos = target[:, :3, :3], target[:, :3, 3]
    pw = pos - D6 * rot[:, :, 2]
    # shoulder (front/back) x elbow (up/down): (N, 4)
    shoulder = np.array([1.0, 1.0, -1.0, -1.0])
    elbow = np.array([1.0, -1.0, 1.0, -1.0])
    q1 = np.arctan2(pw[:, 1], pw[:, 0])[:, None] + np.where(shoulder > 0, 0.0, np.pi)
    u = shoulder * np.hypot(pw[:, 0], pw[:, 1])[:, None]
    v = np.repeat((pw[:, 2] - D1)[:, None], 4, 1)
    c3 = (u * u + v * v - A2 * A2 - D4 * D4) / (2 * A2 * D4)
    reach = np.abs(c3) <= 1.0 + 1e-12
    q3 = elbow * np.arccos(np.clip(c3, -1.0, 1.0))
    q2 = np.arctan2(v, u) - np.arctan2(D4 * np.sin(q3), A2 + D4 * np.cos(q3)) - np.pi / 2
    q123 = np.zeros((n * 4, 6))
    q123[:, 0], q123[:, 1], q123[:, 2] = q1.ravel(), q2.ravel(), q3.ravel()
    r03 = dh_transforms(q123, rows=range(3))[:, :3, :3]
    r36 = np.einsum("nji,njk->nik", r03, np.repeat(rot, 4, 0))          # (N*4, 3, 3)
    s5 = np.hypot(r36[:, 0, 2], r36[:, 1, 2])
    flip = np.array([1.0, -1.0])[None, :]                                # (1, 2) wrist flip
    q5 = np.arctan2(flip * s5[:, None], r36[:, 2, 2][:, None])
    q4 = np.arctan2(flip * r36[:, 1, 2][:, None], flip * r36[:, 0, 2][:, None])
    q6 = np.arctan2(flip * r36[:, 2, 1][:, None], -flip * r36[:, 2, 0][:, None])
    singular = (s5 < 1e-9)[:, None]  # q4 and q6 turn about one axis: keep q4 at the seed
    seed4 = np.repeat(seed, 4, 0)
    q4 = np.where(singular, seed4[:, 3:4], q4)
    q6 = np.where(singular, np.arctan2(r36[:, 1, 0], r36[:, 0, 0])[:, None] - q4, q6)
    q = np.stack([np.repeat(q123[:, 0:1], 2, 1), np.repeat(q123[:, 1:2], 2, 1),
                  np.repeat(q123[:, 2:3], 2, 1), q4, q5, q6], -1)          # (N*4, 2, 6)
    q = _wrap_into_limits(np.arctan2(np.sin(q), np.cos(q)), seed4[:, None, :])
    q[~reach.ravel()] = np.nan
    flat = q.reshape(n * 8, 6)
    # keep only solutions whose forward kinematics meets the target
    good = ~np.isnan(flat).any(1)
    if good.any():
        fk = forward(flat[good])
        err = np.linalg.norm(fk[:, :3, 3] - np.repeat(pos, 8, 0)[good], axis=1) + \
            np.linalg.norm(fk[:, :3, :3] - np.repeat(rot, 8, 0)[good], axis=(1, 2))
        flat[np.flatnonzero(good)[err > 1e-6]] = np.nan
    return flat.reshape(n, 8, 6)


def solve(target: np.ndarray, seed: np.ndarray | None = None) -> np.ndarray:
    """The IK solution nearest the seed for each flange pose (N, 4, 4) -> (N, 6), NaN rows if none."""
    target = np.asarray(target, dtype=float).reshape(-1, 4, 4)
    seed = np.zeros((len(target), 6)) if seed is None else \
        np.broadcast_to(np.asarray(seed, float), (len(target), 6))
    sols = solutions(target, seed)
    dist = np.nansum(np.abs(sols - seed[:, None]), axis=2)
    dist[np.isnan(sols).any(2)] = np.inf
    best = sols[np.arange(len(sols)), dist.argmin(1)]
    best[np.isinf(dist.min(1))] = np.nan
    return best
