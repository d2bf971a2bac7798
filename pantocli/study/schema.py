"""Study files (``studies/*.yaml``): a base run config, factors, responses and steps.

::

    name: ccd
    base_config: ../configs/s50-1-305.yaml     # relative to the study file
    seed: 20131015
    out: results/studies/ccd                   # relative to the working directory; --out wins
    factors:
      - {name: M1, path: pantograph.masses_kg[0], percent: 10}     # +/- 10 % of the base value
      - {name: K1, path: pantograph.stiffnesses_N_m[0], low: 11000, high: 13500}
    responses:
      - {name: sigma, statistic: std_contact_force_N, speed_km_h: 305}
    steps:
      - {type: ccd, name: ccd, factors: [M1, K1], alpha: rotatable, variant: circumscribed}
      - {type: fit-rsm, name: fit, design: ccd, responses: [sigma]}
      - {type: optimise-de, name: de, objective: surface, surface: fit, response: sigma}
"""

from __future__ import annotations

from pathlib import PurePath
from typing import Annotated, Any, Literal, Union

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, model_validator

from pantocli.config.schema import RunName
from pantocli.post.statistics import STATISTIC_NAMES
from pantocli.study.columns import at_speed


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Factor(_Frozen):
    """A design variable: a dotted config path and its range (absolute, or +/- percent of base)."""

    name: str = Field(description="Short name used in tables (e.g. M1).")
    path: str = Field(description="Dotted config path, e.g. pantograph.masses_kg[0].")
    low: float | None = Field(default=None, description="Lower level (absolute, config units).")
    high: float | None = Field(default=None, description="Upper level (absolute, config units).")
    percent: Annotated[float, Field(gt=0, lt=100)] | None = Field(
        default=None, description="Levels at base * (1 -/+ percent / 100) instead of low/high."
    )

    @model_validator(mode="after")
    def _range(self) -> Factor:
        absolute = self.low is not None or self.high is not None
        if absolute and self.percent is not None:
            raise ValueError("give either low and high, or percent, not both")
        if not absolute and self.percent is None:
            raise ValueError("give low and high, or percent")
        if absolute:
            if self.low is None or self.high is None:
                raise ValueError("give both low and high")
            if self.low >= self.high:
                raise ValueError(f"low ({self.low:g}) must be below high ({self.high:g}); did you swap them?")
        return self


class Response(_Frozen):
    """A statistic of summary.json for one pantograph, at one speed or aggregated over several
    (``speeds_km_h`` with ``aggregate``: the max, min or mean over them, or ``each``: one value
    per speed, named ``<name>@<v>kmh``)."""

    name: str = Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$", max_length=60,
                      description="Used in tables and as a column name: letters, digits, _.")
    statistic: Literal[STATISTIC_NAMES] = Field(description="A key of a pantograph's statistics.")  # type: ignore[valid-type]
    speed_km_h: Annotated[float, Field(gt=0)] | None = None
    speeds_km_h: list[Annotated[float, Field(gt=0)]] | None = Field(default=None, min_length=1)
    aggregate: Literal["max", "min", "mean", "each"] = Field(default="max", description="Over speeds_km_h.")
    pantograph: Annotated[int, Field(ge=1)] = Field(default=1, description="1 = leading.")
    window_m: tuple[Annotated[float, Field(ge=0, le=1e6)], Annotated[float, Field(ge=0, le=1e6)]] | None = Field(
        default=None, description="The statistic over this stretch of the line [m] (an overlap, say) instead of "
        "the base config's window; its columns in runs.csv end @<from>-<to>m.")

    @model_validator(mode="after")
    def _one_speed_field(self) -> Response:
        if (self.speed_km_h is None) == (self.speeds_km_h is None):
            raise ValueError("give speed_km_h, or speeds_km_h (with aggregate: max, min, mean or each)")
        if self.window_m is not None and self.window_m[1] <= self.window_m[0]:
            raise ValueError(f"window_m: [{self.window_m[0]:g}, {self.window_m[1]:g}] must run forward (from < to)")
        return self

    @property
    def speeds(self) -> tuple[float, ...]:
        return (self.speed_km_h,) if self.speed_km_h is not None else tuple(self.speeds_km_h or ())

    @property
    def outputs(self) -> list[str]:
        """The names of the values this response gives: itself, or one per speed with ``each``."""
        if self.speeds_km_h is not None and self.aggregate == "each":
            return [at_speed(self.name, v) for v in self.speeds_km_h]
        return [self.name]


