"""Column names of a study's tables: the one place ``<name>@<v>kmh`` is spelled.

A run's row holds every statistic at every speed it ran (``std_contact_force_N@305kmh``; ``_p2``
for a trailing pantograph; ``@350-500m`` over a response's own window), PSD band powers
(``band_power_0_5Hz@305kmh``), and responses over several speeds give one output per speed
(``sigma@305kmh``)."""

from __future__ import annotations


def at_speed(name: str, speed_km_h: float) -> str:
    """``name@<v>kmh``: a value of ``name`` at one speed."""
    return f"{name}@{speed_km_h:g}kmh"


def stat_column(statistic: str, speed_km_h: float, pantograph: int = 1,
                window_m: tuple[float, float] | None = None) -> str:
    """Column name of a statistic in runs.csv, e.g. ``std_contact_force_N@305kmh`` (``_p2`` for others;
    over a response's own window ``std_contact_force_N@305kmh@350-500m``)."""
    sfx = "" if pantograph == 1 else f"_p{pantograph}"
    win = "" if window_m is None else f"@{window_m[0]:g}-{window_m[1]:g}m"
    return at_speed(f"{statistic}{sfx}", speed_km_h) + win


def band_column(lo: float, hi: float, speed_km_h: float) -> str:
    """Column of a PSD band power in runs.csv, e.g. ``band_power_0_5Hz@305kmh`` [N^2]."""
    return at_speed(f"band_power_{lo:g}_{hi:g}Hz", speed_km_h)
