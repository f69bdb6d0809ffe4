"""The planar four-bar of the assembly and forward-solve tests: its dimensions and loop
closure, written once.  Ground pivots A = 0 and D = (D_X, 0); crank a = AB, coupler b = BC,
rocker c = DC (m); the upper branch of the loop."""

from __future__ import annotations

import numpy as np

LA, LB, LC, D_X = 0.12, 0.35, 0.28, 0.30


def four_bar_points(theta):
    """The pivots A, B, C, D (each (n, 2), world x, y, m) for crank angles theta (n,) rad:
    B = a·(cos θ, sin θ) and C the upper intersection of the circles (B, b) and (D, c)."""
    theta = np.asarray(theta, float)
    A = np.zeros(theta.shape + (2,))
    D = np.broadcast_to([D_X, 0.0], A.shape)
    B = np.stack([LA * np.cos(theta), LA * np.sin(theta)], -1)
    e = D - B
    dist = np.linalg.norm(e, axis=-1, keepdims=True)
    along = (LB**2 - LC**2 + dist**2) / (2 * dist)
    h = np.sqrt(LB**2 - along**2)
    u = e / dist
    C = B + along * u + h * np.stack([-u[..., 1], u[..., 0]], -1)
    return A, B, C, D