class StepSchema(_Frozen):
    """The fields every step has; a step type's schema subclasses it with ``type: Literal[...]``
    and its own fields, and says what of the study it refers to (``cross_checks``, ``references``)
    and how ``--smoke`` shrinks it (``smoke``). :func:`register_step_schema` makes a subclass a
    ``type:`` that study files may name."""

    name: str | None = Field(default=None, description="Output subfolder; default: the step type.")

    @property
    def folder(self) -> str:
        return self.name or self.type  # type: ignore[attr-defined]

    def cross_checks(self, where: str, factors: list[str], responses: list[Response]) -> tuple[list[str], list[str]]:
        """The response names this step uses beyond ``responses:``, and its problems with the study's
        factors and responses (each line starting with ``where``)."""
        return [], []

    def references(self) -> list[tuple[str, str, tuple[str, ...]]]:
        """(field, step name, the step types it may be) of each earlier step this one reads."""
        return []

    def speeds(self) -> list[float]:
        """The speeds this step runs at besides its responses' [km/h] (a sweep's own)."""
        return []

    @classmethod
    def smoke(cls, data: dict[str, Any]) -> dict[str, Any]:
        """The fields that ``--smoke`` replaces in a step's raw data (where the study file's ``smoke:``
        block says nothing): tiny samples, few generations."""
        return {}


class PlackettBurmanStep(StepSchema):
    type: Literal["plackett-burman"]
    factors: list[str] | None = Field(default=None, description="Factor names; default: all.")
    responses: list[str] | None = None
    runs: Annotated[int, Field(ge=4)] | None = Field(default=None, description="Number of runs "
                                                     "(12, 20, 24, 28, 36, 44, or a power of 2); "
                                                     "default: the smallest that fits.")


class CCDStep(StepSchema):
    type: Literal["ccd"]
    factors: list[str] | None = None
    responses: list[str] | None = None
    alpha: Literal["rotatable", "orthogonal", "face-centred"] | Annotated[float, Field(gt=0)] = "rotatable"
    variant: Literal["circumscribed", "inscribed", "faced"] = "circumscribed"
    center_points: Annotated[int, Field(ge=1)] = Field(default=1, description="The simulator is "
                                                       "deterministic: one centre point suffices.")


class FitRSMStep(StepSchema):
    type: Literal["fit-rsm"]
    design: str = Field(description="Name of the design step whose runs.csv is fitted.")
    responses: list[str] | None = Field(default=None, description="Responses to fit; default: all of the design's.")

    def references(self):
        return [("design", self.design, ("plackett-burman", "ccd"))]


class Constraint(_Frozen):
    response: str
    max: float | None = None
    min: float | None = None

    @model_validator(mode="after")
    def _bound(self) -> Constraint:
        if self.max is None and self.min is None:
            raise ValueError("give max or min")
        return self


