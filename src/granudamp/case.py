"""The case file: a TOML description of one damper run, validated by pydantic.

A case has the sections ``particles``, ``container``, ``contact``,
``filling``, ``motion``, ``simulation`` and ``output`` (see the embedded cases
in ``granudamp/cases/`` and the README).  Every key is checked: unknown keys,
missing values, values of the wrong type and non-physical values are reported
as :class:`CaseError` with a one-line message that names the dotted key.
"""

from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

RANDOM_CLOSE_PACKING = 0.64


class CaseError(ValueError):
    """Bad input: the message is one line naming the key and the problem."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)


class MaterialSpec(_Strict):
    """Isotropic material by density, Poisson's ratio and E or G."""

    density_kg_m3: float = Field(gt=0)
    poisson_ratio: float = Field(gt=-1.0, lt=0.5)
    youngs_modulus_pa: float | None = Field(default=None, gt=0)
    shear_modulus_pa: float | None = Field(default=None, gt=0)

    @model_validator(mode="after")
    def _one_modulus(self):
        if (self.youngs_modulus_pa is None) == (self.shear_modulus_pa is None):
            raise ValueError("give exactly one of youngs_modulus_pa and shear_modulus_pa")
        return self


class DistributionSpec(_Strict):
    """Random radii: uniform in [min, max], or normal / lognormal truncated to it."""

    kind: Literal["uniform", "normal", "lognormal"]
    min_radius_m: float = Field(gt=0)
    max_radius_m: float = Field(gt=0)
    mean_radius_m: float | None = Field(default=None, gt=0)
    std_radius_m: float | None = Field(default=None, ge=0)

    @model_validator(mode="after")
    def _check(self):
        if self.max_radius_m < self.min_radius_m:
            raise ValueError("max_radius_m must be >= min_radius_m")
        if self.kind != "uniform" and (self.mean_radius_m is None or self.std_radius_m is None):
            raise ValueError(f"a {self.kind} distribution needs mean_radius_m and std_radius_m")
        return self


class ParticlesSpec(_Strict):
    """Sphere sizes and material: one radius, a list of radii with counts, or a distribution."""

    material: MaterialSpec
    radius_m: float | None = Field(default=None, gt=0)
    radii_m: list[float] | None = None
    counts: list[int] | None = None
    distribution: DistributionSpec | None = None

    @model_validator(mode="after")
    def _one_size(self):
        given = [self.radius_m is not None, self.radii_m is not None, self.distribution is not None]
        if sum(given) != 1:
            raise ValueError("give exactly one of radius_m, radii_m (with counts) and distribution")
        if self.radii_m is not None:
            if self.counts is None or len(self.counts) != len(self.radii_m):
                raise ValueError("radii_m needs counts of the same length")
            if any(r <= 0 for r in self.radii_m):
                raise ValueError("radii_m: every radius must be > 0")
            if any(c < 0 for c in self.counts) or sum(self.counts) == 0:
                raise ValueError("counts must be >= 0 and not all zero")
        elif self.counts is not None:
            raise ValueError("counts is only used with radii_m")
        return self


class ContainerSpec(_Strict):
    """The rigid container; which keys apply depends on ``type``."""

    type: Literal["box", "annulus", "sector_clamp", "cylinder"]
    material: MaterialSpec
    mass_kg: float = Field(default=0.0, ge=0)
    size_m: list[float] | None = None
    compartments: list[int] = Field(default_factory=lambda: [1, 1, 1])
    partition_thickness_m: float = Field(default=0.0, ge=0)
    inner_diameter_m: float | None = Field(default=None, gt=0)
    outer_diameter_m: float | None = Field(default=None, gt=0)
    diameter_m: float | None = Field(default=None, gt=0)
    length_m: float | None = Field(default=None, gt=0)
    n_cavities: int = Field(default=1, ge=1)
    radial_wall_m: float = Field(default=0.0, ge=0)
    first_angle_deg: float = 0.0

    @model_validator(mode="after")
    def _shape(self):
        need = {"box": ["size_m"], "annulus": ["inner_diameter_m", "outer_diameter_m", "length_m"],
                "sector_clamp": ["inner_diameter_m", "outer_diameter_m", "length_m"],
                "cylinder": ["diameter_m", "length_m"]}[self.type]
        for k in need:
            if getattr(self, k) is None:
                raise ValueError(f"a {self.type} container needs {k}")
        if self.type == "box":
            if len(self.size_m) != 3 or min(self.size_m) <= 0:
                raise ValueError("size_m must be three lengths > 0")
            if len(self.compartments) != 3 or min(self.compartments) < 1:
                raise ValueError("compartments must be three integers >= 1")
            for ax in range(3):
                if self.size_m[ax] - (self.compartments[ax] - 1) * self.partition_thickness_m <= 0:
                    raise ValueError("the partitions leave no room in the box")
        if self.type in ("annulus", "sector_clamp"):
            if self.outer_diameter_m <= self.inner_diameter_m:
                raise ValueError("outer_diameter_m must exceed inner_diameter_m")
            if self.type == "sector_clamp" and self.n_cavities < 2:
                raise ValueError("a sector_clamp needs n_cavities >= 2")
        return self


