"""``granudamp characterize``: the damper's apparent-mass map from prescribed-motion DEM runs.

The case runs on a grid of amplitudes and frequencies of its harmonic motion,
each point over several filling seeds, as a resumable study (:mod:`.design`,
:mod:`.runner`; every point counted until its energy per cycle is steady).
:func:`apparent_mass_table` reduces the rows to the map
``M*(ω, X) = M′ − i M″`` at each point ([Masmoudi2016]): ``M′`` the
first-harmonic equivalent mass and ``M″ = c_eq / ω`` from the equivalent
viscous damping (:func:`granudamp.analysis.metrics.equivalent_mass_damping`),
with the standard errors over the seeds, the loss factor ``M″ / M′``, the
energy per cycle and the collision share.  :func:`write_map` writes it as
``apparent_mass.parquet`` with a figure of ``M′/M_p`` and ``M″/M_p`` against
the dimensionless acceleration Γ at each frequency, as the literature plots
them.  :mod:`granudamp.structures.harmonic` takes such a map (as a function
``M*(ω, X)``) to predict a structure's response.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .design import Study, StudyError, case_base, generated_study
from .schema import StudySpec
from .soften import matched_start

MAP_FILE = "apparent_mass.parquet"
AMP, FREQ = "motion.amplitude_m", "motion.frequency_hz"

#: The columns of ``apparent_mass.parquet`` (SI units; ``_se`` the standard error over the seeds).
COLUMNS = ("frequency_hz", "amplitude_m", "dimensionless_acceleration", "particle_mass_kg", "runs",
           "m_prime_kg", "m_prime_se_kg", "m_second_kg", "m_second_se_kg", "loss_factor",
           "energy_per_cycle_J", "energy_per_cycle_se_J", "collision_share", "collision_share_se")


def characterize_study(case: str, amplitudes, frequencies, seeds: int = 3, overrides: list[str] | None = None,
                       counted_cycles: int | None = None) -> Study:
    """The study of a map: ``case`` at every amplitude (m) and frequency (Hz), over ``seeds`` filling seeds.

    Raises
    ------
    StudyError
        No harmonic motion, a coupled structure, a start no seed changes, fewer than 2 seeds, or a bad grid.
    """
    amps = sorted({float(a) for a in amplitudes})
    freqs = sorted({float(f) for f in frequencies})
    if not amps or any(not (a > 0 and math.isfinite(a)) for a in amps):
        raise StudyError(f"--amplitudes: positive amplitudes in m, got {list(amplitudes)}")
    if not freqs or any(not (f > 0 and math.isfinite(f)) for f in freqs):
        raise StudyError(f"--frequencies: positive frequencies in Hz, got {list(frequencies)}")
    if seeds < 2:
        raise StudyError(f"--seeds: {seeds}: at least 2 seeds are needed for the standard errors")
    data, base_dir = case_base(case, overrides)
    if data.get("structure") is not None:
        raise StudyError("structure: characterize drives the container with a prescribed harmonic motion; "
                         "give the damper's case without [structure] and [load]")
    if (data.get("motion") or {}).get("type", "harmonic") != "harmonic":
        raise StudyError(f"motion.type: {data['motion']['type']!r}: the map needs a harmonic motion")
    if matched_start(data):
        raise StudyError("filling.layout: no seed changes this case's start, so the map's standard errors "
                         "cannot be measured; use a random or poured layout")
    fixed = {} if counted_cycles is None else {"simulation.counted_cycles": int(counted_cycles)}
    name = f"characterize_{data.get('name', Path(str(case)).stem)}"
    spec = StudySpec.model_validate({
        "name": name, "description": f"apparent-mass map of {case}", "base": str(case), "set": fixed,
        "metrics": ["equivalent_mass_kg", "equivalent_damping_n_s_m", "energy_per_cycle_J"],
        "axes": [{"key": FREQ, "values": freqs}, {"key": AMP, "values": amps},
                 {"key": "filling.seed", "values": list(range(1, seeds + 1))}]})
    if counted_cycles is not None:
        spec = spec.model_copy(update={"until_steady": False})
    else:   # each point counted until steady, as a sweep counts it (at least 3 cycles)
        spec = spec.model_copy(update={"set": {**spec.set, "simulation.counted_cycles": "until_steady",
                                               "simulation.min_cycles": 3}})
    study = generated_study(spec, data, base_dir, str(case))
    return study


def auto_grid(damper, around, n_frequencies: int = 5, n_amplitudes: int = 10) -> tuple[list, list, dict]:
    """A map's grid chosen around the modes of the structure that will carry the damper.

    Parameters
    ----------
    damper : Case
        The damper's case (its particles give the mass ``m_p``, from the run's plan).
    around : Case
        A coupled case: its ``[structure]`` carrying its container, and a sine ``[load]``
        (``harmonic_force``, ``sine_sweep`` or ``base_harmonic``).
    n_frequencies, n_amplitudes : int
        Frequencies per mode and amplitudes of the grid.

    Returns
    -------
    frequencies_hz, amplitudes_m : list of float
        For each mode the load reaches (the one nearest a harmonic load's frequency; every mode
        inside a sweep's band), ``n_frequencies`` from 0.9 times its frequency with the particles
        as a rigid mass to 1.05 times its frequency with the container only, and a harmonic
        load's own frequency.  The amplitudes are spaced evenly in log from 0.3 times the
        smallest to 1.5 times the largest attachment amplitude of the structure at those
        frequencies, with the container only and with the particles rigid: the damper's M″ ≥ 0
        lies between.
    info : dict
        ``modes_hz`` (the modes chosen, container only), ``particle_mass_kg`` (the estimate).
    """
    from ..case.plan import plan
    from ..structures.harmonic import bare_response

    if around.structure is None or around.load is None or \
            around.load.type not in ("harmonic_force", "sine_sweep", "base_harmonic"):
        raise StudyError("--around: a coupled case with [structure] and a sine [load] (harmonic_force, "
                         "sine_sweep or base_harmonic)")
    p = damper.particles
    r = p.radius_m if p.radius_m is not None else (
        float(np.mean(p.radii_m)) if p.radii_m is not None
        else 0.5 * (p.distribution.min_radius_m + p.distribution.max_radius_m))
    m_p = float(plan(damper).n_particles) * p.material.density_kg_m3 * 4.0 / 3.0 * math.pi * r ** 3
    s = around.structure.structure(around.base_dir)
    m_c = around.container.mass_kg
    count = s.n_dof
    f_c = s.natural_frequencies_hz(m_c, count)
    f_p = s.natural_frequencies_hz(m_c + m_p, count)
    load = around.load
    if load.type == "sine_sweep":
        lo, hi = sorted((load.start_hz, load.end_hz))
        chosen = [k for k in range(count) if lo <= f_c[k] <= hi or lo <= f_p[k] <= hi]
        if not chosen:
            raise StudyError(f"--around: no mode of the structure lies in the sweep's band {lo:g}-{hi:g} Hz")
    else:
        chosen = [int(np.argmin(np.abs(f_c - load.frequency_hz)))]
    freqs = {float(load.frequency_hz)} if load.type != "sine_sweep" else set()
    for k in chosen:
        freqs.update(float(f) for f in np.linspace(0.9 * f_p[k], 1.05 * f_c[k], n_frequencies))
    force = np.zeros(s.n_dof)
    base = load.acceleration_m_s2 if load.type == "base_harmonic" else 0.0
    if load.type != "base_harmonic":
        force[load.force_dof(s)] = load.amplitude
    x = [abs(bare_response(s, 2 * math.pi * f, force, m, base_acceleration_m_s2=base).x0[s.attach_dof])
         for f in freqs for m in (m_c, m_c + m_p)]
    amps = np.geomspace(0.3 * min(x), 1.5 * max(x), n_amplitudes)
    return (sorted({float(f"{f:.4g}") for f in freqs}), [float(f"{a:.3g}") for a in amps],
            {"modes_hz": [float(f_c[k]) for k in chosen], "particle_mass_kg": m_p})


def _mean_se(v: np.ndarray) -> tuple[float, float]:
    v = v[np.isfinite(v)]
    if v.size == 0:
        return math.nan, math.nan
    return float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan


def apparent_mass_table(df):
    """The map, one row per (frequency, amplitude) with finished runs (:data:`COLUMNS`), as a DataFrame."""
    import pandas as pd

    ok = df[df["status"] == "ok"]
    rows = []
    for (f, a), g in ok.groupby([FREQ, AMP], sort=True):
        w = 2 * math.pi * float(f)
        mp, mp_se = _mean_se(g["equivalent_mass_kg"].to_numpy(float))
        ms, ms_se = _mean_se(g["equivalent_damping_n_s_m"].to_numpy(float) / w)
        e, e_se = _mean_se(g["energy_per_cycle_J"].to_numpy(float))
        c, c_se = _mean_se(g["collision_share"].to_numpy(float))
        rows.append({"frequency_hz": float(f), "amplitude_m": float(a),
                     "dimensionless_acceleration": float(g["dimensionless_acceleration"].mean()),
                     "particle_mass_kg": float(g["particle_mass_kg"].mean()), "runs": int(len(g)),
                     "m_prime_kg": mp, "m_prime_se_kg": mp_se, "m_second_kg": ms, "m_second_se_kg": ms_se,
                     "loss_factor": ms / mp if mp else math.nan, "energy_per_cycle_J": e,
                     "energy_per_cycle_se_J": e_se, "collision_share": c, "collision_share_se": c_se})
    return pd.DataFrame(rows, columns=list(COLUMNS))


def write_map(out: Path, df, plots: bool = True):
    """Write ``apparent_mass.parquet`` (and ``apparent_mass.png``) into ``out``; returns the map."""
    from ..io.atomic import atomic_file

    table = apparent_mass_table(df)
    with atomic_file(Path(out) / MAP_FILE) as fh:
        table.to_parquet(fh, index=False)
    if plots and len(table):
        _figure(Path(out) / "apparent_mass.png", table)
    return table


def _figure(path: Path, t) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.6), constrained_layout=True)
    for f, g in t.groupby("frequency_hz"):
        mp = g["particle_mass_kg"].to_numpy()
        gam = g["dimensionless_acceleration"].to_numpy()
        a.errorbar(gam, g["m_prime_kg"] / mp, yerr=2 * g["m_prime_se_kg"] / mp, fmt="o-", capsize=2,
                   label=f"{f:g} Hz")
        b.errorbar(gam, g["m_second_kg"] / mp, yerr=2 * g["m_second_se_kg"] / mp, fmt="o-", capsize=2,
                   label=f"{f:g} Hz")
    for ax, lab in ((a, "M′ / M_particles"), (b, "M″ / M_particles")):
        ax.set_xscale("log")
        ax.set_xlabel("Γ = A ω² / g")
        ax.set_ylabel(lab)
    b.set_yscale("log")
    a.legend(fontsize=8)
    fig.suptitle("apparent mass M* = M′ − i M″ (mean ± 2 SE over seeds)")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def map_function(table):
    """``M*(ω, X)`` (kg, complex) from a map, for :mod:`granudamp.structures.harmonic`.

    At each frequency of the map, M′ and M″ are interpolated linearly in log X; between
    frequencies, linearly in the frequency.  Outside the map's amplitudes or frequencies it
    refuses (ValueError naming the value): it never extrapolates.  ``X`` may be an array of
    amplitudes at one frequency (the function's ``vectorized`` attribute says so to the solver).
    """
    import bisect

    freqs = sorted({float(f) for f in table["frequency_hz"]})
    per = {}
    for f in freqs:
        g = table[table["frequency_hz"] == f].sort_values("amplitude_m")
        per[f] = (np.log(g["amplitude_m"].to_numpy(float)), g["m_prime_kg"].to_numpy(float),
                  g["m_second_kg"].to_numpy(float))

    def at(f_hz: float, x_m):
        lx, mp, ms = per[f_hz]
        u = np.log(x_m)
        if np.any(u < lx[0]) or np.any(u > lx[-1]):
            bad = float(np.min(x_m) if np.any(u < lx[0]) else np.max(x_m))
            raise ValueError(f"amplitude {bad:.4g} m is outside the map at {f_hz:g} Hz "
                             f"({math.exp(lx[0]):.4g} to {math.exp(lx[-1]):.4g} m)")
        return np.interp(u, lx, mp) - 1j * np.interp(u, lx, ms)

    def mstar(w: float, x_m):
        f = w / (2 * math.pi)
        # a frequency of the map given back through ω = 2π f may differ from it in its last bit
        f = freqs[0] if abs(f - freqs[0]) <= 1e-12 * freqs[0] else freqs[-1] if abs(f - freqs[-1]) <= 1e-12 * \
            freqs[-1] else f
        if not (freqs[0] <= f <= freqs[-1]):
            raise ValueError(f"frequency {f:.6g} Hz is outside the map ({freqs[0]:g} to {freqs[-1]:g} Hz)")
        k = bisect.bisect_left(freqs, f)
        if freqs[k] == f:
            value = at(f, x_m)
        else:
            f0, f1 = freqs[k - 1], freqs[k]
            u = (f - f0) / (f1 - f0)
            value = (1 - u) * at(f0, x_m) + u * at(f1, x_m)
        return complex(value) if np.ndim(value) == 0 else value
    mstar.vectorized = True
    return mstar