class OptimiseDEStep(StepSchema):
    type: Literal["optimise-de"]
    objective: Literal["surface", "simulator"] = Field(default="surface", description="Optimise on a "
                                                       "fitted surface or directly on the simulator.")
    surface: str | None = Field(default=None, description="Name of the fit-rsm step (objective: surface).")
    factors: list[str] | None = Field(default=None, description="Default: the surface's, or all.")
    response: str
    minimise: bool = True
    constraints: list[Constraint] = Field(default_factory=list)
    strategy: str = "rand1bin"
    mutation: Annotated[float, Field(gt=0, le=2)] | tuple[float, float] = 0.8
    recombination: Annotated[float, Field(ge=0, le=1)] = 0.9
    popsize: Annotated[int, Field(ge=4)] = 15
    maxiter: Annotated[int, Field(ge=1)] = 200
    tol: Annotated[float, Field(ge=0)] = 1e-8
    polish: bool = False
    verify: bool = Field(default=True, description="Run the simulator at a surface optimum.")
    penalty: Annotated[float, Field(gt=0)] = Field(default=1e3, description="Penalty per unit of "
                                                   "constraint violation.")

    @model_validator(mode="after")
    def _surface(self) -> OptimiseDEStep:
        if self.objective == "surface" and not self.surface:
            raise ValueError("an objective on the surface needs `surface:` (the name of a fit-rsm step)")
        return self

    def cross_checks(self, where, factors, responses):
        used = [self.response] + [c.response for c in self.constraints]
        problems = []
        for n in used:
            r = next((x for x in responses if x.name == n), None)
            if r is not None and len(r.outputs) > 1:
                problems.append(f"{where}: response '{n}' has one value per speed (aggregate: each); DE "
                                "needs one number: aggregate it (max, min or mean) or use an nsga2 step")
        return used, problems

    def references(self):
        return [("surface", self.surface, ("fit-rsm",))] if self.objective == "surface" and self.surface else []

    @classmethod
    def smoke(cls, data):
        return {"maxiter": 2, "popsize": 4, "polish": False} if data.get("objective") == "simulator" else {}


class Variant(_Frozen):
    name: str
    from_optimum: str | None = Field(default=None, description="Name of an optimise-de step.")
    set: dict[str, float] = Field(default_factory=dict, description="Dotted-path overrides.")


class SweepStep(StepSchema):
    type: Literal["sweep"]
    speeds_km_h: list[Annotated[float, Field(gt=0)]] = Field(min_length=1)
    variants: list[Variant] = Field(default_factory=lambda: [Variant(name="original")])

    def references(self):
        return [("variants.from_optimum", v.from_optimum, ("optimise-de",)) for v in self.variants if v.from_optimum]

    def speeds(self):
        return list(self.speeds_km_h)

    @classmethod
    def smoke(cls, data):
        return {"speeds_km_h": data["speeds_km_h"][:2]}


class _GlobalStep(StepSchema):
    factors: list[str] | None = Field(default=None, description="Factor names; default: all.")
    objective: Literal["simulator", "surface"] = Field(default="simulator", description="Evaluate on the FE "
                                                       "model, or on the surfaces of a fit-rsm step.")
    surface: str | None = Field(default=None, description="Name of the fit-rsm step (objective: surface).")

    @model_validator(mode="after")
    def _surface_named(self):
        if self.objective == "surface" and not self.surface:
            raise ValueError("an objective on the surface needs `surface:` (the name of a fit-rsm step)")
        return self

    def references(self):
        return [("surface", self.surface, ("fit-rsm",))] if self.objective == "surface" and self.surface else []


class MorrisStep(_GlobalStep):
    """Morris elementary effects (SALib): r trajectories of k + 1 points on a p-level grid."""

    type: Literal["morris"]
    responses: list[str] | None = None
    trajectories: Annotated[int, Field(ge=2, le=1000)] = Field(default=10, description="r, trajectories run.")
    levels: Annotated[int, Field(ge=2, le=20, multiple_of=2)] = Field(default=4, description="p, grid levels (even).")
    optimal_trajectories: Annotated[int, Field(ge=2)] | None = Field(
        default=None, description="Run this many of `candidates` trajectories, chosen for spread (Campolongo).")
    candidates: Annotated[int, Field(ge=3, le=1000)] | None = Field(default=None, description="Trajectories to "
                                                                    "choose the optimal ones from.")
    resamples: Annotated[int, Field(ge=10, le=100_000)] = 1000
    conf_level: Annotated[float, Field(gt=0.5, lt=1.0)] = 0.95

    @model_validator(mode="after")
    def _optimal(self) -> MorrisStep:
        if self.optimal_trajectories is not None:
            if self.candidates is None or self.candidates <= self.optimal_trajectories:
                raise ValueError(f"optimal_trajectories ({self.optimal_trajectories}) needs `candidates`, more "
                                 "trajectories to choose from (e.g. 4 times as many)")
            if self.optimal_trajectories != self.trajectories:
                raise ValueError("with optimal_trajectories, give trajectories the same number (the ones run)")
        return self

    @classmethod
    def smoke(cls, data):
        return {"trajectories": 2, "optimal_trajectories": None, "candidates": None}