class PairSpec(_Strict):
    """Contact properties of one contact type."""

    restitution: float = Field(gt=0.0, le=1.0)
    friction: float = Field(ge=0.0)
    rolling_friction: float = Field(default=0.0, ge=0.0)


class ContactSpec(_Strict):
    """The contact law: Hertz-Mindlin (default) or linear spring-dashpot."""

    normal_model: Literal["hertz_mindlin", "linear"] = "hertz_mindlin"
    no_tension: bool = False
    no_tension_calibration: bool = True
    normal_stiffness_n_m: float | None = Field(default=None, gt=0)
    tangential_stiffness_ratio: float = Field(default=2.0 / 7.0, gt=0)
    particle_particle: PairSpec
    particle_wall: PairSpec

    @model_validator(mode="after")
    def _linear(self):
        if self.normal_model == "linear" and self.normal_stiffness_n_m is None:
            raise ValueError("the linear model needs normal_stiffness_n_m")
        return self


class FillingSpec(_Strict):
    """How many spheres and where they start."""

    count: int | None = Field(default=None, ge=1)
    fill_ratio: float | None = Field(default=None, gt=0)
    mass_ratio: float | None = Field(default=None, gt=0, lt=1)
    system_mass_kg: float | None = Field(default=None, gt=0)
    fill_rate: float | None = Field(default=None, gt=0)
    full_count: int | None = Field(default=None, ge=1)
    layout: Literal["random", "grid"] = "random"
    grid_counts: list[int] | None = None
    grid_gap_m: float = Field(default=1e-5, ge=0)
    cavities: list[int] | None = None
    seed: int = 1
    settle_max_s: float = Field(default=0.5, ge=0)
    settle_min_s: float = Field(default=0.02, ge=0)
    settle_tolerance: float = Field(default=1e-4, gt=0)

    @model_validator(mode="after")
    def _one_amount(self):
        given = [self.count is not None, self.fill_ratio is not None, self.mass_ratio is not None,
                 self.fill_rate is not None]
        if sum(given) > 1:
            raise ValueError("give only one of count, fill_ratio, mass_ratio and fill_rate")
        if self.mass_ratio is not None and self.system_mass_kg is None:
            raise ValueError("mass_ratio needs system_mass_kg")
        if self.fill_rate is not None and self.full_count is None:
            raise ValueError("fill_rate needs full_count (the count at 100 %)")
        if self.fill_ratio is not None and self.fill_ratio > RANDOM_CLOSE_PACKING:
            raise ValueError(f"fill_ratio {self.fill_ratio} is above random close packing "
                             f"({RANDOM_CLOSE_PACKING})")
        if self.layout == "grid":
            if self.grid_counts is None or len(self.grid_counts) != 3 or min(self.grid_counts) < 1:
                raise ValueError("the grid layout needs grid_counts, three integers >= 1")
        return self


class MotionSpec(_Strict):
    """Prescribed container motion."""

    type: Literal["harmonic", "rotation", "recorded", "none"] = "harmonic"
    amplitude_m: float | None = Field(default=None, ge=0)
    frequency_hz: float | None = Field(default=None, gt=0)
    phase_deg: float = 0.0
    direction: list[float] = Field(default_factory=lambda: [0.0, 0.0, 1.0])
    rotation_rpm: float = 0.0
    recorded_csv: str | None = None
    cycle_s: float | None = Field(default=None, gt=0)
    remove_drift: bool = True

    @model_validator(mode="after")
    def _check(self):
        if len(self.direction) != 3 or math.hypot(*self.direction) == 0:
            raise ValueError("direction must be a non-zero 3-vector")
        if self.type == "harmonic" and (self.amplitude_m is None or self.frequency_hz is None):
            raise ValueError("harmonic motion needs amplitude_m and frequency_hz")
        if self.type == "rotation" and self.rotation_rpm == 0:
            raise ValueError("rotation motion needs a non-zero rotation_rpm")
        if self.type == "recorded" and not self.recorded_csv:
            raise ValueError("recorded motion needs recorded_csv")
        if self.type == "none" and self.cycle_s is None:
            raise ValueError("motion type none needs cycle_s (the length of a ledger cycle)")
        return self


