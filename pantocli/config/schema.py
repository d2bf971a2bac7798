"""Frozen, validated configuration models (SI units, unit in every name).

A run file names a catenary and a pantograph (files under ``configs/catenary`` and
``configs/pantograph``) and the run settings; :func:`pantocli.config.loader.load_config` resolves the
names into one :class:`SimulationConfig`, which is pure data: picklable, hashable through its JSON
dump, and the only input the model and solver layers take.
"""

from __future__ import annotations

import itertools
import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

PositiveFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class WireConfig(_Frozen):
    """A tensioned wire modelled as an Euler-Bernoulli beam in the vertical plane."""

    tension_N: PositiveFloat = Field(description="Axial tension [N].")
    line_density_kg_m: PositiveFloat = Field(description="Mass per unit length [kg/m].")
    bending_stiffness_Nm2: NonNegFloat | None = Field(
        default=None, description="Bending stiffness EI [N m^2]; or give E and area."
    )
    youngs_modulus_Pa: PositiveFloat | None = Field(
        default=None, description="Young's modulus E [Pa] (with area_m2, and second_moment_m4 or a "
        "solid round section)."
    )
    area_m2: PositiveFloat | None = Field(default=None, description="Cross-section area [m^2].")
    second_moment_m4: PositiveFloat | None = Field(
        default=None, description="Second moment of area [m^4]; default: solid round section of area_m2."
    )

    @model_validator(mode="after")
    def _stiffness_given(self) -> WireConfig:
        if self.bending_stiffness_Nm2 is None and (self.youngs_modulus_Pa is None or self.area_m2 is None):
            raise ValueError("give bending_stiffness_Nm2, or youngs_modulus_Pa and area_m2")
        if self.bending_stiffness_Nm2 is not None and self.youngs_modulus_Pa is not None:
            raise ValueError("give either bending_stiffness_Nm2 or youngs_modulus_Pa, not both")
        return self

    @property
    def EI_Nm2(self) -> float:
        """Bending stiffness [N m^2]."""
        if self.bending_stiffness_Nm2 is not None:
            return self.bending_stiffness_Nm2
        assert self.youngs_modulus_Pa is not None and self.area_m2 is not None
        i_m4 = self.second_moment_m4 if self.second_moment_m4 is not None else self.area_m2**2 / (4 * math.pi)
        return self.youngs_modulus_Pa * i_m4

    @property
    def wave_speed_m_s(self) -> float:
        """Transverse wave speed sqrt(T / rho) [m/s]."""
        return math.sqrt(self.tension_N / self.line_density_kg_m)


class SteadyArmConfig(_Frozen):
    """Registration (steady) arm holding the contact wire at each intermediate support."""

    mass_kg: NonNegFloat = Field(description="Arm mass lumped on the contact-wire node [kg].")
    stiffness_N_m: NonNegFloat = Field(description="Vertical spring to ground [N/m].")
    hold: Literal["design_height", "spring_only"] = Field(
        default="design_height",
        description="design_height: preloaded so the wire sits at design height in the static state "
        "(spring unstretched there); spring_only: the spring is unstretched at design height and "
        "carries no preload, so the wire sags at the support.",
    )