class SobolStep(_GlobalStep):
    """Sobol' indices (SALib, Saltelli's sampling): first order, total, optionally second order."""

    type: Literal["sobol"]
    responses: list[str] | None = None
    n: Annotated[int, Field(ge=2, le=1 << 20)] = Field(default=64, description="Base sample N, a power of two: "
                                                       "N (k + 2) runs, N (2k + 2) with second order.")
    second_order: bool = False
    resamples: Annotated[int, Field(ge=10, le=100_000)] = 1000
    conf_level: Annotated[float, Field(gt=0.5, lt=1.0)] = 0.95

    @model_validator(mode="after")
    def _power_of_two(self) -> SobolStep:
        if self.n & (self.n - 1):
            raise ValueError(f"n: {self.n} is not a power of two; Sobol' sequences (SALib) need one: "
                             f"{1 << (self.n.bit_length() - 1)} or {1 << self.n.bit_length()}")
        return self

    @classmethod
    def smoke(cls, data):
        return {"n": 4} if data.get("objective", "simulator") == "simulator" else {"n": min(data.get("n", 64), 64)}


class Objective(_Frozen):
    response: str
    minimise: bool = True


class NSGA2Step(_GlobalStep):
    """Multi-objective optimisation (pymoo's NSGA-II): the Pareto front of two or more objectives."""

    type: Literal["nsga2"]
    objectives: list[Objective] = Field(min_length=1, description="Two or more values in all (a response with "
                                        "aggregate: each gives one per speed).")
    constraints: list[Constraint] = Field(default_factory=list)
    population: Annotated[int, Field(ge=4, le=10_000)] = 40
    generations: Annotated[int, Field(ge=1, le=10_000)] = 25
    reference_point: list[float] | None = Field(default=None, description="Hypervolume reference (one value per "
                                                "objective, minimised sense); default: 1.1 x the worst of the "
                                                "first generation's feasible points.")

    def cross_checks(self, where, factors, responses):
        n_obj = sum(len(next((x for x in responses if x.name == o.response), Response(
            name="x", statistic="std_contact_force_N", speed_km_h=1.0)).outputs) for o in self.objectives)
        problems = []
        if n_obj < 2:
            problems.append(f"{where}.objectives: {n_obj} objective value(s); NSGA-II needs two or more "
                            "(for one, use optimise-de)")
        if self.reference_point is not None and len(self.reference_point) != n_obj:
            problems.append(f"{where}.reference_point: {len(self.reference_point)} value(s) for {n_obj} objectives")
        return [o.response for o in self.objectives] + [c.response for c in self.constraints], problems

    @classmethod
    def smoke(cls, data):
        return {"population": 8, "generations": 2}


class Scatter(_Frozen):
    """sd_percent below 25 %: with the normal cut at 4 sd (see the uncertainty step) a draw stays
    positive, as masses, stiffnesses and dampings must."""

    sd_percent: Annotated[float, Field(gt=0, lt=25)] | None = None
    percent: Annotated[float, Field(gt=0, lt=100)] | None = None


