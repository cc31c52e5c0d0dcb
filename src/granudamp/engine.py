"""From a validated case to a :class:`~granudamp.result.Result`.

:func:`build` turns a :class:`~granudamp.case.Case` into the fixed
:class:`~granudamp.model.DamperModel` and the initial positions;
:func:`simulate` fills, settles, shakes and counts.  Nothing here writes
files.

Protocol (as the peer runs in ``shared/peers``): the spheres are placed
without overlap, settle under gravity in the container at rest until their
kinetic energy is small, then the excitation starts at t = 0 (a harmonic
motion ``A sin(w t + phi)`` starts with its full velocity).  The ledger is
zeroed at t = 0; the first ``warmup_cycles`` cycles are not counted.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from . import __version__
from .case import RANDOM_CLOSE_PACKING, Case, CaseError
from .contact import LINEAR, NORMAL_MODELS, pair_parameters
from .containers import Annulus, Box, Container, Cylinder
from .filling import FillError, place
from .integrator import MOTION_COUPLED, MOTION_HARMONIC, MOTION_NONE, MOTION_TABLE, container_translation
from .ledger import L_WORK_IN, MECHANISMS, N_LEDGER, N_STATE, S_ELASTIC, S_GRAV, S_KIN_ROT, S_KIN_TRANS, cycle_energies
from .materials import Material, effective_modulus, effective_shear_modulus, rayleigh_time_step
from .model import DamperModel, Motion, Samples, SimulationError, State, advance
from .restitution import no_tension_damping_scale
from .result import Result, Snapshot


def material_of(spec) -> Material:
    """A :class:`Material` from a case's material table."""
    return Material.from_moduli(spec.density_kg_m3, spec.poisson_ratio,
                                youngs_modulus_pa=spec.youngs_modulus_pa,
                                shear_modulus_pa=spec.shear_modulus_pa)


def container_of(spec) -> Container:
    """A :class:`Container` from a case's container table."""
    if spec.type == "box":
        return Box(mass_kg=spec.mass_kg, size_m=tuple(spec.size_m), compartments=tuple(spec.compartments),
                   partition_thickness_m=spec.partition_thickness_m)
    if spec.type in ("annulus", "sector_clamp"):
        return Annulus(mass_kg=spec.mass_kg, inner_diameter_m=spec.inner_diameter_m,
                       outer_diameter_m=spec.outer_diameter_m, length_m=spec.length_m,
                       n_cavities=spec.n_cavities if spec.type == "sector_clamp" else 1,
                       radial_wall_m=spec.radial_wall_m, first_angle_deg=spec.first_angle_deg)
    return Cylinder(mass_kg=spec.mass_kg, diameter_m=spec.diameter_m, length_m=spec.length_m)


def _radii(case: Case, volume_m3: float, rng: np.random.Generator) -> np.ndarray:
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
        n = int(round(fl.fill_rate * fl.full_count))
    else:
        raise CaseError("filling: give one of count, fill_ratio, mass_ratio and fill_rate")
    if n < 1:
        raise CaseError("filling: the amount asked for is less than one sphere")
    if p.radius_m is not None:
        return np.full(n, p.radius_m)
    return _sample_distribution(p.distribution, n, rng)


def _sample_distribution(d, n: int, rng: np.random.Generator) -> np.ndarray:
    lo, hi = d.min_radius_m, d.max_radius_m
    if d.kind == "uniform" or hi == lo:
        return rng.uniform(lo, hi, n)
    out = np.empty(0)
    while out.size < n:
        if d.kind == "normal":
            s = rng.normal(d.mean_radius_m, d.std_radius_m, 4 * n)
        else:
            var = math.log(1.0 + (d.std_radius_m / d.mean_radius_m) ** 2)
            s = rng.lognormal(math.log(d.mean_radius_m) - var / 2, math.sqrt(var), 4 * n)
        out = np.r_[out, s[(s >= lo) & (s <= hi)]]
    return out[:n]