class CatenaryConfig(_Frozen):
    """A simple catenary: contact and messenger wire, droppers, supports, steady arms."""

    name: str = Field(description="Label used in outputs.")
    n_spans: Annotated[int, Field(ge=1)] = Field(description="Number of spans.")
    span_length_m: PositiveFloat = Field(description="Span length [m].")
    encumbrance_m: PositiveFloat = Field(description="System height at the supports [m].")
    contact_wire: WireConfig
    messenger_wire: WireConfig
    dropper_positions_m: list[PositiveFloat] = Field(
        min_length=1, description="Dropper positions from the span's first support [m], increasing."
    )
    dropper_stiffness_N_m: PositiveFloat = Field(description="Dropper stiffness in tension [N/m]; 0 in "
                                                 "compression.")
    dropper_line_density_kg_m: NonNegFloat = Field(
        default=0.0, description="Dropper mass per length [kg/m]; half lumped at each end."
    )
    contact_clamp_mass_kg: NonNegFloat = Field(default=0.0, description="Dropper clamp on the contact "
                                               "wire [kg].")
    messenger_clamp_mass_kg: NonNegFloat = Field(default=0.0, description="Dropper clamp on the messenger "
                                                 "[kg].")
    messenger_support_stiffness_N_m: PositiveFloat = Field(description="Vertical messenger support "
                                                           "spring at each support [N/m].")
    steady_arm: SteadyArmConfig
    presag_m: NonNegFloat = Field(default=0.0, description="Contact-wire pre-sag at mid-span [m] "
                                  "(parabolic profile through the droppers).")
    stagger_m: NonNegFloat = Field(default=0.0, description="Lateral stagger at supports, alternating "
                                   "+/- [m].")

    @model_validator(mode="after")
    def _droppers_inside(self) -> CatenaryConfig:
        pos = self.dropper_positions_m
        if any(b <= a for a, b in itertools.pairwise(pos)):
            raise ValueError(f"dropper_positions_m must increase strictly (given {pos})")
        if pos[-1] >= self.span_length_m:
            raise ValueError(
                f"dropper_positions_m: last dropper ({pos[-1]} m) must lie inside the span "
                f"(span_length_m = {self.span_length_m} m)"
            )
        return self

    @property
    def length_m(self) -> float:
        """Total line length [m]."""
        return self.n_spans * self.span_length_m


class AerodynamicConfig(_Frozen):
    """Aerodynamic uplift F = a v^2 + b v + c, v in m/s, acting on the static-force mass."""

    a_N_s2_m2: float = 0.0
    b_N_s_m: float = 0.0
    c_N: float = 0.0

    def force_N(self, speed_m_s: float) -> float:
        return self.a_N_s2_m2 * speed_m_s**2 + self.b_N_s_m * speed_m_s + self.c_N


class PantographConfig(_Frozen):
    """A chain of lumped masses, head first, each with a spring and damper below it."""

    name: str = Field(description="Label used in outputs.")
    masses_kg: list[PositiveFloat] = Field(min_length=1, description="Masses, head first [kg].")
    stiffnesses_N_m: list[NonNegFloat] = Field(description="Spring below each mass [N/m].")
    dampings_Ns_m: list[NonNegFloat] = Field(description="Damper below each mass [N s/m].")
    static_force_N: PositiveFloat = Field(description="Static uplift force [N].")
    static_force_mass: Annotated[int, Field(ge=0)] = Field(
        description="Index of the mass the static force acts on (0 = head)."
    )
    aerodynamic: AerodynamicConfig = Field(default_factory=AerodynamicConfig)

    @model_validator(mode="after")
    def _lengths(self) -> PantographConfig:
        n = len(self.masses_kg)
        for field in ("stiffnesses_N_m", "dampings_Ns_m"):
            if len(getattr(self, field)) != n:
                raise ValueError(f"{field} needs one value per mass ({n}), given {len(getattr(self, field))}")
        if self.static_force_mass >= n:
            raise ValueError(f"static_force_mass must be below the number of masses ({n}), given "
                             f"{self.static_force_mass}")
        if all(k == 0 for k in self.stiffnesses_N_m[:-1]) and n > 1:
            raise ValueError("the masses above the bottom one need springs between them")
        return self


class TrainConfig(_Frozen):
    """Pantographs on the train, leading first."""

    pantograph_offsets_m: list[NonNegFloat] = Field(
        default_factory=lambda: [0.0],
        description="Distance of each pantograph behind the leading one [m]; first is 0.",
    )

    @model_validator(mode="after")
    def _order(self) -> TrainConfig:
        off = self.pantograph_offsets_m
        if not off or off[0] != 0.0:
            raise ValueError("pantograph_offsets_m must start with 0 (the leading pantograph)")
        if any(b <= a for a, b in itertools.pairwise(off)):
            raise ValueError(f"pantograph_offsets_m must increase strictly (given {off})")
        return self


