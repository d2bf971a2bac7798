"""Design points -> runs: the one place where a step's factor values become a :class:`RunSpec`.

A :class:`PointRuns` holds what every run of a step shares (the base config, the config path of
each factor, the speeds and windows its responses need, the solver, PSD bands); ``spec`` makes
the run of one point. Designs, DE on the simulator, the global steps' evaluations and the
calibration all build their runs through it (picklable: DE's objective carries it to workers).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from pantocli.study.responses import speeds_of, windows_of
from pantocli.study.runner import RunSpec


@dataclass(frozen=True)
class PointRuns:
    base: dict[str, Any]
    paths: tuple[tuple[str, str], ...]                # (factor name, config path), in the points' column order
    speeds_km_h: tuple[float, ...]
    solver: str = "fast"
    windows_m: tuple[tuple[float, float], ...] = ()
    bands_Hz: tuple[tuple[float, float], ...] = ()
    fixed: tuple[tuple[str, float], ...] = ()       # (config path, value) held at every point

    @classmethod
    def of(cls, study, names: list[str], responses: list[Any], fixed: dict[str, float] | None = None) -> PointRuns:
        """The runs of a study's points over the factors ``names``, for ``responses``."""
        cfg = study.config
        return cls(base=study.base.model_dump(mode="json"), paths=tuple((n, cfg.factor(n).path) for n in names),
                   speeds_km_h=speeds_of(responses), solver=cfg.solver, windows_m=windows_of(responses),
                   fixed=tuple((fixed or {}).items()))

    @property
    def names(self) -> list[str]:
        return [n for n, _ in self.paths]

    def values(self, x) -> dict[str, float]:
        """A point (a sequence in the factors' order) as {factor: value}."""
        return {n: float(v) for (n, _), v in zip(self.paths, x, strict=True)}

    def spec(self, run_id: str, values: dict[str, float], meta: dict[str, Any] | None = None,
             extra: dict[str, Any] | None = None) -> RunSpec:
        """The run of the point ``values`` ({factor: value}); ``meta``: its row's own columns
        (default: the values), ``extra``: more overrides (a sample's line)."""
        path = dict(self.paths)
        overrides = {**dict(self.fixed), **{path[n]: float(v) for n, v in values.items()}, **(extra or {})}
        return RunSpec(run_id=run_id, base=self.base, overrides=overrides, speeds_km_h=self.speeds_km_h,
                       solver=self.solver, meta=dict(values) if meta is None else meta, bands_Hz=self.bands_Hz,
                       windows_m=self.windows_m)