def _motion(case: Case) -> Motion:
    m = case.motion
    direction = np.asarray(m.direction, float)
    direction /= np.linalg.norm(direction)
    rot = m.rotation_rpm * 2.0 * math.pi / 60.0
    if m.type == "harmonic":
        om = 2.0 * math.pi * m.frequency_hz
        params = np.r_[m.amplitude_m, om, math.radians(m.phase_deg), direction]
        return Motion(MOTION_HARMONIC, params, rotation_rad_s=rot, period_s=1.0 / m.frequency_hz)
    if m.type == "rotation":
        return Motion(MOTION_NONE, rotation_rad_s=rot, period_s=m.cycle_s or 60.0 / abs(m.rotation_rpm))
    if m.type == "none":
        return Motion(MOTION_NONE, period_s=m.cycle_s)
    t, x, v = read_recorded_motion(Path(case.base_dir) / m.recorded_csv, direction, m.remove_drift)
    return Motion(MOTION_TABLE, table_t_s=t, table_x_m=x, table_v_m_s=v, rotation_rad_s=rot,
                  period_s=m.cycle_s or float(t[-1] - t[0]))


def read_csv(path: Path, key: str) -> np.ndarray:
    """A numeric CSV with one header line, shape (rows, columns); bad files raise CaseError on ``key``."""
    if not path.exists():
        raise CaseError(f"{key}: file {str(path)!r} not found")
    try:
        return np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as exc:
        raise CaseError(f"{key}: cannot read {path.name}: {exc}") from None


def read_recorded_motion(path: Path, direction: np.ndarray, remove_drift: bool = True):
    """Read an acceleration record and integrate it to velocity and displacement.

    The CSV has a header line and columns ``time_s`` and either one
    acceleration (m/s^2, along ``direction``) or three (x, y, z).  Velocity
    and displacement are trapezoidal integrals from rest; with
    ``remove_drift`` the mean velocity is removed first, so a record of
    ``-A w^2 sin(w t)`` gives back ``A sin(w t)``.

    Returns
    -------
    t_s : ndarray (m,), shifted to start at 0
    x_m, v_m_s : ndarray (m, 3)
    """
    data = read_csv(path, "motion.recorded_csv")
    if data.shape[1] not in (2, 4) or data.shape[0] < 2:
        raise CaseError("motion.recorded_csv: need columns time_s and 1 or 3 accelerations, 2+ rows")
    t = data[:, 0] - data[0, 0]
    if np.any(np.diff(t) <= 0):
        raise CaseError("motion.recorded_csv: times must increase")
    a = data[:, 1:2] * direction[None, :] if data.shape[1] == 2 else data[:, 1:4]
    dt = np.diff(t)[:, None]
    v = np.vstack([np.zeros(3), np.cumsum(0.5 * (a[1:] + a[:-1]) * dt, axis=0)])
    if remove_drift:
        v -= np.trapezoid(v, t, axis=0) / (t[-1] - t[0])
    x = np.vstack([np.zeros(3), np.cumsum(0.5 * (v[1:] + v[:-1]) * dt, axis=0)])
    return t, x, v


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


