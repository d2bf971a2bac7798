"""Frozen, validated configuration models (SI units, unit in every name).

A run file names a catenary and a pantograph (files under ``configs/catenary`` and
``configs/pantograph``) and the run settings; :func:`pantocli.config.loader.load_config` resolves the
names into one :class:`SimulationConfig`, which is pure data: picklable, hashable through its JSON
dump, and the only input the model and solver layers take.
"""

from __future__ import annotations

import itertools
import math
import re
from typing import Annotated, ClassVar, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Discriminator, Field, Tag, model_validator

from pantocli.config.overrides import apply_overrides

PositiveFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]


def _within(lo: float | None, hi: float, *, strict_lo: bool = True):
    """A float in (lo, hi] (or [lo, hi]). The upper bounds below are orders of magnitude beyond any
    overhead line or pantograph: they catch a slipped exponent before it becomes hours of
    computation or overflow, not unusual designs."""
    if lo is None:
        return Annotated[float, Field(ge=-hi, le=hi)]
    return Annotated[float, Field(gt=lo, le=hi)] if strict_lo else Annotated[float, Field(ge=lo, le=hi)]


def _label(v: str) -> str:
    if not v.strip() or len(v) > 200 or any(ord(ch) < 32 or ord(ch) == 127 for ch in v):
        raise ValueError("must be a one-line label of 1 to 200 printable characters")
    return v


_RUN_NAME = re.compile(r"^[A-Za-z0-9_+-][A-Za-z0-9._+-]{0,99}$")


def _matching(pattern: re.Pattern, message: str):
    """A validator: the text matches ``pattern``, or the error says what is allowed."""
    def check(v: str) -> str:
        if not pattern.match(v):
            raise ValueError(message)
        return v
    return check


_run_name = _matching(_RUN_NAME, "must be one plain folder name (it names results/<name>): 1 to 100 letters, digits "
                      "and . _ + -, not starting with a dot; no / or ..")