class RunSettings(_Frozen):
    """Discretisation, integrator, contact, damping and evaluation."""

    speeds_km_h: list[PositiveFloat] = Field(min_length=1, description="Train speed(s) [km/h].")
    element_length_m: PositiveFloat = Field(default=0.25, description="Target beam element length [m].")
    time_step_s: PositiveFloat = Field(default=1e-3, description="Time step [s].")
    integrator: Literal["newmark", "hht"] = Field(
        default="newmark", description="newmark: average acceleration; hht: HHT-alpha."
    )
    hht_alpha: Annotated[float, Field(ge=0.0, le=1.0 / 3.0)] = Field(
        default=0.05, description="HHT numerical damping alpha in [0, 1/3] (used with integrator: hht)."
    )
    contact_stiffness_N_m: PositiveFloat = Field(default=50_000.0, description="Penalty contact "
                                                 "stiffness [N/m].")
    rayleigh_mass_1_s: NonNegFloat = Field(default=0.0, description="Rayleigh mass coefficient [1/s].")
    rayleigh_stiffness_s: NonNegFloat = Field(default=0.0, description="Rayleigh stiffness coefficient "
                                              "[s] (wires and supports, droppers excluded).")
    window_spans: tuple[int, int] = Field(description="First and last span of the evaluation window, "
                                          "1-based, inclusive.")
    filter_cutoff_Hz: PositiveFloat = Field(default=20.0, description="Low-pass cutoff [Hz].")
    filter_order: Annotated[int, Field(ge=1, le=12)] = Field(
        default=6, description="Order of the Butterworth prototype, applied forward and backward "
        "(zero phase; the magnitude response is the prototype's squared)."
    )
    start_position_m: float = Field(default=0.0, description="Leading pantograph position at t = 0 [m].")
    end_position_m: float | None = Field(default=None, description="Leading pantograph position at "
                                         "the end [m]; default: the end of the line.")
    gravity_m_s2: PositiveFloat = Field(default=9.81, description="Gravitational acceleration [m/s^2].")


class SimulationConfig(_Frozen):
    """Everything one simulation needs, with the pieces resolved."""

    name: str = Field(description="Label used for the result folder.")
    catenary: CatenaryConfig
    pantograph: PantographConfig
    train: TrainConfig = Field(default_factory=TrainConfig)
    run: RunSettings

    @model_validator(mode="after")
    def _consistent(self) -> SimulationConfig:
        cat, run = self.catenary, self.run
        first, last = run.window_spans
        if not (1 <= first <= last <= cat.n_spans):
            raise ValueError(
                f"run.window_spans: [{first}, {last}] is outside the line: allowed 1 <= first <= last "
                f"<= catenary.n_spans ({cat.n_spans})"
            )
        end = cat.length_m if run.end_position_m is None else run.end_position_m
        win_a, win_b = (first - 1) * cat.span_length_m, last * cat.span_length_m
        if run.start_position_m > win_a:
            raise ValueError(f"run.start_position_m: {run.start_position_m} m lies after the window's "
                             f"start ({win_a} m); start earlier or move run.window_spans")
        if end < win_b or end > cat.length_m:
            raise ValueError(f"run.end_position_m: {end} m must lie between the window's end ({win_b} m) "
                             f"and the end of the line ({cat.length_m} m)")
        v_max = max(run.speeds_km_h) / 3.6
        h_min = _min_element_m(cat, run.element_length_m)
        dt_mesh = h_min / v_max
        dt_filter = 1.0 / (20.0 * run.filter_cutoff_Hz)
        if run.time_step_s > min(dt_mesh, dt_filter):
            raise ValueError(
                f"run.time_step_s: {run.time_step_s:g} s is too large: the pantograph must cross at most "
                f"one element per step (h / v = {dt_mesh:.3g} s at {max(run.speeds_km_h):g} km/h) and a "
                f"period at the filter cutoff needs 20 steps ({dt_filter:.3g} s)"
            )
        return self

    def updated(self, changes: dict[str, object]) -> SimulationConfig:
        """A revalidated copy with dotted-path fields replaced (``{"pantograph.masses_kg[0]": 5.4}``)."""
        from pantocli.config.loader import apply_overrides

        data = apply_overrides(self.model_dump(mode="json"), changes, source="override")
        return SimulationConfig.model_validate(data)


def _min_element_m(cat: CatenaryConfig, element_length_m: float) -> float:
    """Shortest element the mesher makes (each gap between supports and droppers is split into
    equal elements no longer than ``element_length_m``) [m]."""
    pts = [0.0, *cat.dropper_positions_m, cat.span_length_m]
    gaps = [b - a for a, b in itertools.pairwise(pts)]
    return min(g / max(1, math.ceil(g / element_length_m - 1e-9)) for g in gaps)