def build(case: Case) -> Built:
    """Resolve a case: sizes, count, placement, contact tables, time step.

    Raises
    ------
    CaseError
        For anything non-physical or inconsistent, naming the key.
    """
    rng = np.random.default_rng(case.filling.seed)
    container = container_of(case.container)
    cavs = container.cavities()
    chosen = case.filling.cavities if case.filling.cavities is not None else list(range(len(cavs)))
    if not chosen or any(c < 0 or c >= len(cavs) for c in chosen):
        raise CaseError(f"filling.cavities: indices must be in 0..{len(cavs) - 1}")
    volume = float(sum(cavs[c].volume_m3 for c in chosen))
    radii = _radii(case, volume, rng)
    n = radii.size
    fill = float(np.sum(4.0 / 3.0 * math.pi * radii ** 3) / volume)
    if fill > RANDOM_CLOSE_PACKING:
        cap = int(RANDOM_CLOSE_PACKING * volume / np.mean(4.0 / 3.0 * math.pi * radii ** 3))
        raise CaseError(f"filling: {n} spheres fill {fill:.3f} of the cavity volume, above random "
                        f"close packing ({RANDOM_CLOSE_PACKING}); at most about {cap} fit")
    cavity_of = np.asarray(chosen, np.int64)[np.arange(n) % len(chosen)]
    cavity_of.sort(kind="stable")
    try:
        pos = place(container, radii, cavity_of, case.filling.layout, rng, case.filling.grid_counts,
                    case.filling.grid_gap_m)
    except FillError as exc:
        raise CaseError(str(exc)) from None

    pm = material_of(case.particles.material)
    wm = material_of(case.container.material)
    mass = pm.density_kg_m3 * 4.0 / 3.0 * math.pi * radii ** 3
    inertia = 0.4 * mass * radii ** 2
    c = case.contact
    model_id = NORMAL_MODELS[c.normal_model]
    kn = c.normal_stiffness_n_m or 0.0
    pp = c.particle_particle
    pw = c.particle_wall
    calibrate = c.no_tension and c.no_tension_calibration

    def scale(e):  # no-tension runs get the dashpot that restores the target e
        return no_tension_damping_scale(model_id, e) if calibrate else 1.0

    pp_par = pair_parameters(effective_modulus(pm, pm), effective_shear_modulus(pm, pm),
                             pp.restitution, pp.friction, pp.rolling_friction, kn,
                             c.tangential_stiffness_ratio, scale(pp.restitution))
    pw_par = pair_parameters(effective_modulus(pm, wm), effective_shear_modulus(pm, wm),
                             pw.restitution, pw.friction, pw.rolling_friction, kn,
                             c.tangential_stiffness_ratio, scale(pw.restitution))

    # time step: a fraction of the Rayleigh step of the smallest sphere
    rmin = float(radii.min())
    t_r = min(rayleigh_time_step(rmin, pm), rayleigh_time_step(rmin, wm))
    stable = t_r
    if model_id == LINEAR:
        stable = min(t_r, math.sqrt(0.5 * float(mass.min()) / kn))
    sim = case.simulation
    if sim.dt_s is not None:
        if sim.dt_s > stable:
            raise CaseError(f"simulation.dt_s: {sim.dt_s:.4g} s is above the stability estimate "
                            f"{stable:.4g} s ({'Rayleigh time step' if stable == t_r else 'sqrt(m*/k_n)'})")
        target = sim.dt_s
    else:
        if sim.dt_fraction > 1.0:
            raise CaseError(f"simulation.dt_fraction: {sim.dt_fraction} is above 1, beyond the "
                            f"stability estimate {stable:.4g} s")
        target = sim.dt_fraction * stable
    if case.structure is not None:
        # coupled: the container follows the structure; one ledger "cycle" is the whole run
        rot = case.motion.rotation_rpm * 2.0 * math.pi / 60.0 if case.motion else 0.0
        motion = Motion(MOTION_COUPLED, rotation_rad_s=rot, period_s=case.structure.duration_s)
        sample_s = case.structure.sample_s
    else:
        motion = _motion(case)
        sample_s = motion.period_s / sim.samples_per_cycle
    steps_per_sample = max(1, math.ceil(sample_s / target - 1e-9))
    dt = sample_s / steps_per_sample

    ptype, pdata, cstart = container.packed()
    model = DamperModel(radii, mass, inertia, cavity_of, ptype, pdata, cstart, model_id,
                        bool(c.no_tension), pp_par, pw_par, np.asarray(sim.gravity_m_s2, float), dt,
                        sim.skin_fraction * rmin, motion)
    return Built(case, container, pm, wm, model, pos, fill, steps_per_sample, stable)


def _state_energies(model: DamperModel, st: State, elastic: float) -> np.ndarray:
    out = np.zeros(N_STATE)
    out[S_KIN_TRANS] = 0.5 * np.sum(model.mass_kg * np.sum(st.v_m_s ** 2, axis=1))
    out[S_KIN_ROT] = 0.5 * np.sum(model.inertia_kg_m2 * np.sum(st.w_rad_s ** 2, axis=1))
    out[S_GRAV] = -np.sum(model.mass_kg * (st.x_m @ model.gravity_m_s2))
    out[S_ELASTIC] = elastic
    return out