Label = Annotated[str, AfterValidator(_label)]
RunName = Annotated[str, AfterValidator(_run_name)]


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class WireConfig(_Frozen):
    """A tensioned wire modelled as an Euler-Bernoulli beam in the vertical plane."""

    tension_N: _within(0, 1e6) = Field(description="Axial tension [N] (at most 1 MN).")
    line_density_kg_m: _within(0, 100.0) = Field(description="Mass per unit length [kg/m] (at most 100).")
    bending_stiffness_Nm2: _within(0, 1e7, strict_lo=False) | None = Field(
        default=None, description="Bending stiffness EI [N m^2]; or give E and area."
    )
    youngs_modulus_Pa: _within(0, 1e13) | None = Field(
        default=None, description="Young's modulus E [Pa] (with area_m2, and second_moment_m4 or a "
        "solid round section)."
    )
    area_m2: _within(0, 1e-2) | None = Field(default=None, description="Cross-section area [m^2].")
    second_moment_m4: _within(0, 1e-4) | None = Field(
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

    mass_kg: _within(0, 1e3, strict_lo=False) = Field(description="Arm mass lumped on the contact-wire node [kg].")
    stiffness_N_m: _within(0, 1e9, strict_lo=False) = Field(description="Vertical spring to ground [N/m].")
    hold: Literal["design_height", "spring_only"] = Field(
        default="design_height",
        description="design_height: preloaded so the wire sits at design height in the static state "
        "(spring unstretched there); spring_only: the spring is unstretched at design height and "
        "carries no preload, so the wire sags at the support.",
    )


class SpanConfig(_Frozen):
    """One span of a line given span by span: its length and, where it differs from the
    catenary's, its droppers, system height, pre-sag and the contact wire's design height at the
    span's first support."""

    length_m: _within(0, 500.0) = Field(description="Span length [m].")
    dropper_positions_m: list[PositiveFloat] | None = Field(
        default=None, min_length=1, max_length=100,
        description="Dropper positions from the span's first support [m], increasing; default: the catenary's.")
    encumbrance_m: _within(0, 20.0) | None = Field(
        default=None, description="System height at the span's first support [m]; default: the catenary's.")
    presag_m: _within(0, 10.0, strict_lo=False) | None = Field(
        default=None, description="Pre-sag at mid-span [m]; default: the catenary's.")
    support_height_m: _within(None, 5.0) = Field(
        default=0.0, description="Design height of the contact wire at the span's first support, relative to the "
        "line's working height [m] (+ up; a height change under a bridge, or an out-of-running wire raised towards "
        "its anchor at an overlap); for the first span its first support is the anchor.")
    dropper_heights_m: list[_within(None, 5.0)] | None = Field(
        default=None, min_length=1, max_length=100,
        description="Design height of the contact wire at each of the span's droppers [m] (an overlap's wire "
        "leaving or joining the running height); default: the straight line between the span's support heights "
        "less the pre-sag parabola.")


class StitchWireConfig(_Frozen):
    """A stitch wire at each intermediate support: a tensioned wire clamped to the messenger at
    equal distances either side of the support, carrying the stitch droppers (which hold the
    contact wire near the support and even out the elasticity there)."""

    length_m: _within(0, 500.0) = Field(description="Length between its two clamps on the messenger [m] "
                                        "(typically 14 - 18 m), centred on the support.")
    tension_N: _within(0, 1e5) = Field(description="Tension [N] (typically 2 - 3.5 kN).")
    line_density_kg_m: _within(0, 10.0) = Field(description="Mass per length [kg/m].")
    bending_stiffness_Nm2: _within(0, 1e5, strict_lo=False) | None = Field(
        default=None, description="Bending stiffness EI [N m^2] (a stranded wire: small); or give E and area; "
        "default 0.")
    youngs_modulus_Pa: _within(0, 1e13) | None = Field(default=None, description="Young's modulus E [Pa] (with "
                                                        "area_m2: a solid round section).")
    area_m2: _within(0, 1e-2) | None = Field(default=None, description="Cross-section area [m^2].")
    dropper_positions_m: list[_within(None, 50.0)] = Field(
        min_length=1, max_length=20, description="Stitch droppers' positions from the support [m] (- before it, "
        "+ after it), increasing, strictly inside the stitch wire.")
    supports: list[Annotated[int, Field(ge=1)]] | None = Field(
        default=None, description="Which supports are stitched, counted from the first anchor (0) (default: every "
        "intermediate support).")

    @property
    def EI_Nm2(self) -> float:
        """Bending stiffness [N m^2]."""
        if self.bending_stiffness_Nm2 is not None:
            return self.bending_stiffness_Nm2
        if self.youngs_modulus_Pa is not None and self.area_m2 is not None:
            return self.youngs_modulus_Pa * self.area_m2**2 / (4 * math.pi)
        return 0.0

    @model_validator(mode="after")
    def _droppers_on_it(self) -> StitchWireConfig:
        if self.bending_stiffness_Nm2 is not None and self.youngs_modulus_Pa is not None:
            raise ValueError("give either bending_stiffness_Nm2 or youngs_modulus_Pa (with area_m2), not both")
        if (self.youngs_modulus_Pa is None) != (self.area_m2 is None):
            raise ValueError("youngs_modulus_Pa and area_m2 go together")
        pos, half = self.dropper_positions_m, self.length_m / 2
        if any(b <= a for a, b in itertools.pairwise(pos)):
            raise ValueError(f"dropper_positions_m: stitch droppers must increase strictly (given {pos})")
        bad = [p for p in pos if not -half < p < half] + [p for p in pos if p == 0.0]
        if bad:
            raise ValueError(f"dropper_positions_m: the stitch dropper at {bad[0]:g} m lies behind the stitch wire's end "
                             f"(its clamps are at +/- {half:g} m from the support) or at the support itself; allowed "
                             f"strictly between -{half:g} and {half:g} m, not 0")
        return self


class PointMassConfig(_Frozen):
    """A concentrated mass on the contact wire (a section insulator, a clamp, a feeder connection)."""

    position_m: _within(0, 1e6) = Field(description="Position along the line [m], inside the line.")
    mass_kg: _within(0, 1e3) = Field(description="Mass [kg], lumped on the contact wire's node there.")
    length_m: _within(0, 50.0, strict_lo=False) = Field(
        default=0.0, description="Length of the part [m] (a section insulator's runners); with "
        "bending_stiffness_Nm2, the contact wire's bending stiffness over it is replaced by the part's.")
    bending_stiffness_Nm2: _within(0, 1e7) | None = Field(
        default=None, description="Bending stiffness of the part over its length [N m^2] (needs length_m > 0).")
    label: Label | None = Field(default=None, description="What it is (outputs name it).")

    @model_validator(mode="after")
    def _stiff_needs_length(self) -> PointMassConfig:
        if self.bending_stiffness_Nm2 is not None and self.length_m <= 0:
            raise ValueError(f"length_m: a bending stiffness of its own needs the part's length (given "
                             f"{self.length_m:g} m); allowed > 0")
        return self


class WornSectionConfig(_Frozen):
    """A stretch of worn contact wire: a remaining cross-section fraction, from which the local line
    density (proportional to the area) and bending stiffness follow."""

    from_m: _within(0, 1e6, strict_lo=False) = Field(description="Start of the worn stretch along the line [m].")
    to_m: _within(0, 1e6) = Field(description="End of the worn stretch [m].")
    remaining_area_fraction: _within(0, 1.0) = Field(
        description="Remaining cross-section over the original (0 < f <= 1). The line density scales with f; "
        "the bending stiffness with f^2 (a round section of the remaining area: I = A^2 / (4 pi)).")

    @model_validator(mode="after")
    def _ordered(self) -> WornSectionConfig:
        if self.to_m <= self.from_m:
            raise ValueError(f"to_m: the worn stretch must end after it starts (from_m = {self.from_m:g} m, "
                             f"to_m = {self.to_m:g} m)")
        return self


class ProfileConfig(_Frozen):
    """A measured height deviation of the contact wire along the line (a measuring car's record)."""

    source: Label = Field(description="Where the profile came from (the CSV file named by profile_csv).")
    position_m: list[float] = Field(min_length=2, max_length=2_000_000, description="Positions [m], increasing.")
    deviation_mm: list[_within(None, 1000.0)] = Field(description="Height deviation at each position [mm], + up.")

    @model_validator(mode="after")
    def _increasing(self) -> ProfileConfig:
        x = self.position_m
        if len(self.deviation_mm) != len(x):
            raise ValueError(f"deviation_mm: one value per position ({len(x)}), given {len(self.deviation_mm)}")
        bad = next((i for i, (a, b) in enumerate(itertools.pairwise(x)) if b <= a), None)
        if bad is not None:
            raise ValueError(f"position_m: the profile's positions must increase strictly ({self.source}: "
                             f"{x[bad]:g} m is followed by {x[bad + 1]:g} m at data row {bad + 2})")
        return self


class RandomIrregularityConfig(_Frozen):
    """A random height irregularity of the contact wire: a flat spectrum in wavenumber over a band
    of wavelengths, scaled to an rms amplitude, drawn from a seed."""

    rms_mm: _within(0, 100.0, strict_lo=False) = Field(description="Root mean square of the deviation [mm].")
    wavelength_min_m: _within(0, 1e4) = Field(description="Shortest wavelength of the band [m].")
    wavelength_max_m: _within(0, 1e4) = Field(description="Longest wavelength of the band [m].")
    seed: Annotated[int, Field(ge=0, le=2**63 - 1, strict=True)] = Field(description="Seed of the draw (an integer).")

    @model_validator(mode="after")
    def _band(self) -> RandomIrregularityConfig:
        if self.wavelength_max_m <= self.wavelength_min_m:
            raise ValueError(f"wavelength_max_m: the band must be [min, max] with max > min (given "
                             f"{self.wavelength_min_m:g} - {self.wavelength_max_m:g} m)")
        return self


class DropperErrorConfig(_Frozen):
    """Dropper-length errors: installed length minus design length, + longer (the wire hangs lower)."""

    errors_mm: list[_within(None, 1000.0)] | None = Field(
        default=None, description="One error per dropper of the line, in line order [mm].")
    sd_mm: _within(0, 1000.0, strict_lo=False) | None = Field(
        default=None, description="Standard deviation of normally distributed errors [mm] (with seed).")
    seed: Annotated[int, Field(ge=0, le=2**63 - 1, strict=True)] | None = Field(
        default=None, description="Seed of the draw with sd_mm (an integer).")

    @model_validator(mode="after")
    def _one_form(self) -> DropperErrorConfig:
        if (self.errors_mm is None) == (self.sd_mm is None):
            raise ValueError("give errors_mm (one per dropper), or sd_mm with a seed, not both")
        if self.sd_mm is not None and self.seed is None:
            raise ValueError("seed: sd_mm needs a seed (an integer) so the draw can be repeated")
        return self


class IrregularityConfig(_Frozen):
    """How the built line departs from its design: a measured height profile, a random height
    irregularity and dropper-length errors (see the README, "Real lines", for how each enters)."""

    profile: ProfileConfig | None = Field(default=None, description="A measured height deviation (from "
                                          "profile_csv: columns position_m, deviation_mm).")
    random: RandomIrregularityConfig | None = Field(default=None, description="A random height irregularity.")
    droppers: DropperErrorConfig | None = Field(default=None, description="Dropper-length errors.")


class CatenaryConfig(_Frozen):
    """A simple catenary: contact and messenger wire, droppers, supports, steady arms.

    The line is either uniform (``n_spans`` spans of ``span_length_m``) or given span by span
    (``spans``: each its length and, optionally, its own droppers, system height, pre-sag and
    support height)."""

    name: Label = Field(description="Label used in outputs.")
    n_spans: Annotated[int, Field(ge=1, le=500)] | None = Field(
        default=None, description="Number of spans of a uniform line (at most 500); with spans: their count.")
    span_length_m: _within(0, 500.0) | None = Field(default=None, description="Span length of a uniform line [m].")
    spans: list[SpanConfig] | None = Field(default=None, min_length=1, max_length=500,
                                           description="The spans as built, in line order (instead of n_spans and "
                                           "span_length_m).")
    encumbrance_m: _within(0, 20.0) = Field(description="System height at the supports [m].")
    contact_wire: WireConfig
    messenger_wire: WireConfig
    dropper_positions_m: list[PositiveFloat] = Field(
        min_length=1, max_length=100, description="Dropper positions from the span's first support [m], increasing."
    )
    dropper_stiffness_N_m: _within(0, 1e10) = Field(description="Dropper stiffness in tension [N/m]; 0 in "
                                                    "compression.")
    dropper_line_density_kg_m: _within(0, 100.0, strict_lo=False) = Field(
        default=0.0, description="Dropper mass per length [kg/m]; half lumped at each end."
    )
    contact_clamp_mass_kg: _within(0, 1e3, strict_lo=False) = Field(default=0.0, description="Dropper clamp on "
                                                                   "the contact wire [kg].")
    messenger_clamp_mass_kg: _within(0, 1e3, strict_lo=False) = Field(default=0.0, description="Dropper clamp on "
                                                                     "the messenger [kg].")
    messenger_support_stiffness_N_m: _within(0, 1e12) = Field(description="Vertical messenger support "
                                                              "spring at each support [N/m].")
    steady_arm: SteadyArmConfig
    presag_m: _within(0, 10.0, strict_lo=False) = Field(default=0.0, description="Contact-wire pre-sag at "
                                                        "mid-span [m] (parabolic profile through the droppers).")
    stagger_m: _within(0, 2.0, strict_lo=False) = Field(default=0.0, description="Lateral stagger at supports, "
                                                        "alternating +/- [m].")
    stitch_wire: StitchWireConfig | None = Field(default=None, description="A stitch wire at the (chosen) "
                                                 "intermediate supports: a stitched catenary.")
    point_masses: list[PointMassConfig] = Field(default_factory=list, max_length=10_000,
                                                description="Concentrated masses on the contact wire.")
    worn_sections: list[WornSectionConfig] = Field(default_factory=list, max_length=10_000,
                                                   description="Stretches of worn contact wire.")
    irregularity: IrregularityConfig | None = Field(default=None, description="Departures of the built line from "
                                                    "its design (height profile, random irregularity, dropper errors).")
    last_anchor_height_m: _within(None, 5.0) = Field(
        default=0.0, description="Design height of the contact wire at the far anchor, relative to the line's "
        "working height [m] (a tension section ending at an overlap: its wire rises to its anchor); the first "
        "anchor's is spans[0].support_height_m.")

    @model_validator(mode="before")
    @classmethod
    def _span_count(cls, data):
        # with a span list, n_spans is its count (given or not): the uniform form's field keeps its meaning
        if isinstance(data, dict) and isinstance(data.get("spans"), list) and data.get("n_spans") is None:
            data = {**data, "n_spans": len(data["spans"])}
        return data

    @model_validator(mode="after")
    def _droppers_inside(self) -> CatenaryConfig:
        problems: list[str] = []
        if self.spans is None:
            if self.n_spans is None or self.span_length_m is None:
                raise ValueError("give n_spans and span_length_m (a uniform line), or spans (the line span by span)")
        else:
            if self.span_length_m is not None:
                problems.append("span_length_m: give either spans or span_length_m, not both (each span has its "
                                "length_m)")
            if self.n_spans != len(self.spans):
                problems.append(f"n_spans: {self.n_spans} does not match the {len(self.spans)} spans given; leave it "
                                "out with spans")
            for k, sp_ in enumerate(self.spans):
                pos = sp_.dropper_positions_m or self.dropper_positions_m
                if sp_.dropper_heights_m is not None and len(sp_.dropper_heights_m) != len(pos):
                    problems.append(f"spans[{k}].dropper_heights_m: one height per dropper of the span ({len(pos)}), "
                                    f"given {len(sp_.dropper_heights_m)}")
                if sp_.dropper_heights_m is not None and sp_.presag_m is not None:
                    problems.append(f"spans[{k}].presag_m: give dropper_heights_m or presag_m for a span, not both")
        if self.last_anchor_height_m != 0.0 and self.spans is None:
            problems.append(f"last_anchor_height_m: {self.last_anchor_height_m:g} m needs the line span by span "
                            "(spans: the height of each support, the first anchor's with the first span)")
        for k, (length, pos, _, _, _) in enumerate(self.span_table()):
            where = f"spans[{k}].dropper_positions_m" if self.spans is not None else "dropper_positions_m"
            if any(b <= a for a, b in itertools.pairwise(pos)):
                problems.append(f"{where}: dropper positions must increase strictly (given {pos})")
            elif pos[-1] >= length:
                problems.append(f"{where}: the last dropper ({pos[-1]:g} m) must lie inside the span (length "
                                f"{length:g} m)")
            if self.spans is None:
                break
        L = self.length_m
        for i, pm in enumerate(self.point_masses):
            if not (0 < pm.position_m - pm.length_m / 2 and pm.position_m + pm.length_m / 2 < L):
                problems.append(f"point_masses[{i}].position_m: {pm.position_m:g} m (length {pm.length_m:g} m) must "
                                f"lie inside the line, between its anchors (0 - {L:g} m)")
        for i, ws in enumerate(self.worn_sections):
            if ws.to_m > L:
                problems.append(f"worn_sections[{i}].to_m: {ws.to_m:g} m lies beyond the end of the line ({L:g} m)")
        ir = self.irregularity
        if ir is not None and ir.profile is not None:
            x = ir.profile.position_m
            if x[0] > 0.0 or x[-1] < L:
                problems.append(f"irregularity.profile: {ir.profile.source} covers {x[0]:g} - {x[-1]:g} m; it must "
                                f"cover the whole line, 0 - {L:g} m")
        st = self.stitch_wire
        if st is not None:
            sup = self.support_positions_m
            chosen = st.supports if st.supports is not None else list(range(1, len(sup) - 1))
            for k in chosen:
                if k >= len(sup) - 1:
                    problems.append(f"stitch_wire.supports: {k} is not an intermediate support (1 - {len(sup) - 2})")
                    continue
                before, after = sup[k] - sup[k - 1], sup[k + 1] - sup[k]
                if st.length_m / 2 >= min(before, after):
                    problems.append(f"stitch_wire.length_m: {st.length_m:g} m is longer than the gap it spans at support "
                                    f"{k} ({sup[k]:g} m): its clamps must lie inside the spans either side (at most "
                                    f"{2 * min(before, after):g} m, less than twice the shorter span)")
                    break
                drops = [x0 + d for x0, row in zip(sup, self.span_table(), strict=False) for d in row[1]]
                clash = [sup[k] + p for p in st.dropper_positions_m if any(abs(sup[k] + p - x) <= 1e-3 for x in drops)]
                if clash:
                    problems.append(f"stitch_wire.dropper_positions_m: the stitch dropper at {clash[0]:g} m (support {k}) "
                                    "lies on a dropper of the span: one point held by two droppers; move one of them or "
                                    "leave that dropper out of the span")
                    break
        if ir is not None and ir.droppers is not None and ir.droppers.errors_mm is not None:
            nd = sum(len(row[1]) for row in self.span_table()) + self.n_stitch_droppers
            if len(ir.droppers.errors_mm) != nd:
                problems.append(f"irregularity.droppers.errors_mm: one error per dropper of the line ({nd}), given "
                                f"{len(ir.droppers.errors_mm)}")
        if problems:
            raise ValueError("\n".join(problems))
        return self

    def span_table(self) -> list[tuple[float, list[float], float, float, float]]:
        """Per span: (length [m], dropper positions from its first support [m], encumbrance at its first
        support [m], pre-sag [m], contact-wire height at its first support [m])."""
        if self.spans is None:
            assert self.n_spans is not None and self.span_length_m is not None
            return [(self.span_length_m, list(self.dropper_positions_m), self.encumbrance_m, self.presag_m, 0.0)
                    ] * self.n_spans
        return [(s.length_m, list(s.dropper_positions_m or self.dropper_positions_m),
                 self.encumbrance_m if s.encumbrance_m is None else s.encumbrance_m,
                 self.presag_m if s.presag_m is None else s.presag_m, s.support_height_m) for s in self.spans]

    @property
    def support_positions_m(self) -> tuple[float, ...]:
        """Positions of the supports along the line, anchors included, shape (n_spans + 1,) [m]. A
        uniform line's are k * span_length_m exactly."""
        if self.spans is None:
            assert self.n_spans is not None and self.span_length_m is not None
            return tuple(k * self.span_length_m for k in range(self.n_spans + 1))
        return tuple(itertools.accumulate((s.length_m for s in self.spans), initial=0.0))

    @property
    def length_m(self) -> float:
        """Total line length [m]."""
        if self.spans is None:
            assert self.n_spans is not None and self.span_length_m is not None
            return self.n_spans * self.span_length_m
        return self.support_positions_m[-1]

    def stitched_supports(self) -> list[int]:
        """The supports (0: the first anchor) that carry a stitch wire."""
        if self.stitch_wire is None:
            return []
        n = len(self.support_positions_m)
        chosen = self.stitch_wire.supports if self.stitch_wire.supports is not None else range(1, n - 1)
        return [k for k in chosen if 1 <= k < n - 1]

    @property
    def n_stitch_droppers(self) -> int:
        return len(self.stitched_supports()) * (len(self.stitch_wire.dropper_positions_m) if self.stitch_wire else 0)

    def key_points_m(self, local: bool = True) -> list[float]:
        """Every position the mesh makes a node at, increasing [m]: supports and droppers, and with
        ``local`` the point masses (and their parts' ends) and the ends of worn stretches. Points
        closer than 1 mm to another merge into the first."""
        pts: list[float] = []
        for x0, (_, pos, _, _, _) in zip(self.support_positions_m, self.span_table(), strict=False):
            pts += [x0, *(x0 + d for d in pos)]
        pts.append(self.length_m)
        if local and self.stitch_wire is not None:    # clamps and stitch droppers are nodes
            sup = self.support_positions_m
            for k in self.stitched_supports():
                half = self.stitch_wire.length_m / 2
                pts += [sup[k] - half, sup[k] + half, *(sup[k] + p for p in self.stitch_wire.dropper_positions_m)]
        if local:
            for pm in self.point_masses:
                pts += [pm.position_m] + ([pm.position_m - pm.length_m / 2, pm.position_m + pm.length_m / 2]
                                          if pm.length_m > 0 else [])
            for ws in self.worn_sections:
                pts += [ws.from_m, ws.to_m]
        out: list[float] = []
        for x in sorted(pts):
            if not out or x - out[-1] > 1e-3:
                out.append(x)
        return out

    @property
    def uniform_mesh(self) -> bool:
        """True for the uniform form with no point masses or worn stretches: one span's mesh repeated
        (an irregularity changes no node)."""
        return self.spans is None and not self.point_masses and not self.worn_sections and self.stitch_wire is None


_WIRE_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,19}$")


