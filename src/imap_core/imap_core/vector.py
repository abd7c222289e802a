"""Small vector operations for the planners' batched arrays."""
from __future__ import annotations

import numpy as np


def cross(a, b) -> np.ndarray:
    """np.cross(a, b) over the last axis (of size 3), broadcast; without np.cross' per-call work
    (axis moves and checks: ~0.2 ms a call, 7x the arithmetic on the planner's small arrays; a
    plan of the YCB mug makes ~140 calls, most in the batched L1 quality)."""
    a, b = np.asarray(a), np.asarray(b)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], -1)


def dot(a, b) -> np.ndarray:
    """The dot product over the last axis, broadcast (einsum: no temporary of the products)."""
    return np.einsum("...i,...i->...", a, b)
