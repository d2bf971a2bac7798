"""EN 50318:2002 acceptance ranges for the reference model (../shared/reference/standards.md,
'verified': two independent public sources agree). A method is accepted when every quantity is
inside its range at both speeds."""

from __future__ import annotations

from pantocli.post.statistics import Statistics

# statistic name -> {speed_km_h: (low, high)}; units as in the names
RANGES: dict[str, dict[float, tuple[float, float]]] = {
    "mean_contact_force_N": {250.0: (110.0, 120.0), 300.0: (110.0, 120.0)},
    "std_contact_force_N": {250.0: (26.0, 31.0), 300.0: (32.0, 40.0)},
    "stat_max_contact_force_N": {250.0: (190.0, 210.0), 300.0: (210.0, 230.0)},
    "stat_min_contact_force_N": {250.0: (20.0, 40.0), 300.0: (-5.0, 20.0)},
    "max_contact_force_N": {250.0: (175.0, 210.0), 300.0: (190.0, 225.0)},
    "min_contact_force_N": {250.0: (50.0, 75.0), 300.0: (30.0, 55.0)},
    "max_support_uplift_mm": {250.0: (48.0, 55.0), 300.0: (55.0, 65.0)},
    "loss_of_contact_percent": {250.0: (0.0, 0.0), 300.0: (0.0, 0.0)},
}
SPEEDS_KM_H = (250.0, 300.0)


def compare(stats: Statistics, speed_km_h: float) -> list[tuple[str, float, float, float, bool]]:
    """(quantity, value, low, high, inside) for every quantity at one of the two speeds."""
    d = stats.as_dict()
    rows = []
    for name, by_speed in RANGES.items():
        lo, hi = by_speed[speed_km_h]
        v = d[name]
        rows.append((name, v, lo, hi, lo <= v <= hi))
    return rows
