"""The depth sensor's errors (a stereo or structured-light camera such as the thesis' wrist pair):

- no return where the surface is seen at a grazing angle (incidence beyond `grazing_deg`), and a
  small fraction of returns dropped at random (`dropout`);
- axial Gaussian noise proportional to depth, sigma = `sigma_per_m` x z (2 mm at 0.5 m by default),
  grown by 1 / cos(incidence) for slanted surfaces (capped at 4x);
- quantisation of the result to `quantum` metres (a 16-bit millimetre image's step).

Seedable: the same seed gives the same image.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class NoiseModel:
    sigma_per_m: float = 0.004
    grazing_deg: float = 80.0
    dropout: float = 0.01
    quantum: float = 0.001

    def apply(self, depth: np.ndarray, cos_incidence: np.ndarray, seed: int) -> np.ndarray:
        """A noisy copy of a true depth image (NaN stays NaN)."""
        rng = np.random.default_rng(seed)
        seen = np.isfinite(depth)
        cos = np.where(seen, cos_incidence, 1.0)
        keep = seen & (cos >= np.cos(np.radians(self.grazing_deg))) & (rng.random(depth.shape) >= self.dropout)
        sigma = self.sigma_per_m * np.where(seen, depth, 0.0) * np.minimum(1.0 / np.maximum(cos, 1e-6), 4.0)
        noisy = depth + sigma * rng.standard_normal(depth.shape)
        if self.quantum > 0:
            noisy = np.round(noisy / self.quantum) * self.quantum
        return np.where(keep, noisy, np.nan)