class Tolerance(_Frozen):
    """Production scatter of one factor around the design value: normal (sd in % of the value) or
    uniform (+/- % of the value)."""

    factor: str
    normal: Scatter | None = None
    uniform: Scatter | None = None

    @model_validator(mode="after")
    def _one(self) -> Tolerance:
        if (self.normal is None) == (self.uniform is None):
            raise ValueError("give normal: {sd_percent: ...} or uniform: {percent: ...}")
        if self.normal is not None and self.normal.sd_percent is None:
            raise ValueError("normal needs sd_percent")
        if self.uniform is not None and self.uniform.percent is None:
            raise ValueError("uniform needs percent")
        return self


class DesignRef(_Frozen):
    """The design to scatter around: the original, a DE optimum, a Pareto point, or given values."""

    original: bool | None = None
    from_optimum: str | None = Field(default=None, description="Name of an optimise-de step.")
    from_pareto: str | None = Field(default=None, description="Name of an nsga2 step.")
    pick: str | None = Field(default=None, description="Which Pareto point: 'min:<objective>' or a row number.")
    set: dict[str, float] | None = Field(default=None, description="Factor name -> value.")

    @model_validator(mode="after")
    def _one(self) -> DesignRef:
        given = [x for x in (self.original, self.from_optimum, self.from_pareto, self.set) if x]
        if len(given) != 1:
            raise ValueError("give one of original: true, from_optimum, from_pareto (with pick) or set")
        if self.from_pareto and not self.pick:
            raise ValueError("from_pareto needs pick: 'min:<objective>' or a row number of pareto.csv")
        return self


class WavinessTolerance(_Frozen):
    """A random contact-wire height irregularity drawn anew for every sample (a flat spectrum in
    wavenumber over the band, scaled to the rms)."""

    rms_mm: Annotated[float, Field(gt=0, le=100.0)]
    wavelength_min_m: Annotated[float, Field(gt=0, le=1e4)]
    wavelength_max_m: Annotated[float, Field(gt=0, le=1e4)]

    @model_validator(mode="after")
    def _band(self) -> WavinessTolerance:
        if self.wavelength_max_m <= self.wavelength_min_m:
            raise ValueError(f"wavelength_max_m: the band must be [min, max] with max > min (given "
                             f"{self.wavelength_min_m:g} - {self.wavelength_max_m:g} m)")
        return self


class LineTolerances(_Frozen):
    """Installation tolerances of the line: every sample is a different line, drawn from its own
    seed (recorded in its row as line_seed)."""

    dropper_length_sd_mm: Annotated[float, Field(gt=0, le=1000.0)] | None = Field(
        default=None, description="Standard deviation of each dropper's length error [mm] (normal).")
    waviness: WavinessTolerance | None = Field(default=None, description="A random height irregularity.")

    @model_validator(mode="after")
    def _some(self) -> LineTolerances:
        if self.dropper_length_sd_mm is None and self.waviness is None:
            raise ValueError("give dropper_length_sd_mm, waviness or both")
        return self


class UncertaintyStep(_GlobalStep):
    """Monte Carlo or Latin hypercube over tolerances around a design: the spread of each response and
    the probability of failing each EN 50119 check."""

    type: Literal["uncertainty"]
    design: DesignRef = Field(default_factory=lambda: DesignRef(original=True))
    tolerances: list[Tolerance] = Field(default_factory=list)
    line: LineTolerances | None = Field(default=None, description="Installation tolerances of the line: a "
                                        "different line per sample (needs objective: simulator).")
    samples: Annotated[int, Field(ge=2, le=1_000_000)] = 200
    method: Literal["latin-hypercube", "monte-carlo"] = "latin-hypercube"
    responses: list[str] | None = None

    @model_validator(mode="after")
    def _something_scatters(self) -> UncertaintyStep:
        if not self.tolerances and self.line is None:
            raise ValueError("tolerances: give tolerances of factors, line tolerances (line:), or both")
        if self.line is not None and self.objective != "simulator":
            raise ValueError("line: line tolerances draw a different line per sample; they need objective: simulator "
                             "(a response surface knows one line)")
        return self

    def cross_checks(self, where, factors, responses):
        problems = []
        for j, t in enumerate(self.tolerances):
            if t.factor not in factors:
                problems.append(f"{where}.tolerances[{j}].factor: unknown factor '{t.factor}' (known: "
                                f"{', '.join(factors)})")
        for n in (self.design.set or {}):
            if n not in factors:
                problems.append(f"{where}.design.set: unknown factor '{n}' (known: {', '.join(factors)})")
        return [], problems

    def references(self):
        refs = super().references()
        if self.design.from_optimum:
            refs.append(("design.from_optimum", self.design.from_optimum, ("optimise-de",)))
        if self.design.from_pareto:
            refs.append(("design.from_pareto", self.design.from_pareto, ("nsga2",)))
        return refs

    @classmethod
    def smoke(cls, data):
        return {"samples": 8}


