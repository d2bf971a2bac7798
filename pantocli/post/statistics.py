"""Contact-force statistics over the evaluation window, and the standards' checks.

Filter: a Butterworth low-pass of order ``filter_order`` (the order of the analogue prototype, as
``scipy.signal.butter`` takes it) applied forward and backward (``sosfiltfilt``): zero phase, and a
magnitude response that is the prototype's squared -- for order 6 a 12th-order roll-off, -6.02 dB
at the cutoff. This is what MATLAB's ``filtfilt(butter(6, ...))`` does, as in the seed paper;
:mod:`pantocli.post.filters` computes it as ``scipy.signal`` does, without its import cost.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

import numpy as np
from numpy.typing import NDArray

from pantocli.config.schema import WINDOW_TOL_M, SimulationConfig
from pantocli.post.filters import butter_sos, sosfiltfilt
from pantocli.solve.common import SimulationResult

EN50119_MAX_N = 350.0
WAVE_SPEED_WARNING_RATIO = 0.7


def lowpass(force_N: NDArray[np.float64], dt_s: float, cutoff_Hz: float, order: int) -> NDArray[np.float64]:
    """Zero-phase Butterworth low-pass along axis 0."""
    return sosfiltfilt(butter_sos(order, cutoff_Hz, 1.0 / dt_s), force_N)


@dataclass(frozen=True)
class Statistics:
    """Statistics of one pantograph's contact force over the window [N, %, mm]."""

    mean_contact_force_N: float = field(metadata={"label": "Fm [N]"})
    std_contact_force_N: float = field(metadata={"label": "sigma [N]"})
    stat_max_contact_force_N: float = field(metadata={"label": "Fm+3s [N]"})
    stat_min_contact_force_N: float = field(metadata={"label": "Fm-3s [N]"})
    max_contact_force_N: float = field(metadata={"label": "max [N]"})
    min_contact_force_N: float = field(metadata={"label": "min [N]"})
    loss_of_contact_percent: float = field(metadata={"label": "loss [%]"})
    max_support_uplift_mm: float = field(metadata={"label": "uplift [mm]"})

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


STATISTIC_NAMES = tuple(Statistics.__dataclass_fields__)
# the console's short label of each (its first word also names it in `panto compare --tolerance`)
STATISTIC_LABELS = {f.name: f.metadata["label"] for f in fields(Statistics)}


def window_m(config: SimulationConfig) -> tuple[float, float]:
    """Evaluation window in pantograph position [m]."""
    return config.window_m()


def statistics(config: SimulationConfig, res: SimulationResult, filtered_N: NDArray[np.float64],
               p: int, window: tuple[float, float] | None = None) -> Statistics:
    """Statistics of pantograph p over the run's window, or over ``window`` [m] (population
    standard deviation)."""
    a, b = window_m(config) if window is None else window
    pos = res.position_m[:, p]
    inside = (pos >= a - WINDOW_TOL_M) & (pos <= b + WINDOW_TOL_M)
    fw = filtered_N[inside, p]
    raw = res.contact_force_N[inside, p]
    sup_in = (res.support_x_m >= a - WINDOW_TOL_M) & (res.support_x_m <= b + WINDOW_TOL_M)
    # rise at the window's steady arms while this pantograph is in the window (with several
    # pantographs each gets its own passage; for one, this is the largest rise of the whole run)
    rise = res.support_height_m[inside][:, sup_in] - res.support_height_m[0, sup_in]
    uplift = float(np.max(rise)) * 1e3 if rise.size else 0.0
    return window_statistics(fw, raw, uplift)


def window_statistics(filtered_N: NDArray[np.float64], raw_N: NDArray[np.float64],
                      max_support_uplift_mm: float) -> Statistics:
    """The statistics of a window's samples (filtered and raw contact force; population standard
    deviation): the one place each is computed, for a run and for a measured record alike."""
    mean = float(np.mean(filtered_N))
    std = float(np.std(filtered_N))
    return Statistics(
        mean_contact_force_N=mean,
        std_contact_force_N=std,
        stat_max_contact_force_N=mean + 3 * std,
        stat_min_contact_force_N=mean - 3 * std,
        max_contact_force_N=float(np.max(filtered_N)),
        min_contact_force_N=float(np.min(filtered_N)),
        loss_of_contact_percent=100.0 * float(np.mean(raw_N <= 0.0)),
        max_support_uplift_mm=max_support_uplift_mm,
    )


def checks(config: SimulationConfig, stats: Statistics, speed_km_h: float) -> dict[str, object]:
    """EN 50119, EN 50367 and wave-speed checks for one pantograph at one speed."""
    cw, mw = config.catenary.contact_wire, config.catenary.messenger_wire
    c = cw.wave_speed_m_s
    ratio = speed_km_h / 3.6 / c
    upper = 0.00097 * speed_km_h**2 + 70.0
    c_comb = math.sqrt((cw.tension_N + mw.tension_N) / (cw.line_density_kg_m + mw.line_density_kg_m))
    en50119_max = stats.stat_max_contact_force_N < EN50119_MAX_N
    en50119_min = stats.stat_min_contact_force_N > 0.0
    return {
        "en50119_stat_max_below_350_N": en50119_max,
        "en50119_stat_min_positive": en50119_min,
        "en50119_pass": en50119_max and en50119_min,
        "en50367_mean_upper_limit_N": upper,
        "en50367_mean_below_upper_limit": stats.mean_contact_force_N <= upper,
        "en50367_target_mean_N_indicative": 0.00047 * speed_km_h**2 + 90.0,
        "contact_wire_wave_speed_m_s": c,
        "combined_wave_speed_m_s": c_comb,
        "speed_over_wave_speed": ratio,
        "wave_speed_warning": ratio >= WAVE_SPEED_WARNING_RATIO,
    }