def settle(built: Built, st: State) -> dict:
    """Let the spheres settle under gravity in the container at rest.

    Stops after ``settle_min_s`` once the kinetic energy is below
    ``settle_tolerance * n * m g R`` (mean sphere), or at ``settle_max_s``.
    """
    model, fl = built.model, built.case.filling
    g = float(np.linalg.norm(model.gravity_m_s2))
    window = max(1, int(round(2e-3 / model.dt_s)))
    max_windows = int(math.ceil(fl.settle_max_s / (window * model.dt_s)))
    min_windows = int(math.ceil(fl.settle_min_s / (window * model.dt_s)))
    threshold = fl.settle_tolerance * model.n * float(np.mean(model.mass_kg)) * g * float(np.mean(model.radius_m))
    done, settled, elastic = 0, g == 0.0, 0.0
    while done < max_windows and not (settled and done >= min_windows):
        chunk = min(25, max_windows - done)
        s = advance(model, st, chunk, window, moving=False)
        done += chunk
        kin = s.state_J[:, S_KIN_TRANS] + s.state_J[:, S_KIN_ROT]
        elastic = float(s.state_J[-1, S_ELASTIC])
        settled = g > 0.0 and bool(kin[-1] < threshold)
    dissipated = float(st.ledger_J[:L_WORK_IN].sum())
    return {"settled": bool(settled or max_windows == 0), "settle_s": done * window * model.dt_s,
            "settle_steps": done * window, "settle_dissipated_J": dissipated, "elastic_J": elastic}