class Target(_Frozen):
    """A measured value to fit: a statistic at a speed, or the power of the filtered force in a band."""

    statistic: Literal[STATISTIC_NAMES] | None = None  # type: ignore[valid-type]
    band_Hz: tuple[Annotated[float, Field(ge=0)], Annotated[float, Field(gt=0)]] | None = Field(
        default=None, description="[lo, hi): the PSD of the filtered force integrated over it [N^2].")
    speed_km_h: Annotated[float, Field(gt=0)]
    value: float = Field(description="The measured value (statistic in its unit, band power in N^2).")
    weight: Annotated[float, Field(gt=0)] = 1.0
    uncertainty: Annotated[float, Field(gt=0, le=1e9)] | None = Field(
        default=None, description="Absolute uncertainty of the measured value, in its unit (N, mm, %, N^2): a run "
        "whose every target lies within its uncertainty is consistent with the measurement. Default: "
        "uncertainty_percent of the value, at least 1 N (force statistics), 1 mm (uplift), 0.5 % (loss of contact).")
    uncertainty_percent: Annotated[float, Field(gt=0, le=100)] = Field(
        default=5.0, description="The default uncertainty as a share of the value [%]: contact-force statistics of "
        "repeated passes of a line test scatter by a few per cent (band powers: give 10 or more).")

    @model_validator(mode="after")
    def _one(self) -> Target:
        if (self.statistic is None) == (self.band_Hz is None):
            raise ValueError("give statistic or band_Hz")
        if self.band_Hz is not None and self.band_Hz[0] >= self.band_Hz[1]:
            raise ValueError(f"band_Hz: [{self.band_Hz[0]:g}, {self.band_Hz[1]:g}] must increase")
        if self.value == 0:
            raise ValueError("value: 0 cannot be a target of a relative misfit")
        return self

    @property
    def label(self) -> str:
        what = self.statistic or f"band_power_{self.band_Hz[0]:g}_{self.band_Hz[1]:g}Hz"
        return at_speed(what, self.speed_km_h)

    @property
    def sigma(self) -> float:
        """The absolute uncertainty (given, or the documented default)."""
        if self.uncertainty is not None:
            return self.uncertainty
        floor = {"max_support_uplift_mm": 1.0, "loss_of_contact_percent": 0.5}.get(self.statistic or "", 1.0)
        share = self.uncertainty_percent / 100.0 * abs(self.value)
        return share if self.band_Hz is not None else max(share, floor)


