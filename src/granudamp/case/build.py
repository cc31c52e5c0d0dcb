"""From a validated case to the fixed model and the initial positions.

:func:`build` resolves the sizes and count of the spheres, places them
(:mod:`granudamp.filling`), builds the container from its registered kind,
packs the contact tables of the registered normal law, and picks the time
step: ``dt_fraction`` of the Rayleigh step of the smallest sphere (the
smaller of particle and wall material, and below the law's own limit),
lowered slightly so that a sample interval is a whole number of steps.
Nothing here runs the time loop or writes files.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..core import interrupt
from ..core.errors import CaseError
from ..core.fpmath import portable_setup, setup_cube
from ..filling import FillError, place
from ..filling.from_file import read_positions
from ..filling.poured import CAPACITY_SEED, pour_cached, poured_capacity, split_by_capacity
from ..geometry.containers.base import Container
from ..geometry.primitives import check_wall_types
from ..physics.contact import kernel_law
from ..physics.materials import Material, effective_modulus, effective_shear_modulus
from ..physics.restitution import no_tension_damping_scale
from ..sim.model import DamperModel
from .plan import case_motion, check_fill, chosen_cavities, time_step
from .schema import Case


def _radii(case: Case, volume_m3: float, rng: np.random.Generator, capacity: dict | None = None) -> np.ndarray:
    p, fl = case.particles, case.filling
    amounts = [fl.count, fl.fill_ratio, fl.mass_ratio, fl.fill_rate]
    if p.radii_m is not None:
        if any(a is not None for a in amounts):
            raise CaseError("filling: the counts come from particles.counts; remove filling.count, "
                            "fill_ratio, mass_ratio and fill_rate")
        return np.repeat(np.asarray(p.radii_m, float), p.counts)
    rho = p.material.density_kg_m3
    if p.radius_m is not None:
        mean_vol = 4.0 / 3.0 * math.pi * p.radius_m ** 3
    else:
        probe = _sample_distribution(p.distribution, 20000, np.random.default_rng(0))
        mean_vol = float(np.mean(4.0 / 3.0 * math.pi * probe ** 3))
    if fl.count is not None:
        n = fl.count
    elif fl.fill_ratio is not None:
        n = int(round(fl.fill_ratio * volume_m3 / mean_vol))
    elif fl.mass_ratio is not None:
        n = int(round(fl.mass_ratio * fl.system_mass_kg / (rho * mean_vol)))
    elif fl.fill_rate is not None:
        if fl.full_count is None and capacity is None:
            raise CaseError("filling.fill_rate: with the poured layout the spheres need one radius "
                            "(particles.radius_m), or give filling.count")
        n = int(round(fl.fill_rate * (fl.full_count if fl.full_count is not None else capacity["total"])))
    else:
        raise CaseError("filling: give one of count, fill_ratio, mass_ratio and fill_rate")
    if n < 1:
        raise CaseError("filling: the amount asked for is less than one sphere")
    if p.radius_m is not None:
        return np.full(n, p.radius_m)
    return _sample_distribution(p.distribution, n, rng)


#: Rounds of draws of the truncated sampling, each of 4 n: with the kept share the schema requires
#: (``MIN_KEPT_FRACTION``) about 250 are needed; the cap stops a distribution that keeps less.
MAX_SAMPLING_ROUNDS = 2000


def _sample_distribution(d, n: int, rng: np.random.Generator) -> np.ndarray:
    lo, hi = d.min_radius_m, d.max_radius_m
    if d.kind == "uniform" or hi == lo:
        return rng.uniform(lo, hi, n)
    parts, got = [], 0
    for _ in range(MAX_SAMPLING_ROUNDS):
        interrupt.check(None, "while sampling the radii")
        if d.kind == "normal":
            s = rng.normal(d.mean_radius_m, d.std_radius_m, 4 * n)
        else:
            var = math.log(1.0 + (d.std_radius_m / d.mean_radius_m) ** 2)
            s = rng.lognormal(math.log(d.mean_radius_m) - var / 2, math.sqrt(var), 4 * n)
        parts.append(s[(s >= lo) & (s <= hi)])
        got += parts[-1].size
        if got >= n:
            return np.concatenate(parts)[:n]
    raise CaseError(f"particles.distribution: {got} of {n} radii drawn within [min_radius_m, max_radius_m] after "
                    f"{MAX_SAMPLING_ROUNDS} rounds; the range keeps too little of the distribution")


@dataclass
class Built:
    """A case made concrete: model, initial positions and derived figures."""

    case: Case
    container: Container
    particle_material: Material
    wall_material: Material
    model: DamperModel
    positions_m: np.ndarray
    fill_ratio: float
    steps_per_sample: int
    dt_stability_s: float
    filling_info: dict = field(default_factory=dict)


def build(case: Case, on_batch=None) -> Built:
    """Resolve a case: sizes, count, placement, contact tables, time step.

    Parameters
    ----------
    on_batch : callable, optional
        Called between the batches of a poured filling (interrupt checks).

    Notes
    -----
    In portable mode (``simulation.portable``) every input of the compiled
    loop is computed with :mod:`granudamp.core.fpmath` (the same bits on any
    machine); otherwise with NumPy and ``math``.

    Raises
    ------
    CaseError
        For anything non-physical or inconsistent, naming the key; also for a
        normal law or a wall primitive type the compiled kernels have no
        branch for.
    """
    with portable_setup(case.simulation.portable):
        return _build(case, on_batch)


def check_build(case: Case) -> None:
    """Build ``case`` as :func:`build` does and drop it: what ``granudamp run --dry-run`` checks.

    The container, contact tables, radii, count, placement (the random and
    grid layouts, a positions file) and time step are all made, so every
    :class:`CaseError` the run would raise while building is raised here.  A
    poured filling is not poured (that runs the compiled loop); its radii and
    count are checked, unless they depend on the poured capacity.
    """
    with interrupt.handling(), portable_setup(case.simulation.portable):
        _build(case, pour_bed=False)
        interrupt.check(None, "while building the case")


def _build(case: Case, on_batch=None, pour_bed: bool = True) -> Built | None:
    rng = np.random.default_rng(case.filling.seed)
    law = kernel_law(case.contact.normal_model)
    container = case.container.container()
    cavs = container.cavities()
    check_wall_types([kind for cav in cavs for kind, _d in cav.primitives], f"{container.kind!r} container")
    chosen = chosen_cavities(case, len(cavs))
    volume = float(sum(cavs[c].volume_m3 for c in chosen))
    pm = case.particles.material.material()
    wm = case.container.material.material()
    c = case.contact
    model_id = law.law_id
    calibrate = c.no_tension and c.no_tension_calibration

    def scale(e):  # no-tension runs get the dashpot that restores the target e
        return no_tension_damping_scale(model_id, e) if calibrate else 1.0

    pp_par = c.pair_vector(effective_modulus(pm, pm), effective_shear_modulus(pm, pm), c.particle_particle,
                           scale(c.particle_particle.restitution))
    pw_par = c.pair_vector(effective_modulus(pm, wm), effective_shear_modulus(pm, wm), c.particle_wall,
                           scale(c.particle_wall.restitution))
    # a mesh's wall regions: row 0 is the container's own wall, row k region k
    wall_rows = [pw_par]
    for r in getattr(case.container, "regions", None) or []:
        rm = r.material.material() if r.material is not None else wm
        pair = r.particle_wall if r.particle_wall is not None else c.particle_wall
        wall_rows.append(c.pair_vector(effective_modulus(pm, rm), effective_shear_modulus(pm, rm), pair,
                                       scale(pair.restitution)))
    pw_regions = np.stack(wall_rows)
    ptype, pdata, cstart = container.packed()
    sim = case.simulation
    motion = case_motion(case)
    rho = pm.density_kg_m3

    def template(rmin: float, rmax: float | None = None) -> tuple[DamperModel, object]:
        """The model without its spheres, for spheres of radius rmin (smallest) to rmax (largest, for meshes)."""
        step = time_step(case, rmin, rho * 4.0 / 3.0 * math.pi * setup_cube(rmin), motion.period_s)
        empty = np.zeros(0)
        skin = sim.skin_fraction * rmin
        return DamperModel(empty, empty, empty, np.zeros(0, np.int64), ptype, pdata, cstart, model_id,
                           bool(c.no_tension), pp_par, pw_par, np.asarray(sim.gravity_m_s2, float), step.dt_s,
                           skin, motion, mesh=container.mesh_tables(rmax if rmax is not None else rmin, skin),
                           pw_regions=pw_regions, portable=sim.portable), step

    def pour_template(rmin: float) -> DamperModel:
        """The model a pour runs: its step the material's (``dt_fraction`` of the stability estimate, or ``dt_s``),
        not lowered to whole steps per sample, so that a bed and a capacity do not depend on the motion."""
        model, step = template(rmin)
        target = sim.dt_s if sim.dt_s is not None else sim.dt_fraction * step.stable_s
        return dataclasses.replace(model, dt_s=float(target))

    poured = case.filling.layout == "poured"
    capacity = None
    if poured and not pour_bed:   # check_build: the sizes, unless the count needs the poured capacity
        if case.filling.fill_rate is None or case.filling.full_count is not None \
                or case.particles.radius_m is None:
            radii = _radii(case, volume, rng)
            check_fill(radii.size, float(np.sum(4.0 / 3.0 * math.pi * radii ** 3) / volume), volume,
                       float(np.mean(4.0 / 3.0 * math.pi * radii ** 3)))
            template(float(radii.min()), float(radii.max()))
        return None
    if poured and case.particles.radius_m is not None:
        r0 = case.particles.radius_m
        capacity = poured_capacity(pour_template(r0), container, chosen, r0, rho,
                                   _capacity_definition(case), on_batch)
    radii = _radii(case, volume, rng, capacity)
    n = radii.size
    fill = float(np.sum(4.0 / 3.0 * math.pi * radii ** 3) / volume)
    check_fill(n, fill, volume, float(np.mean(4.0 / 3.0 * math.pi * radii ** 3)))
    filling_info = {}
    if poured:
        if capacity is not None and n > capacity["total"]:
            raise FillError(f"filling: {n} spheres asked for, more than the poured capacity of {capacity['total']} "
                            f"(fill ratio {capacity['fill_ratio']:.3f}) of the {container.kind} container")
        per = (split_by_capacity(n, capacity["per_cavity"]) if capacity is not None else
               [int(x) for x in np.bincount(np.arange(n) % len(chosen), minlength=len(chosen))])
        cavity_of = np.repeat(np.asarray(chosen, np.int64), per)
        supply = {k: radii[cavity_of == k] for k in chosen}
        bed, _ = pour_cached(pour_template(float(radii.min())), container, supply, rho, case.filling.seed, on_batch)
        short = {k: supply[k].size - bed.per_cavity[k] for k in chosen if bed.per_cavity[k] < supply[k].size}
        if short:
            got = sum(bed.per_cavity.values())
            cap = (f"; the poured capacity (filling.seed = {CAPACITY_SEED}) is {capacity['total']}"
                   if capacity is not None else "")
            raise FillError(f"filling: {n} spheres asked for, but with filling.seed = {case.filling.seed} only "
                            f"{got} could be poured in{cap}")
        order = np.argsort(bed.cavity, kind="stable")
        pos, radii, cavity_of = bed.positions_m[order], bed.radius_m[order], bed.cavity[order]
        filling_info = {"pour_batches": bed.batches, "pour_settle_s": bed.settle_s}
        if capacity is not None:
            filling_info.update(poured_capacity=capacity["total"], poured_capacity_per_cavity=capacity["per_cavity"],
                                poured_capacity_fill_ratio=capacity["fill_ratio"], fill_rate=n / capacity["total"])
    elif case.filling.layout == "file":
        path = Path(case.filling.positions_path).expanduser()
        pos, radii, cavity_of = read_positions(path if path.is_absolute() else Path(case.base_dir) / path, radii,
                                               container, chosen)
    else:
        cavity_of = np.asarray(chosen, np.int64)[np.arange(n) % len(chosen)]
        cavity_of.sort(kind="stable")
        pos = place(container, radii, cavity_of, case.filling.layout, rng, case.filling.grid_counts,
                    case.filling.grid_gap_m)

    mass = rho * 4.0 / 3.0 * math.pi * setup_cube(radii)
    inertia = 0.4 * mass * radii ** 2
    # time step: a fraction of the Rayleigh step of the smallest sphere
    rmin = float(radii.min())
    base, step = template(rmin, float(radii.max()))
    model = dataclasses.replace(base, radius_m=radii, mass_kg=mass, inertia_kg_m2=inertia, cavity=cavity_of)
    return Built(case, container, pm, wm, model, pos, fill, step.steps_per_sample, step.stable_s, filling_info)


def _capacity_definition(case: Case) -> dict:
    """What a poured capacity depends on, as plain data (hashed for its cache)."""
    d = case.model_dump(mode="json")
    sim = d["simulation"]
    walls = {k: v for k, v in d["container"].items() if k != "mass_kg"}   # the walls, not the container's mass
    return {"container": walls, "particles": d["particles"], "contact": d["contact"],
            "gravity_m_s2": sim["gravity_m_s2"], "dt_s": sim["dt_s"], "dt_fraction": sim["dt_fraction"],
            "skin_fraction": sim["skin_fraction"]}