_wire_name = _matching(_WIRE_NAME, "must be a short name for output columns (contact_force_N_<name>): a letter, then "
                       "up to 19 letters, digits or _")


class SectionConfig(_Frozen):
    """One tension section of a line: a catenary anchored at both ends, placed along the line."""

    name: Annotated[str, AfterValidator(_wire_name)] = Field(
        description="Names the section's wires in outputs (contact_force_N_<name>, uplift columns).")
    start_m: _within(0, 1e6, strict_lo=False) = Field(description="Position of the section's first anchor along "
                                                       "the line [m] (0 for the first section).")
    catenary: CatenaryConfig = Field(description="The section as a catenary (a piece name, or a mapping with base "
                                     "and the fields that differ): its spans from its first anchor, the anchor "
                                     "spans and raised out-of-running supports included.")

    @property
    def end_m(self) -> float:
        return self.start_m + self.catenary.length_m

    @property
    def supports_m(self) -> tuple[float, ...]:
        return tuple(self.start_m + x for x in self.catenary.support_positions_m)


_COINCIDE_M = 1e-3   # supports of two sections closer than this are one support of the line


class LineConfig(_Frozen):
    """A line of two or more tension sections, each joined to the next by an overlap: over the
    spans both sections share, the ending section's contact wire rises towards its anchor and the
    next section's comes down to working height; the pantograph runs under both."""

    name: Label = Field(description="Label used in outputs.")
    sections: list[SectionConfig] = Field(min_length=2, max_length=20, description="The tension sections in line "
                                          "order.")

    @model_validator(mode="after")
    def _overlaps(self) -> LineConfig:
        problems: list[str] = []
        secs = self.sections
        names = [s.name for s in secs]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            problems.append(f"sections: the names must differ (they name output columns); {dup[0]!r} is used twice")
        if secs[0].start_m != 0.0:
            problems.append(f"sections[0].start_m: the line starts at the first section's first anchor: 0, given "
                            f"{secs[0].start_m:g} m")
        for i in range(1, len(secs)):
            a, b = secs[i - 1], secs[i]
            if b.start_m >= a.end_m - _COINCIDE_M:
                problems.append(f"sections[{i}].start_m: section {b.name} ({b.start_m:g} - {b.end_m:g} m) does not "
                                f"overlap section {a.name} ({a.start_m:g} - {a.end_m:g} m): consecutive sections must "
                                "run side by side over an overlap (its spans and the anchor spans)")
                continue
            if b.start_m <= a.start_m + _COINCIDE_M or b.end_m <= a.end_m + _COINCIDE_M:
                problems.append(f"sections[{i}].start_m: section {b.name} ({b.start_m:g} - {b.end_m:g} m) must start "
                                f"after and end after section {a.name} ({a.start_m:g} - {a.end_m:g} m)")
                continue
            if i >= 2 and b.start_m < secs[i - 2].end_m - _COINCIDE_M:
                problems.append(f"sections[{i}].start_m: section {b.name} starts at {b.start_m:g} m, before section "
                                f"{secs[i - 2].name} ends ({secs[i - 2].end_m:g} m): an overlap joins two sections, "
                                "not three")
            # over the common stretch the two span lists must be the same supports
            lo, hi = b.start_m, a.end_m
            sa = [x for x in a.supports_m if lo - _COINCIDE_M <= x <= hi + _COINCIDE_M]
            sb = [x for x in b.supports_m if lo - _COINCIDE_M <= x <= hi + _COINCIDE_M]
            if len(sa) != len(sb) or any(abs(x - y) > _COINCIDE_M for x, y in zip(sa, sb, strict=False)):
                problems.append(f"sections[{i}].catenary.spans: over the stretch both sections share ({lo:g} - "
                                f"{hi:g} m) their supports differ: section {a.name} has "
                                f"{', '.join(f'{x:g}' for x in sa)} m, section {b.name} "
                                f"{', '.join(f'{x:g}' for x in sb)} m; an overlap's supports hold both wires")
                continue
            both = [x for x in a.supports_m[1:-1] if any(abs(x - y) <= _COINCIDE_M for y in b.supports_m[1:-1])]
            if len(both) < 2:
                problems.append(f"sections[{i}].start_m: sections {a.name} and {b.name} share {len(both)} support(s) "
                                "that hold both wires; an overlap needs at least two (one span or more where the "
                                "head passes from one wire to the other, beside the anchor spans)")
                continue
            # at the supports that hold both wires, neither wire may hang below working height
            for sec, k0 in ((a, i - 1), (b, i)):
                hts = _support_heights(sec.catenary)
                for k, x in enumerate(sec.supports_m):
                    if any(abs(x - y) <= _COINCIDE_M for y in both) and hts[k] < 0.0:
                        field = (f"sections[{k0}].catenary.spans[{k}].support_height_m" if k < len(hts) - 1
                                 else f"sections[{k0}].catenary.last_anchor_height_m")
                        problems.append(f"{field}: {hts[k]:g} m at x = {x:g} m, a support of the overlap of "
                                        f"{a.name} and {b.name}: a wire there must not hang below working height "
                                        "(0); an out-of-running wire is raised (typically 0.1 - 0.5 m at the "
                                        "last support)")
        if problems:
            raise ValueError("\n".join(problems))
        return self

    @property
    def length_m(self) -> float:
        return max(s.end_m for s in self.sections)

    @property
    def support_positions_m(self) -> tuple[float, ...]:
        """The line's supports: every section's, a support shared by two sections counted once [m]."""
        out: list[float] = []
        for x in sorted(x for s in self.sections for x in s.supports_m):
            if not out or x - out[-1] > _COINCIDE_M:
                out.append(x)
        return tuple(out)

    @property
    def n_spans(self) -> int:
        return len(self.support_positions_m) - 1

    @property
    def anchors_m(self) -> list[tuple[str, float]]:
        """Every section's two anchors: (section name, position [m])."""
        return [(s.name, x) for s in self.sections for x in (s.start_m, s.end_m)]

    @property
    def slowest(self) -> CatenaryConfig:
        """The section whose contact wire carries waves slowest (the speed limits are its)."""
        return min((s.catenary for s in self.sections), key=lambda c: c.contact_wire.wave_speed_m_s)

    @property
    def contact_wire(self) -> WireConfig:
        return self.slowest.contact_wire

    @property
    def messenger_wire(self) -> WireConfig:
        return self.slowest.messenger_wire

    # a line as a whole has none of these (its sections do): what the code asks of any catenary
    irregularity: ClassVar[None] = None
    spans: ClassVar[None] = None
    span_length_m: ClassVar[None] = None
    uniform_mesh: ClassVar[bool] = False
    stitch_wire: ClassVar[None] = None