class StructureSpec(_Strict):
    """The structure the damper is fixed to (coupled runs); keys by ``type``."""

    type: Literal["sdof", "string", "beam", "matrices"]
    direction: list[float] = Field(default_factory=lambda: [0.0, 0.0, 1.0])
    damping_ratio: float = Field(default=0.0, ge=0, lt=1)
    mass_kg: float | None = Field(default=None, gt=0)
    stiffness_n_m: float | None = Field(default=None, gt=0)
    length_m: float | None = Field(default=None, gt=0)
    tension_n: float | None = Field(default=None, gt=0)
    mass_per_length_kg_m: float | None = Field(default=None, gt=0)
    bending_stiffness_n_m2: float = Field(default=0.0, ge=0)
    n_elements: int = Field(default=100, ge=2)
    youngs_modulus_pa: float | None = Field(default=None, gt=0)
    density_kg_m3: float | None = Field(default=None, gt=0)
    outer_diameter_m: float | None = Field(default=None, gt=0)
    wall_m: float | None = Field(default=None, gt=0)
    support: Literal["cantilever", "pinned"] = "cantilever"
    matrices: str | None = None
    attach_dof: int | None = None
    rayleigh_alpha: float | None = Field(default=None, ge=0)
    rayleigh_beta: float | None = Field(default=None, ge=0)
    attach_x_m: float | None = Field(default=None, ge=0)
    response_x_m: float | None = Field(default=None, ge=0)
    response_dof: int | None = None
    duration_s: float = Field(default=5.0, gt=0)
    sample_s: float = Field(default=1e-3, gt=0)
    window_s: float = Field(default=0.8, gt=0)
    reference: Literal["bare", "empty_container"] = "bare"

    @model_validator(mode="after")
    def _shape(self):
        need = {"sdof": ["mass_kg", "stiffness_n_m"],
                "string": ["length_m", "tension_n", "mass_per_length_kg_m"],
                "beam": ["length_m", "youngs_modulus_pa", "density_kg_m3", "outer_diameter_m", "wall_m"],
                "matrices": ["matrices", "attach_dof"]}[self.type]
        for k in need:
            if getattr(self, k) is None:
                raise ValueError(f"a {self.type} structure needs {k}")
        if len(self.direction) != 3 or math.hypot(*self.direction) == 0:
            raise ValueError("direction must be a non-zero 3-vector")
        return self


class LoadSpec(_Strict):
    """What drives the structure."""

    type: Literal["harmonic_force", "base_harmonic", "sine_sweep", "recorded_force", "recorded_base",
                  "free_decay"]
    amplitude: float | None = None
    base_displacement_m: float | None = Field(default=None, gt=0)
    frequency_hz: float | None = Field(default=None, gt=0)
    start_hz: float | None = Field(default=None, gt=0)
    end_hz: float | None = Field(default=None, gt=0)
    at_x_m: float | None = Field(default=None, ge=0)
    dof: int | None = None
    recorded_csv: str | None = None
    initial_displacement_m: float | None = None
    initial_mode: int = Field(default=1, ge=1)

    @model_validator(mode="after")
    def _check(self):
        if self.type == "base_harmonic" and self.base_displacement_m is not None and self.frequency_hz:
            if self.amplitude is not None:
                raise ValueError("give amplitude (base acceleration) or base_displacement_m, not both")
            self.__dict__["amplitude"] = self.base_displacement_m * (2 * math.pi * self.frequency_hz) ** 2
        if self.type in ("harmonic_force", "base_harmonic") and (self.amplitude is None or self.frequency_hz is None):
            raise ValueError(f"a {self.type} load needs amplitude and frequency_hz")
        if self.type == "sine_sweep" and (self.amplitude is None or self.start_hz is None or self.end_hz is None):
            raise ValueError("a sine_sweep load needs amplitude, start_hz and end_hz")
        if self.type.startswith("recorded") and not self.recorded_csv:
            raise ValueError(f"a {self.type} load needs recorded_csv")
        if self.type == "free_decay" and self.initial_displacement_m is None:
            raise ValueError("a free_decay load needs initial_displacement_m")
        return self


class SimulationSpec(_Strict):
    """Time stepping and counting."""

    dt_s: float | None = Field(default=None, gt=0)
    dt_fraction: float = Field(default=0.2, gt=0)
    warmup_cycles: int = Field(default=1, ge=0)
    counted_cycles: int = Field(default=1, ge=1)
    samples_per_cycle: int = Field(default=200, ge=4)
    gravity_m_s2: list[float] = Field(default_factory=lambda: [0.0, 0.0, -9.81])
    skin_fraction: float = Field(default=0.2, gt=0)

    @model_validator(mode="after")
    def _check(self):
        if len(self.gravity_m_s2) != 3:
            raise ValueError("gravity_m_s2 must be a 3-vector")
        return self


