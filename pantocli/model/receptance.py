"""The pantograph's head receptance, its resonances, and fitting a model to a measured receptance.

Receptance H(f) = head displacement / head force [m/N] of the mass chain (the seed paper's Fig. 2),
evaluated by a batched solve of (K - w^2 M + i w C) y = e_head over the frequencies.

Fit: the masses, stiffnesses and dampings that are non-zero in the starting pantograph are free
(zeros stay zero: K3 = 0 keeps the frame floating, C2 = 0 keeps no damper there), each within
``bounds`` (a factor range around its starting value). The misfit is the log-magnitude difference
(plus the phase difference in radians when the measurement has a phase); a seeded global search
(differential evolution, in log-parameter space) is polished by least squares.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import differential_evolution, least_squares

from pantocli.config.schema import PantographConfig
from pantocli.model.pantograph import chain_matrix

FIELDS = ("masses_kg", "stiffnesses_N_m", "dampings_Ns_m")


def receptance_of(masses, ks, cs, freq_Hz: NDArray[np.float64]) -> NDArray[np.complex128]:
    """Head receptance for chain parameters, shape (n_f,)."""
    w = 2 * np.pi * np.asarray(freq_Hz, float)[:, None, None]
    M, K, C = np.diag(np.asarray(masses, float)), chain_matrix(list(ks)), chain_matrix(list(cs))
    A = K[None] - w**2 * M[None] + 1j * w * C[None]
    e = np.zeros((len(freq_Hz), len(masses), 1), complex)
    e[:, 0, 0] = 1.0
    return np.linalg.solve(A, e)[:, 0, 0]


def receptance(cfg: PantographConfig, freq_Hz: NDArray[np.float64]) -> NDArray[np.complex128]:
    return receptance_of(cfg.masses_kg, cfg.stiffnesses_N_m, cfg.dampings_Ns_m, freq_Hz)


def resonances_Hz(cfg: PantographConfig, fmax_Hz: float | None = None) -> list[float]:
    """Damped natural frequencies (imaginary parts of the state matrix's eigenvalues) [Hz]."""
    M = np.diag(np.asarray(cfg.masses_kg, float))
    K, C = chain_matrix(cfg.stiffnesses_N_m), chain_matrix(cfg.dampings_Ns_m)
    n = len(M)
    Minv = np.linalg.inv(M)
    S = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    lam = np.linalg.eigvals(S)
    f = sorted({round(float(v.imag) / (2 * np.pi), 9) for v in lam if v.imag > 1e-9})
    return [v for v in f if fmax_Hz is None or v <= fmax_Hz]


@dataclass(frozen=True)
class ReceptanceFit:
    pantograph: PantographConfig
    cost: float
    rms_log_magnitude: float
    free: list[str]               # "masses_kg[0]", ...
    success: bool
    message: str


def _free_params(cfg: PantographConfig) -> list[tuple[str, int, float]]:
    out = []
    for f in FIELDS:
        for i, v in enumerate(getattr(cfg, f)):
            if v > 0:
                out.append((f, i, float(v)))
    return out


def _with(cfg: PantographConfig, free, values) -> dict[str, list[float]]:
    vals = {f: list(getattr(cfg, f)) for f in FIELDS}
    for (f, i, _), v in zip(free, values, strict=True):
        vals[f][i] = float(v)
    return vals


def fit_receptance(start: PantographConfig, freq_Hz, magnitude_m_N, phase_deg=None,
                   bounds: tuple[float, float] = (0.5, 2.0), seed: int = 0, name: str | None = None) -> ReceptanceFit:
    """Fit the chain's parameters to a measured receptance (see the module docstring)."""
    freq = np.asarray(freq_Hz, float)
    mag = np.asarray(magnitude_m_N, float)
    if np.any(freq <= 0) or np.any(mag <= 0):
        raise ValueError("measured receptance: frequencies and magnitudes must be positive")
    ph = None if phase_deg is None else np.radians(np.asarray(phase_deg, float))
    free = _free_params(start)
    x0 = np.log([v for *_, v in free])
    lo, hi = x0 + np.log(bounds[0]), x0 + np.log(bounds[1])

    def resid(x):
        v = _with(start, free, np.exp(x))
        H = receptance_of(v["masses_kg"], v["stiffnesses_N_m"], v["dampings_Ns_m"], freq)
        r = np.log(np.abs(H)) - np.log(mag)
        if ph is not None:
            d = np.angle(H) - ph
            r = np.concatenate([r, np.angle(np.exp(1j * d))])
        return r

    # scipy >= 1.15 names the seed `rng`; older releases (the floor is 1.11) call it `seed`
    seed_kw = "rng" if "rng" in inspect.signature(differential_evolution).parameters else "seed"
    de = differential_evolution(lambda x: float(np.sum(resid(x) ** 2)), list(zip(lo, hi, strict=True)),
                                maxiter=200, popsize=15, tol=1e-4, polish=False, init="sobol", **{seed_kw: seed})
    ls = least_squares(resid, de.x, bounds=(lo, hi), x_scale=1.0, xtol=1e-12, ftol=1e-12)
    v = _with(start, free, np.exp(ls.x))
    fitted = start.model_copy(update={**v, "name": name or f"{start.name} (fitted)"})
    r = resid(ls.x)[: len(freq)]
    return ReceptanceFit(pantograph=PantographConfig.model_validate(fitted.model_dump()), cost=float(ls.cost),
                         rms_log_magnitude=float(np.sqrt(np.mean(r**2))),
                         free=[f"{f}[{i}]" for f, i, _ in free], success=bool(ls.success), message=str(ls.message))