class Measured(_Frozen):
    """Targets from a measured record: the statistics (and band powers) `panto compare` computes."""

    file: str = Field(description="The record (CSV), relative to the study file: a file in its folder or below "
                      "(no absolute path, no ..).")
    speed_km_h: Annotated[float, Field(gt=0)] | None = Field(default=None, description="Default: its header.")

    @model_validator(mode="after")
    def _beside_the_study(self) -> Measured:
        p = PurePath(self.file)
        if not self.file.strip() or p.is_absolute() or ".." in p.parts:
            raise ValueError("file: the record must be a file beside the study file or below it (a relative path "
                             "without ..), not an absolute path or one that climbs out")
        return self
    statistics: list[Literal[STATISTIC_NAMES]] = Field(  # type: ignore[valid-type]
        default_factory=lambda: ["mean_contact_force_N", "std_contact_force_N", "stat_max_contact_force_N",
                                 "stat_min_contact_force_N"])
    bands_Hz: list[tuple[float, float]] = Field(default_factory=list)
    weight: Annotated[float, Field(gt=0)] = 1.0
    uncertainty_percent: Annotated[float, Field(gt=0, le=100)] = Field(
        default=5.0, description="Each target's uncertainty as a share of its measured value [%] (floors as for "
        "targets).")


class CalibrateStep(StepSchema):
    """Fit unknown config values to measured statistics by DE on the simulator."""

    type: Literal["calibrate"]
    unknowns: list[str] = Field(min_length=1, description="Factor names: the config paths to fit, in their ranges.")
    targets: list[Target] = Field(default_factory=list)
    measured: Measured | None = None
    strategy: str = "rand1bin"
    mutation: Annotated[float, Field(gt=0, le=2)] | tuple[float, float] = 0.8
    recombination: Annotated[float, Field(ge=0, le=1)] = 0.9
    popsize: Annotated[int, Field(ge=4)] = 10
    maxiter: Annotated[int, Field(ge=1)] = 15
    tol: Annotated[float, Field(ge=0)] = 0.0
    profile_points: Annotated[int, Field(ge=3, le=101)] = Field(
        default=7, description="Runs per unknown in the identifiability profile.")
    refine_rounds: Annotated[int, Field(ge=0, le=20)] = Field(
        default=4, description="Bisection rounds that locate where each profile leaves the measurement's "
        "uncertainty (each halves the bracket: 4 rounds on 7 points, 1 % of the range), all in one batch a round.")

    @model_validator(mode="after")
    def _some_target(self) -> CalibrateStep:
        if not self.targets and self.measured is None:
            raise ValueError("give targets (a table) or measured (a record)")
        return self

    def cross_checks(self, where, factors, responses):
        return [], [f"{where}.unknowns[{j}]: unknown factor '{n}' (known: {', '.join(factors)})"
                    for j, n in enumerate(self.unknowns) if n not in factors]

    @classmethod
    def smoke(cls, data):
        return {"popsize": 4, "maxiter": 1, "profile_points": 3}


# the step types a study file may name: ``type:`` -> schema; :func:`register_step_schema` adds one
# (the registry of step types, :mod:`pantocli.steps.registry`, does so for each type it is given)
STEP_SCHEMAS: dict[str, type[StepSchema]] = {}


def step_tag(cls: type[StepSchema]) -> str:
    ann = cls.model_fields["type"].annotation
    args = getattr(ann, "__args__", ())
    if getattr(ann, "__origin__", None) is not Literal or len(args) != 1 or not isinstance(args[0], str):
        raise TypeError(f"{cls.__name__}.type must be Literal['<the step type>'], not {ann!r}")
    return args[0]


def _steps_annotation() -> Any:
    schemas = tuple(STEP_SCHEMAS.values())
    return list[Annotated[Union[schemas], Field(discriminator="type")]]  # noqa: UP007 (a union of a tuple)


def _relative_out(v: str | None) -> str | None:
    if v is None:
        return v
    p = PurePath(v)
    if not v.strip() or p.is_absolute() or ".." in p.parts or any(ord(c) < 32 for c in v):
        raise ValueError("must be a relative folder below the working directory (no leading /, no ..); give an "
                         "absolute folder on the command line with --out")
    return v


class Smoke(_Frozen):
    """How ``panto study NAME --smoke`` shrinks the study to a quick check of the whole chain."""

    set: dict[str, Any] = Field(default_factory=dict, description="Base config overrides (dotted paths), e.g. "
                                "a coarse mesh and a shorter line.")
    steps: dict[str, dict[str, Any]] = Field(default_factory=dict, description="Step name -> fields to replace "
                                             "(samples, populations, generations).")