class OutputSpec(_Strict):
    """Optional outputs."""

    snapshots_per_cycle: int = Field(default=0, ge=0)


class Case(_Strict):
    """One damper run."""

    name: str
    code: str = ""
    description: str = ""
    particles: ParticlesSpec
    container: ContainerSpec
    contact: ContactSpec
    filling: FillingSpec
    motion: MotionSpec | None = None
    structure: StructureSpec | None = None
    load: LoadSpec | None = None
    simulation: SimulationSpec = Field(default_factory=SimulationSpec)
    output: OutputSpec = Field(default_factory=OutputSpec)
    base_dir: str = Field(default=".", exclude=True)

    @model_validator(mode="after")
    def _motion_or_structure(self):
        if self.structure is None and self.motion is None:
            raise ValueError("give motion (prescribed) or structure and load (coupled)")
        if self.structure is not None and self.load is None:
            raise ValueError("a structure needs a load")
        if self.structure is not None and self.motion is not None and self.motion.type not in ("rotation",):
            raise ValueError("with a structure, motion may only add a rotation (type = 'rotation')")
        return self


def _format_error(err: ValidationError) -> str:
    e = err.errors()[0]
    loc = ".".join(str(p) for p in e["loc"])
    msg = e["msg"].removeprefix("Value error, ")
    if e["type"] == "extra_forbidden":
        msg = "unknown key"
    elif e["type"] == "missing":
        msg = "missing required value"
    return f"{loc}: {msg}" if loc else msg


def embedded_cases() -> dict[str, Path]:
    """Embedded case names (file stems) and their TOML paths."""
    folder = resources.files("granudamp") / "cases"
    return {Path(p.name).stem: Path(str(p)) for p in folder.iterdir() if p.name.endswith(".toml")}


def _parse_value(text: str):
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Apply ``dotted.key=value`` strings (values parsed as TOML, else strings).

    An empty value (``dotted.key=``) removes the key, so that another key of
    an exclusive group can be given instead (e.g. ``filling.count=`` with
    ``filling.fill_ratio=0.3``).
    """
    for item in overrides or []:
        if "=" not in item:
            raise CaseError(f"--set {item}: expected dotted.key=value")
        key, value = item.split("=", 1)
        parts = key.strip().split(".")
        node = data
        for p in parts[:-1]:
            if not isinstance(node.get(p, {}), dict):
                raise CaseError(f"{key}: {p} is not a section")
            node = node.setdefault(p, {})
        if value.strip() == "":
            node.pop(parts[-1], None)
        else:
            node[parts[-1]] = _parse_value(value.strip())
    return data


def read_case_data(path_or_name: str | Path) -> tuple[dict, Path]:
    """Raw TOML data of a case file or embedded case, and its folder."""
    cases = embedded_cases()
    p = Path(path_or_name)
    aliases = {_code_of(path): name for name, path in cases.items()}
    key = str(path_or_name)
    if not p.exists() and key.replace("-", "_") in cases:
        key = key.replace("-", "_")   # "cable-ring-damper" names the same case as "cable_ring_damper"
    if not p.exists() and (key in cases or key.upper() in aliases):
        p = cases[key] if key in cases else cases[aliases[key.upper()]]
    if not p.exists():
        raise CaseError(f"case: no file or embedded case named {path_or_name!r} "
                        f"(embedded: {', '.join(sorted(cases))})")
    try:
        data = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"case: {p.name} is not valid TOML: {exc}") from None
    return data, p.parent


def _code_of(path: Path) -> str:
    try:
        return str(tomllib.loads(path.read_text()).get("code", "")).upper()
    except (OSError, tomllib.TOMLDecodeError):
        return ""


def validate_case(data: dict, base_dir: str | Path = ".") -> Case:
    """Validate raw case data, raising :class:`CaseError` with a one-line message."""
    try:
        case = Case.model_validate({**data, "base_dir": str(base_dir)})
    except ValidationError as exc:
        raise CaseError(_format_error(exc)) from None
    return case


def load_case(path_or_name: str | Path, overrides: list[str] | None = None) -> Case:
    """Load a case from a TOML path or the name (or code) of an embedded case.

    Parameters
    ----------
    path_or_name : str or Path
        A TOML file, or an embedded case name such as ``"floor_tile"`` or its
        code ``"FT"``.
    overrides : list of str
        ``dotted.key=value`` settings applied before validation.
    """
    data, base = read_case_data(path_or_name)
    return validate_case(apply_overrides(data, overrides or []), base)
