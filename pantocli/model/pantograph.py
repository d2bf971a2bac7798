"""Lumped-mass pantograph: a chain of masses, head first, with a spring and damper below each.

Coordinates: ``y[0]`` is the head's absolute height above the contact wire's design height [m]; the
other masses are measured from their positions in the design static state (head at design height,
static contact force F0). In these coordinates the constant load is F0 on the head (the preload of
the springs between the masses carries the static force up from the mass it acts on) plus the
aerodynamic force on the static-force mass; where the force acts only shapes the static spring
compressions, which the shifted coordinates absorb.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pantocli.config.schema import PantographConfig


@dataclass(frozen=True)
class PantographMatrices:
    """Mass, damping, stiffness [kg, N s/m, N/m] of one pantograph, shape (n, n), and load (n,) [N]."""

    M: NDArray[np.float64]
    C: NDArray[np.float64]
    K: NDArray[np.float64]
    f: NDArray[np.float64]


def chain_matrix(values: list[float]) -> NDArray[np.float64]:
    """Matrix of springs (or dampers) ``values[i]`` below mass i; the last one goes to ground."""
    n = len(values)
    a = np.zeros((n, n))
    for i, k in enumerate(values):
        a[i, i] += k
        if i + 1 < n:
            a[i + 1, i + 1] += k
            a[i, i + 1] -= k
            a[i + 1, i] -= k
    return a


def pantograph_matrices(cfg: PantographConfig, speed_m_s: float) -> PantographMatrices:
    """Build the pantograph's matrices and constant load at a given speed."""
    n = len(cfg.masses_kg)
    f = np.zeros(n)
    f[0] += cfg.static_force_N
    f[cfg.static_force_mass] += cfg.aerodynamic.force_N(speed_m_s)
    return PantographMatrices(
        M=np.diag(np.asarray(cfg.masses_kg, dtype=float)),
        C=chain_matrix(cfg.dampings_Ns_m),
        K=chain_matrix(cfg.stiffnesses_N_m),
        f=f,
    )