def simulate(case: Case, progress: Callable[[float, float, int], None] | None = None) -> Result:
    """Run one case and return its :class:`Result` (no files written).

    Parameters
    ----------
    case : Case
    progress : callable, optional
        Called as ``progress(simulated_s, total_s, steps_done)`` between
        compiled chunks.

    Raises
    ------
    CaseError
        Bad input.
    SimulationError
        The run blew up; the exception carries the samples so far.
    """
    t_start = time.perf_counter()
    built = build(case)
    if case.structure is not None:
        from .coupling import simulate_coupled
        return simulate_coupled(built, progress, t_start)
    model = built.model
    st = State.initial(model, built.positions_m)
    info = settle(built, st)

    # the excitation starts from the pose at t = 0
    mo = model.motion
    pose0 = np.asarray(container_translation(mo.kind, mo.params, mo.table_t_s, mo.table_x_m,
                                             mo.table_v_m_s, 0.0))
    x0 = pose0[:3]
    st.x_m += x0
    st.x_ref_m += x0
    st.ledger_J[:] = 0.0
    st.step = 0
    sim = case.simulation
    spc = sim.samples_per_cycle
    n_cycles = sim.warmup_cycles + sim.counted_cycles
    total_windows = n_cycles * spc
    sps = built.steps_per_sample
    snap_every = spc // case.output.snapshots_per_cycle if case.output.snapshots_per_cycle else 0
    if case.output.snapshots_per_cycle:
        snap_every = max(1, snap_every)
    chunk = snap_every or max(1, min(spc, int(2e5 // max(1, model.n * sps // 10))))
    first = Samples(np.zeros(1), np.zeros((1, N_LEDGER)), _state_energies(model, st, info["elastic_J"])[None],
                    x0[None], pose0[None, 3:], np.zeros((1, 3)))
    parts = [first]
    snapshots = []
    if snap_every:
        snapshots.append(_snapshot(model, st, x0))
    done = 0
    t_loop = time.perf_counter()
    total_s = total_windows * sps * model.dt_s
    try:
        while done < total_windows:
            k = min(chunk, total_windows - done)
            parts.append(advance(model, st, k, sps, moving=True))
            done += k
            if snap_every and done % snap_every == 0:
                snapshots.append(_snapshot(model, st, parts[-1].container_displacement_m[-1]))
            if progress is not None:
                progress(done * sps * model.dt_s, total_s, done * sps)
    except SimulationError as exc:
        exc.samples = Samples.concat(parts + [exc.samples])
        exc.context = {"case": case.model_dump(mode="json"), "dt_s": model.dt_s, "spc": spc,
                       "warm": sim.warmup_cycles, "counted": sim.counted_cycles,
                       "radius_m": model.radius_m, "mass_kg": model.mass_kg}
        raise
    loop_s = time.perf_counter() - t_loop
    samples = Samples.concat(parts)
    steps_exc = total_windows * sps
    summary = _summary(built, samples, info, steps_exc, loop_s, time.perf_counter() - t_start)
    axis = np.zeros(3) if mo.kind == MOTION_NONE else (
        mo.params[3:6] if mo.kind == MOTION_HARMONIC else _dominant_axis(mo.table_x_m))
    return Result(case.name, case.model_dump(mode="json"), model.radius_m.copy(), model.mass_kg.copy(),
                  built.container, np.asarray(axis, float), samples, spc, sim.warmup_cycles,
                  sim.counted_cycles, summary, snapshots)


def _dominant_axis(x: np.ndarray) -> np.ndarray:
    span = np.ptp(x, axis=0)
    if not span.any():
        return np.zeros(3)
    _, _, vt = np.linalg.svd(x - x.mean(axis=0), full_matrices=False)
    return vt[0] * np.sign(vt[0][np.argmax(np.abs(vt[0]))])


def _snapshot(model: DamperModel, st: State, disp: np.ndarray) -> Snapshot:
    t = st.step * model.dt_s
    contact = st.f_n - model.mass_kg[:, None] * model.gravity_m_s2[None, :]
    return Snapshot(t, st.x_m.copy(), st.v_m_s.copy(), st.w_rad_s.copy(), contact,
                    np.asarray(disp, float).copy(), model.motion.rotation_rad_s * t)


def _summary(built: Built, s: Samples, info: dict, steps_exc: int, loop_s: float, wall_s: float,
             cycles: tuple | None = None) -> dict:
    """The summary dict; ``cycles`` = (warm-up, counted, samples per cycle) overrides the case's."""
    case, model = built.case, built.model
    sim = case.simulation
    warm, counted, spc = cycles or (sim.warmup_cycles, sim.counted_cycles, sim.samples_per_cycle)
    b = np.arange(warm, warm + counted + 1) * spc
    cyc = cycle_energies(s.ledger_J, s.state_J, b)
    e = cyc.dissipated_J
    per = cyc.by_ledger_J.mean(axis=0)
    total = float(e.mean())
    by_mech = {m: float(per[2 * k] + per[2 * k + 1]) for k, m in enumerate(MECHANISMS)}
    by_pair = {"particle_particle": float(sum(per[2 * k] for k in range(4))),
               "particle_wall": float(sum(per[2 * k + 1] for k in range(4)))}
    m_total = float(model.mass_kg.sum())
    mo = case.motion
    efficiency = None
    gamma = None
    if mo is not None and mo.type == "harmonic" and mo.amplitude_m > 0:
        om = 2 * math.pi * mo.frequency_hz
        efficiency = total / (0.5 * m_total * (mo.amplitude_m * om) ** 2)
        g = float(np.linalg.norm(model.gravity_m_s2))
        gamma = mo.amplitude_m * om ** 2 / g if g > 0 else None
    steps = steps_exc + info["settle_steps"]
    return {
        "case": case.name,
        "status": "ok",
        "code": case.code,
        "granudamp_version": __version__,
        "n_particles": model.n,
        "particle_mass_kg": m_total,
        "fill_ratio": built.fill_ratio,
        "dt_s": model.dt_s,
        "dt_stability_s": built.dt_stability_s,
        "steps": steps,
        "steps_settle": info["settle_steps"],
        "steps_excitation": steps_exc,
        "simulated_s": steps * model.dt_s,
        "excitation_s": steps_exc * model.dt_s,
        "wall_s": wall_s,
        "loop_wall_s": loop_s,
        "particle_steps_per_s": model.n * steps_exc / loop_s if loop_s > 0 else None,
        "settled": info["settled"],
        "settle_s": info["settle_s"],
        "settle_dissipated_J": info["settle_dissipated_J"],
        "warmup_cycles": warm,
        "cycles_counted": counted,
        "cycle_s": model.motion.period_s,
        "energy_per_cycle_J": total,
        "energy_per_cycle_std_J": float(e.std(ddof=1)) if e.size > 1 else 0.0,
        "dissipated_per_cycle_J": e.tolist(),
        "work_per_cycle_J": cyc.work_in_J.tolist(),
        "dissipated_by_mechanism_J": by_mech,
        "dissipated_by_pair_J": by_pair,
        "collision_share": by_mech["normal_damping"] / total if total > 0 else None,
        "efficiency": efficiency,
        "dimensionless_acceleration": gamma,
        "energy_balance_residual": cyc.residual,
    }