def _support_heights(cat: CatenaryConfig) -> list[float]:
    return [row[4] for row in cat.span_table()] + [cat.last_anchor_height_m]


def sections_of(cat: CatenaryConfig | LineConfig) -> list[tuple[str, float, CatenaryConfig]]:
    """(name, start [m], catenary) of every tension section of a line; a catenary alone is one."""
    if isinstance(cat, LineConfig):
        return [(s.name, s.start_m, s.catenary) for s in cat.sections]
    return [("", 0.0, cat)]


def _line_tag(v) -> str:
    return "line" if isinstance(v, LineConfig) or (isinstance(v, dict) and "sections" in v) else "section"


AnyLine = Annotated[Annotated[CatenaryConfig, Tag("section")] | Annotated[LineConfig, Tag("line")],
                    Discriminator(_line_tag)]


class AerodynamicConfig(_Frozen):
    """Aerodynamic uplift F = a v^2 + b v + c, v in m/s, acting on the static-force mass."""

    a_N_s2_m2: _within(None, 1.0) = 0.0
    b_N_s_m: _within(None, 100.0) = 0.0
    c_N: _within(None, 1e4) = 0.0

    def force_N(self, speed_m_s: float) -> float:
        return self.a_N_s2_m2 * speed_m_s**2 + self.b_N_s_m * speed_m_s + self.c_N