class StudyConfig(_Frozen):
    """A whole study; ``steps`` run in order, each in its own subfolder."""

    name: RunName = Field(description="Names the default output folder results/studies/<name>.")
    base_config: str = Field(description="Run file, relative to the study file.")
    seed: Annotated[int, Field(ge=0)] = 12345
    jobs: Annotated[int, Field(ge=1)] | None = Field(default=None, description="Default: all cores.")
    solver: Literal["fast", "reference"] = "fast"
    out: Annotated[str | None, AfterValidator(_relative_out)] = Field(
        default=None, description="Output folder, relative to the working directory; default results/studies/<name>.")
    factors: list[Factor] = Field(min_length=1)
    responses: list[Response] = Field(min_length=1)
    steps: list[StepSchema] = Field(min_length=1)   # the union of STEP_SCHEMAS, set by register_step_schema
    smoke: Smoke | None = Field(default=None, description="The study in a smoke form (--smoke); default: a "
                                "coarse mesh and tiny samples.")

    @model_validator(mode="after")
    def _references(self) -> StudyConfig:
        fnames = [f.name for f in self.factors]
        rnames = [r.name for r in self.responses]
        problems = []
        for kind, names in (("factors", fnames), ("responses", rnames)):
            dup = {n for n in names if names.count(n) > 1}
            if dup:
                problems.append(f"{kind}: duplicate names {sorted(dup)}")
        seen: dict[str, str] = {}
        for i, st in enumerate(self.steps):
            where = f"steps[{i}]"
            for n in getattr(st, "factors", None) or []:
                if n not in fnames:
                    problems.append(f"{where}.factors: unknown factor '{n}' (known: {', '.join(fnames)})")
            rs = list(getattr(st, "responses", None) or [])
            more, step_problems = st.cross_checks(where, fnames, list(self.responses))
            rs += more
            problems += step_problems
            for n in rs:
                if n not in rnames:
                    problems.append(f"{where}: unknown response '{n}' (known: {', '.join(rnames)})")
            refs = st.references()
            for field, ref, types in refs:
                if seen.get(ref) not in types:
                    problems.append(f"{where}.{field}: '{ref}' is not an earlier step of type "
                                    f"{' or '.join(types)}")
            if st.folder in seen:
                problems.append(f"{where}.name: '{st.folder}' is used by an earlier step")
            seen[st.folder] = st.type
        if problems:
            raise ValueError("; ".join(problems))
        return self

    def factor(self, name: str) -> Factor:
        return next(f for f in self.factors if f.name == name)

    def response(self, name: str) -> Response:
        return next(r for r in self.responses if r.name == name)


def register_step_schema(cls: type[StepSchema]) -> str:
    """Make ``cls`` a step type that study files may name (its ``type:`` literal); a type of the same
    name is replaced. Returns the type's name."""
    if not (isinstance(cls, type) and issubclass(cls, StepSchema)):
        raise TypeError(f"{cls!r} is not a StepSchema subclass")
    tag = step_tag(cls)
    STEP_SCHEMAS[tag] = cls
    StudyConfig.model_fields["steps"].annotation = _steps_annotation()
    StudyConfig.model_rebuild(force=True)
    return tag


def unregister_step_schema(kind: str) -> None:
    """Forget a step type (a test's, a plugin's); study files may no longer name it."""
    STEP_SCHEMAS.pop(kind, None)
    StudyConfig.model_fields["steps"].annotation = _steps_annotation()
    StudyConfig.model_rebuild(force=True)


for _cls in (PlackettBurmanStep, CCDStep, FitRSMStep, OptimiseDEStep, SweepStep, MorrisStep, SobolStep, NSGA2Step,
             UncertaintyStep, CalibrateStep):
    register_step_schema(_cls)
