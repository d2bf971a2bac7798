"""Designs of experiments in coded units (-1 / +1 and star points), kept apart from scaling.

Plackett-Burman (1946): N-run two-level screening designs for up to N - 1 factors, built by cyclic
shifts of the published generator row plus a row of minus signs (N = 12, 20, 24, 36, 44) and by
Sylvester's construction for powers of two. Other sizes (28, 40, ...) raise a clear error.

Central composite designs (Box and Wilson): a full 2^k factorial, 2k star points at +/- alpha,
centre points; alpha rotatable (2^k)^(1/4), orthogonal, face-centred (1) or given; circumscribed
(star beyond the cube), inscribed (the design scaled into the cube) or faced (alpha = 1).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

# first rows of the cyclic Plackett-Burman designs (Plackett & Burman 1946)
_PB_GENERATORS = {
    12: "++-+++---+-",
    20: "++--++++-+-+----++-",
    24: "+++++-+-++--++--+-+----",
    36: "-+-+++---+++++-+++--+----+-+-++--+-",
    44: "++--+-+--+++-+++++---+-+++-----+---++-+-++-",
}


def plackett_burman_sizes(max_runs: int = 64) -> list[int]:
    sizes = set(_PB_GENERATORS) | {2**p for p in range(2, int(math.log2(max_runs)) + 1)}
    return sorted(s for s in sizes if s <= max_runs)


def plackett_burman(n_factors: int, n_runs: int | None = None) -> NDArray[np.float64]:
    """Coded two-level design, shape (n_runs, n_factors), entries +/-1.

    Columns are orthogonal and balanced (each has n_runs / 2 at each level).
    """
    if n_factors < 1:
        raise ValueError("a design needs at least one factor")
    if n_runs is None:
        n_runs = next(s for s in plackett_burman_sizes(256) if s > n_factors)
    if n_runs <= n_factors:
        raise ValueError(f"a {n_runs}-run Plackett-Burman design takes at most {n_runs - 1} factors "
                         f"(given {n_factors})")
    if n_runs in _PB_GENERATORS:
        gen = np.array([1.0 if c == "+" else -1.0 for c in _PB_GENERATORS[n_runs]])
        rows = [np.roll(gen, i) for i in range(n_runs - 1)] + [-np.ones(n_runs - 1)]
        full = np.array(rows)
    elif n_runs & (n_runs - 1) == 0 and n_runs >= 4:
        h = np.array([[1.0]])
        while h.shape[0] < n_runs:
            h = np.block([[h, h], [h, -h]])
        full = -h[:, 1:]          # drop the column of ones; first row all minus like the cyclic designs
        full = np.roll(full, -1, axis=0)
    else:
        raise ValueError(f"no Plackett-Burman design with {n_runs} runs here "
                         f"(available: {', '.join(map(str, plackett_burman_sizes()))}, ...)")
    return full[:, :n_factors]


@dataclass(frozen=True)
class CCDInfo:
    alpha: float
    alpha_rule: str
    variant: str
    n_factorial: int
    n_star: int
    n_center: int


def ccd_alpha(k: int, rule: str | float, n_center: int) -> float:
    """Star distance for a full 2^k factorial with ``n_center`` centre points."""
    f = 2**k
    if isinstance(rule, (int, float)) and not isinstance(rule, bool):
        return float(rule)
    if rule == "rotatable":
        return f**0.25
    if rule == "orthogonal":
        n = f + 2 * k + n_center
        return (f * (math.sqrt(n) - math.sqrt(f)) ** 2 / 4) ** 0.25
    if rule == "face-centred":
        return 1.0
    raise ValueError(f"unknown alpha '{rule}' (allowed: rotatable, orthogonal, face-centred or a number)")


def central_composite(k: int, alpha: str | float = "rotatable", variant: str = "circumscribed",
                      center_points: int = 1) -> tuple[NDArray[np.float64], CCDInfo]:
    """Coded CCD, shape (2^k + 2k + center_points, k): factorial, star, centre rows in that order.

    Coded +/-1 is the factor's low/high; ``inscribed`` scales the design so the star points sit at
    +/-1, ``faced`` puts them on the faces (alpha = 1).
    """
    if k < 2:
        raise ValueError("a central composite design needs at least 2 factors")
    a = 1.0 if variant == "faced" else ccd_alpha(k, alpha, center_points)
    cube = np.array(list(itertools.product([-1.0, 1.0], repeat=k)))[:, ::-1]
    star = np.zeros((2 * k, k))
    for i in range(k):
        star[2 * i, i] = -a
        star[2 * i + 1, i] = a
    center = np.zeros((center_points, k))
    design = np.vstack([cube, star, center])
    if variant == "inscribed":
        design = design / a
    elif variant not in ("circumscribed", "faced"):
        raise ValueError(f"unknown variant '{variant}' (allowed: circumscribed, inscribed, faced)")
    rule = "face-centred" if variant == "faced" else (alpha if isinstance(alpha, str) else "given")
    return design, CCDInfo(alpha=a, alpha_rule=str(rule), variant=variant, n_factorial=len(cube),
                           n_star=2 * k, n_center=center_points)


def to_physical(coded: NDArray[np.float64], low: NDArray[np.float64], high: NDArray[np.float64]) -> NDArray[np.float64]:
    """Coded -1/+1 -> low/high (linear; star points extrapolate)."""
    c = (np.asarray(high) + np.asarray(low)) / 2
    d = (np.asarray(high) - np.asarray(low)) / 2
    return c + np.asarray(coded) * d


def to_coded(x: NDArray[np.float64], low: NDArray[np.float64], high: NDArray[np.float64]) -> NDArray[np.float64]:
    c = (np.asarray(high) + np.asarray(low)) / 2
    d = (np.asarray(high) - np.asarray(low)) / 2
    return (np.asarray(x) - c) / d