class PantographConfig(_Frozen):
    """A chain of lumped masses, head first, each with a spring and damper below it."""

    name: Label = Field(description="Label used in outputs.")
    masses_kg: list[_within(0, 1e4)] = Field(min_length=1, max_length=20, description="Masses, head first [kg].")
    stiffnesses_N_m: list[_within(0, 1e9, strict_lo=False)] = Field(description="Spring below each mass [N/m].")
    dampings_Ns_m: list[_within(0, 1e7, strict_lo=False)] = Field(description="Damper below each mass [N s/m].")
    static_force_N: _within(0, 1e4) = Field(description="Static uplift force [N] (at most 10 kN).")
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

    pantograph_offsets_m: list[_within(0, 1e4, strict_lo=False)] = Field(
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


# a sample (or a support) within a micrometre of the window's edge is inside it (a record aligned by
# cross-correlation lands a fraction of a micrometre off the model's own grid)
WINDOW_TOL_M = 1e-6


class MovingWindow(_Frozen):
    """Solve each step only over the line from ``behind_m`` behind the last pantograph to ``ahead_m``
    ahead of the first, the rest left out: a run's cost per metre travelled then stays flat on a
    long line. An approximation: the whole line's to round-off up to its horizon
    (:func:`pantocli.simulation.window_horizon_m`: where the waves the run sends out could first
    come back from an end), approximate past it (the seed line in steady state, 80 spans: sigma
    some 20 % off with the defaults, most of it from the front end; tests/validation/
    test_moving_window.py and README, "Long lines"). ``panto simulate`` warns where an evaluation
    window runs past the horizon. The fast solver's option."""

    behind_m: _within(0, 1e5) = Field(default=400.0, description="Line kept behind the last pantograph [m].")
    ahead_m: _within(0, 1e5) = Field(default=500.0, description="Line kept ahead of the first pantograph [m].")
    edges: Literal["absorbing", "fixed"] = Field(
        default="absorbing", description="The window's ends: 'absorbing' cuts the wires there and ends each in a "
        "dashpot matched to its impedance, sqrt(T mu) (the waves leave the window); 'fixed' holds the line beyond at "
        "its static state (the waves come back from the ends, which on a long line builds up inside the window).")

    @model_validator(mode="after")
    def _long_enough(self) -> MovingWindow:
        for name in ("behind_m", "ahead_m"):
            v = getattr(self, name)
            if v < MIN_WINDOW_M:
                raise ValueError(f"{name}: {v:g} m is too short; allowed at least {MIN_WINDOW_M:g} m (a step's exact "
                                 "contact and dropper columns reach some 20 m; 400 m behind and 500 m ahead are the "
                                 "tested defaults)")
        return self


# the moving window's shortest side: twice the reach of a step's contact column (some 20 m)
MIN_WINDOW_M = 50.0


class RunSettings(_Frozen):
    """Discretisation, integrator, contact, damping and evaluation."""

    speeds_km_h: list[_within(0, 1000.0)] = Field(min_length=1, max_length=100, description="Train speed(s) "
                                                 "[km/h], below the contact wire's wave speed.")
    element_length_m: _within(0, 50.0) = Field(default=0.25, description="Target beam element length [m], at "
                                               "most the shortest gap between supports and droppers.")
    time_step_s: _within(0, 1.0) = Field(default=1e-3, description="Time step [s].")
    integrator: Literal["newmark", "hht"] = Field(
        default="newmark", description="newmark: average acceleration; hht: HHT-alpha."
    )
    hht_alpha: Annotated[float, Field(ge=0.0, le=1.0 / 3.0)] = Field(
        default=0.05, description="HHT numerical damping alpha in [0, 1/3] (used with integrator: hht)."
    )
    contact_stiffness_N_m: _within(0, 1e10) = Field(default=50_000.0, description="Penalty contact "
                                                    "stiffness [N/m].")
    rayleigh_mass_1_s: _within(0, 1e3, strict_lo=False) = Field(default=0.0, description="Rayleigh mass "
                                                                "coefficient [1/s].")
    rayleigh_stiffness_s: _within(0, 1.0, strict_lo=False) = Field(default=0.0, description="Rayleigh stiffness "
                                                                   "coefficient [s] (wires and supports, droppers excluded).")
    window_spans: tuple[int, int] | None = Field(default=None, description="First and last span of the evaluation "
                                                 "window, 1-based, inclusive (the line's spans: an overlap's "
                                                 "shared supports count once).")
    window_m: tuple[_within(0, 1e6, strict_lo=False), _within(0, 1e6, strict_lo=False)] | None = Field(
        default=None, description="The evaluation window as positions along the line [m] (instead of window_spans), "
        "e.g. an overlap's stretch.")
    filter_cutoff_Hz: _within(0, 1e4) = Field(default=20.0, description="Low-pass cutoff [Hz].")
    filter_order: Annotated[int, Field(ge=1, le=12)] = Field(
        default=6, description="Order of the Butterworth prototype, applied forward and backward "
        "(zero phase; the magnitude response is the prototype's squared)."
    )
    start_position_m: _within(0, 1e6, strict_lo=False) = Field(default=0.0, description="Leading pantograph "
                                                               "position at t = 0 [m], on the line.")
    end_position_m: _within(0, 1e6) | None = Field(default=None, description="Leading pantograph position at "
                                                   "the end [m]; default: the end of the line.")
    gravity_m_s2: _within(0.1, 100.0, strict_lo=False) = Field(default=9.81, description="Gravitational "
                                                               "acceleration [m/s^2].")
    support_uplift: Literal["window", "all"] = Field(
        default="window", description="Whose rise a run records and writes (support_uplift.csv): the steady arms "
        "in the evaluation window (what the statistics read), or every steady arm of the line (all).")
    moving_window: MovingWindow | None = Field(
        default=None, description="Solve only the line around the pantographs (behind_m, ahead_m; {} for the "
        "tested defaults), for long lines; null (default): the whole line, exact. The fast solver's option.")

    @model_validator(mode="after")
    def _one_window(self) -> RunSettings:
        if (self.window_spans is None) == (self.window_m is None):
            raise ValueError("window_spans: give the evaluation window as window_spans (first and last span) or as "
                             "window_m (from and to [m]), one of them")
        if self.window_m is not None and self.window_m[1] <= self.window_m[0]:
            raise ValueError(f"window_m: [{self.window_m[0]:g}, {self.window_m[1]:g}] must run forward (from < to)")
        return self

    def window_label(self) -> str:
        """The window as a reader sees it: ``spans 9-10`` or ``350-500 m``."""
        if self.window_spans is not None:
            return f"spans {self.window_spans[0]}-{self.window_spans[1]}"
        assert self.window_m is not None
        return f"{self.window_m[0]:g}-{self.window_m[1]:g} m"


class SimulationConfig(_Frozen):
    """Everything one simulation needs, with the pieces resolved."""

    name: RunName = Field(description="Names the result folder results/<name>: letters, digits and . _ + -, "
                          "not starting with a dot.")
    catenary: AnyLine = Field(description="The catenary (one tension section), or a line of tension sections "
                              "joined by overlaps (a mapping with sections).")
    pantograph: PantographConfig
    train: TrainConfig = Field(default_factory=TrainConfig)
    run: RunSettings

    def window_m(self) -> tuple[float, float]:
        """The evaluation window in pantograph position [m] (window_m, or the supports that bound
        window_spans)."""
        if self.run.window_m is not None:
            return self.run.window_m
        first, last = self.run.window_spans
        sup = self.catenary.support_positions_m
        return sup[first - 1], sup[last]

    @model_validator(mode="after")
    def _consistent(self) -> SimulationConfig:
        """Cross-field checks; each problem is a line ``field.path: what, what is allowed``
        (the loader reads the field to name the file or option the value came from)."""
        cat, run = self.catenary, self.run
        problems: list[str] = []
        sup = cat.support_positions_m
        if run.window_spans is not None:
            first, last = run.window_spans
            if not (1 <= first <= last <= cat.n_spans):
                # the checks below measure from the window: they would only repeat this
                raise ValueError(f"run.window_spans: [{first}, {last}] is outside the line: allowed 1 <= first <= "
                                 f"last <= catenary.n_spans ({cat.n_spans})")
            win_a, win_b = sup[first - 1], sup[last]
        else:
            assert run.window_m is not None
            win_a, win_b = run.window_m
            if win_b > cat.length_m:
                raise ValueError(f"run.window_m: [{win_a:g}, {win_b:g}] m ends beyond the line (0 - {cat.length_m:g} m)")
        if isinstance(cat, LineConfig):
            inside = [(n, x) for n, x in cat.anchors_m if win_a + _COINCIDE_M < x < win_b - _COINCIDE_M]
            if inside:
                wfield = "run.window_spans" if run.window_spans is not None else "run.window_m"
                problems.append(f"{wfield}: the window {win_a:g} - {win_b:g} m holds the anchor of section "
                                f"{inside[0][0]} at {inside[0][1]:g} m: an anchor is no place to judge contact (the "
                                "pantograph runs under the other section's wire there); move the window onto the "
                                "overlap's spans or off it")
        end = cat.length_m if run.end_position_m is None else run.end_position_m
        if run.start_position_m > win_a:
            problems.append(f"run.start_position_m: {run.start_position_m:g} m lies after the window's start "
                            f"({win_a:g} m); start earlier or move run.window_spans")
        if end < win_b or end > cat.length_m:
            problems.append(f"run.end_position_m: {end:g} m must lie between the window's end ({win_b:g} m) and the "
                            f"end of the line ({cat.length_m:g} m)")
        offsets = self.train.pantograph_offsets_m
        if offsets and end - max(offsets) < win_b and end >= win_b:
            problems.append(f"train.pantograph_offsets_m: the pantograph {max(offsets):g} m behind the leading one "
                            f"stops at x = {end - max(offsets):g} m, before the window's end ({win_b:g} m): it "
                            f"never crosses the window; lengthen the line (catenary.n_spans), move run.window_spans "
                            f"earlier or shorten the offsets")
        c = cat.contact_wire.wave_speed_m_s
        too_fast = [v for v in run.speeds_km_h if v / 3.6 >= c]
        if too_fast:
            problems.append(f"run.speeds_km_h: {too_fast[0]:g} km/h is at or above the contact wire's wave speed "
                            f"({c * 3.6:.0f} km/h = sqrt(T / rho)): the model does not hold there; EN 50119 asks "
                            f"for at most 70 % ({0.7 * c * 3.6:.0f} km/h)")
        gaps = [g for _, _, c in sections_of(cat) for g in _gaps_m(c)]
        if run.element_length_m > min(gaps) + 1e-12:
            problems.append(f"run.element_length_m: {run.element_length_m:g} m is longer than the shortest gap "
                            f"between supports and droppers ({min(gaps):g} m): the mesh could not honour it; allowed "
                            f"at most {min(gaps):g} m (0.25 - 0.5 m gives converged statistics)")
        if problems:
            raise ValueError("\n".join(problems))
        v_max = max(run.speeds_km_h) / 3.6
        h_min = min(_min_element_m(c, run.element_length_m) for _, _, c in sections_of(cat))
        dt_mesh = h_min / v_max
        dt_filter = 1.0 / (20.0 * run.filter_cutoff_Hz)
        if run.time_step_s > dt_mesh:
            also = (f"; and a period at the filter cutoff needs 20 steps ({dt_filter:.3g} s)"
                    if run.time_step_s > dt_filter else "")
            problems.append(f"run.time_step_s: {run.time_step_s:g} s is too large: the pantograph must cross at most "
                            f"one element per step (h / v = {dt_mesh:.3g} s at {max(run.speeds_km_h):g} km/h){also}")
        elif run.time_step_s > dt_filter:
            problems.append(f"run.filter_cutoff_Hz: {run.filter_cutoff_Hz:g} Hz is too high for the time step "
                            f"({run.time_step_s:g} s): a period at the cutoff needs 20 steps, so at most "
                            f"{1.0 / (20.0 * run.time_step_s):.3g} Hz (or a time step of at most {dt_filter:.3g} s)")
        # the size of the problem: unknowns and steps (a slipped exponent is hours or a MemoryError)
        nodes = sum(sum(max(1, math.ceil(g / run.element_length_m - 1e-9)) for g in _all_gaps_m(c)) + 1
                    for _, _, c in sections_of(cat))
        if 4 * nodes > MAX_UNKNOWNS:
            problems.append(f"run.element_length_m: {run.element_length_m:g} m on {cat.n_spans} spans makes "
                            f"{4 * nodes:,} unknowns; allowed at most {MAX_UNKNOWNS:,} (fewer catenary.n_spans or a "
                            f"longer element)")
        v_min = min(run.speeds_km_h) / 3.6
        steps = (end - run.start_position_m) / (v_min * run.time_step_s)
        if steps > MAX_STEPS:
            problems.append(f"run.time_step_s: {run.time_step_s:g} s at {min(run.speeds_km_h):g} km/h over "
                            f"{end - run.start_position_m:g} m makes {steps:,.0f} steps; allowed at most "
                            f"{MAX_STEPS:,} (a longer time step or a shorter run)")
        if problems:
            raise ValueError("\n".join(problems))
        return self

    def updated(self, changes: dict[str, object]) -> SimulationConfig:
        """A revalidated copy with dotted-path fields replaced (``{"pantograph.masses_kg[0]": 5.4}``)."""
        data = apply_overrides(self.model_dump(mode="json"), changes, source="override")
        return SimulationConfig.model_validate(data)


MAX_UNKNOWNS = 2_000_000   # 500 km of line at h = 1 m: the largest model these checks admit
MAX_STEPS = 5_000_000      # 80 minutes of simulated time at dt = 1 ms


def _all_gaps_m(cat: CatenaryConfig) -> list[float]:
    """Lengths of the gaps between the points the mesh must honour, over the whole line [m]."""
    return [b - a for a, b in itertools.pairwise(cat.key_points_m())]


def _gaps_m(cat: CatenaryConfig) -> list[float]:
    """Lengths of the gaps between supports and droppers (of a span, or over a line given span by span) [m]."""
    if cat.spans is None:
        assert cat.span_length_m is not None
        pts = [0.0, *cat.dropper_positions_m, cat.span_length_m]
        return [b - a for a, b in itertools.pairwise(pts)]
    return [b - a for a, b in itertools.pairwise(cat.key_points_m(local=False))]


def _min_element_m(cat: CatenaryConfig, element_length_m: float) -> float:
    """Shortest element the mesher makes (each gap between the mesh's key points is split into
    equal elements no longer than ``element_length_m``) [m]."""
    gaps = _gaps_m(cat) if cat.uniform_mesh else _all_gaps_m(cat)
    return min(g / max(1, math.ceil(g / element_length_m - 1e-9)) for g in gaps)
