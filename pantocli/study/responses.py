"""Responses: the numbers a study reads off each run's statistics, at one speed or over several.

A run's row holds every statistic at every speed it ran, as ``<statistic>@<v>kmh`` columns (``_p2``
for a trailing pantograph, :func:`pantocli.study.runner.stat_column`). A response picks one
statistic, at one speed, or over several speeds: their max, min or mean, or each speed as its own
output (``sigma@305kmh``, ``sigma@380kmh``). The EN 50119 verdict at every listed speed is a pair
of such responses (Fm + 3 sigma, max over the speeds, below 350 N; Fm - 3 sigma, min, above 0).
"""

from __future__ import annotations

import math
from typing import Any

from pantocli.study.columns import stat_column
from pantocli.study.schema import Response


def speeds_of(responses: list[Response]) -> tuple[float, ...]:
    """Every speed the responses need, sorted: the speeds a run simulates."""
    return tuple(sorted({v for r in responses for v in r.speeds}))


def windows_of(responses: list[Response] | tuple[Response, ...]) -> tuple[tuple[float, float], ...]:
    """Every window of its own a response asks for, sorted: the runs evaluate their statistics
    over each (besides the base config's window)."""
    return tuple(sorted({tuple(r.window_m) for r in responses if r.window_m is not None}))


def outputs_of(responses: list[Response]) -> list[str]:
    return [o for r in responses for o in r.outputs]


def values(row: dict[str, Any], r: Response) -> dict[str, float]:
    """The response's output value(s) in a run's row (NaN where the run has none)."""
    per_speed = [row.get(stat_column(r.statistic, v, r.pantograph, r.window_m), float("nan")) for v in r.speeds]
    per_speed = [float(x) if x is not None else float("nan") for x in per_speed]
    if r.speed_km_h is not None:
        return {r.name: per_speed[0]}
    if r.aggregate == "each":
        return dict(zip(r.outputs, per_speed, strict=True))
    if any(math.isnan(x) for x in per_speed):
        return {r.name: float("nan")}
    if r.aggregate == "max":
        return {r.name: max(per_speed)}
    if r.aggregate == "min":
        return {r.name: min(per_speed)}
    return {r.name: sum(per_speed) / len(per_speed)}


def add_responses(row: dict[str, Any], responses: list[Response]) -> dict[str, Any]:
    """Write every response's outputs into the row (in place) and return it."""
    for r in responses:
        row.update(values(row, r))
    return row

