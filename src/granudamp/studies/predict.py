"""A structure's response with the damper, from the damper's apparent-mass map: what ``granudamp predict`` computes.

The map is an ``apparent_mass.parquet`` of ``granudamp characterize``
(:mod:`granudamp.studies.characterize`); the structure is any coupled case's
``[structure]`` carrying the case's container.  :func:`predict` solves the
harmonic balance at the attachment (:mod:`granudamp.structures.harmonic`):

* for the case's sine load (``harmonic_force``, ``sine_sweep`` or
  ``base_harmonic``), a stepped sine over the band, up and down, with the jumps,
  the bare structure's response (the container's mass only), the peak
  reduction and the damping the damper adds to each mode in the band
  (:func:`granudamp.structures.harmonic.mode_damping`);
* for a base-acceleration PSD (a table, as DO-160 curves are given), the
  random response by equivalent linearisation: the attachment's acceleration
  PSD and RMS with and without the particles.

Outside the map's amplitudes or frequencies it refuses (:class:`PredictError`,
one line): it never extrapolates.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..core.errors import CaseError
from .characterize import MAP_FILE, map_function

#: standard gravity, m/s^2 (a PSD in g²/Hz)
G0 = 9.80665
#: the sine loads predict reads
SINE_LOADS = ("harmonic_force", "sine_sweep", "base_harmonic")
#: frequencies of the random response's grid (log-spaced over its band)
RANDOM_POINTS = 2000


class PredictError(CaseError):
    """Input predict cannot use: one line naming the option or key."""


def read_map(path: Path):
    """The apparent-mass map (a DataFrame) at ``path`` (the parquet or its folder)."""
    import pandas as pd

    path = Path(path)
    path = path / MAP_FILE if path.is_dir() else path
    try:
        table = pd.read_parquet(path)
    except (OSError, ValueError) as exc:
        raise PredictError(f"--damper: {path} cannot be read as an apparent-mass map ({type(exc).__name__})") \
            from None
    need = {"frequency_hz", "amplitude_m", "m_prime_kg", "m_second_kg"}
    if not need <= set(table.columns) or len(table) == 0:
        raise PredictError(f"--damper: {path} is not an apparent-mass map "
                           f"(no {', '.join(sorted(need - set(table.columns))) or 'rows'})")
    table = table[np.isfinite(table["m_prime_kg"]) & np.isfinite(table["m_second_kg"])]
    counts = table.groupby("frequency_hz")["amplitude_m"].nunique()
    if len(counts) == 0 or counts.min() < 2:
        raise PredictError(f"--damper: {path}: every frequency of the map needs at least 2 amplitudes")
    return table


def read_psd(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """A base-acceleration PSD table: CSV with ``frequency_hz`` and ``psd_g2_hz`` or ``psd_m2_s4_hz``.

    Returns
    -------
    frequency_hz, psd_m2_s4_hz : ndarray (k,)
        The breakpoints, increasing, and the one-sided PSD there, (m/s²)²/Hz.  Between them the
        PSD is a straight line on log-log axes, as test specifications draw it.
    """
    import pandas as pd

    try:
        df = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise PredictError(f"--psd: {path} cannot be read as a CSV table ({type(exc).__name__})") from None
    if "frequency_hz" not in df.columns or not ({"psd_g2_hz", "psd_m2_s4_hz"} & set(df.columns)):
        raise PredictError(f"--psd: {path}: needs the columns frequency_hz and psd_g2_hz (or psd_m2_s4_hz)")
    if {"psd_g2_hz", "psd_m2_s4_hz"} <= set(df.columns):
        raise PredictError(f"--psd: {path}: give psd_g2_hz or psd_m2_s4_hz, not both")
    f = pd.to_numeric(df["frequency_hz"], errors="coerce").to_numpy(float)
    col = "psd_g2_hz" if "psd_g2_hz" in df.columns else "psd_m2_s4_hz"
    s = pd.to_numeric(df[col], errors="coerce").to_numpy(float) * (G0 ** 2 if col == "psd_g2_hz" else 1.0)
    if f.size < 2 or not np.all(np.isfinite(f)) or not np.all(np.isfinite(s)):
        raise PredictError(f"--psd: {path}: at least 2 rows of numbers")
    if np.any(f <= 0) or np.any(np.diff(f) <= 0):
        raise PredictError(f"--psd: {path}: frequency_hz must be positive and increasing")
    if np.any(s <= 0):
        raise PredictError(f"--psd: {path}: {col} must be positive (a log-log table)")
    return f, s


def psd_at(f_hz: np.ndarray, table_f: np.ndarray, table_s: np.ndarray) -> np.ndarray:
    """The PSD table read at ``f_hz`` (inside it), straight lines between breakpoints on log-log axes."""
    return np.exp(np.interp(np.log(f_hz), np.log(table_f), np.log(table_s)))


@dataclass
class Prediction:
    """What :func:`predict` found: ``data`` (JSON-able) and the sweep and random response for the figures."""

    data: dict
    sweep: object | None
    random: object | None


def predict(case, table, band: tuple[float, float] | None, steps: int, psd=None) -> Prediction:
    """The structure's response with the damper of ``table`` (a map) under the case's sine load and ``psd``.

    Parameters
    ----------
    case : Case
        A coupled case (``[structure]``, ``[container]`` and ``[load]``).
    table : DataFrame
        The apparent-mass map (:func:`read_map`).
    band : (float, float) or None
        Frequencies, Hz (default: a sweep's, else the map's, else the PSD's).
    steps : int
        Frequencies of the stepped sine.
    psd : (ndarray, ndarray), optional
        A base-acceleration PSD (:func:`read_psd`).
    """
    from ..structures.base import StructureError
    from ..structures.harmonic import frequency_sweep, mode_damping, random_response

    if case.structure is None:
        raise PredictError("structure: predict needs a coupled case, with [structure]")
    sine = case.load is not None and case.load.type in SINE_LOADS
    if not sine and psd is None:
        got = "no [load]" if case.load is None else f"load.type {case.load.type!r}"
        raise PredictError(f"load.type: predict takes a sine load ({', '.join(SINE_LOADS)}) or --psd; the case has "
                           f"{got}")
    try:
        structure = case.structure.structure(case.base_dir)
        dof = case.load.force_dof(structure) if sine else None
    except (CaseError, StructureError) as exc:
        raise PredictError(str(exc)) from None
    fmin, fmax = float(table["frequency_hz"].min()), float(table["frequency_hz"].max())
    if band is not None:
        lo, hi = band
    elif sine and case.load.type == "sine_sweep":
        lo, hi = sorted((case.load.start_hz, case.load.end_hz))
    elif psd is not None and not sine:
        lo, hi = float(psd[0][0]), float(psd[0][-1])
    else:
        lo, hi = fmin, fmax
    if not hi > lo:
        raise PredictError(f"--band: the map holds one frequency ({fmin:g} Hz): a band needs two; characterize the "
                           f"damper at more frequencies")
    if lo < fmin or hi > fmax:
        raise PredictError(f"--band: {lo:g}-{hi:g} Hz leaves the map's frequencies ({fmin:g}-{fmax:g} Hz); "
                           f"characterize the damper there first, or give --band inside the map")
    if psd is not None and (lo < psd[0][0] or hi > psd[0][-1]):
        raise PredictError(f"--psd: the band {lo:g}-{hi:g} Hz leaves the PSD's table ({psd[0][0]:g}-"
                           f"{psd[0][-1]:g} Hz); give --band inside both")
    mstar = map_function(table)
    x_lo, x_hi = float(table["amplitude_m"].min()), float(table["amplitude_m"].max())
    m_c = case.container.mass_kg
    data = {"case": case.name, "structure": structure.name, "attach_dof": int(structure.attach_dof),
            "container_mass_kg": m_c, "band_hz": [lo, hi], "map_amplitudes_m": [x_lo, x_hi],
            "map_frequencies_hz": sorted({float(v) for v in table["frequency_hz"]})}
    sw = rnd = None
    if sine:
        force = np.zeros(structure.n_dof)
        base_acc = 0.0
        if case.load.type == "base_harmonic":
            base_acc = case.load.acceleration_m_s2
            data["load"] = {"type": "base_harmonic", "base_acceleration_m_s2": base_acc}
        else:
            force[dof] = case.load.amplitude
            data["load"] = {"type": case.load.type, "force_n": case.load.amplitude, "dof": int(dof)}
        f = np.linspace(lo, hi, steps)
        t0 = time.perf_counter()
        try:
            sw = frequency_sweep(structure, f, force, mstar, x_lo, x_hi, container_mass_kg=m_c,
                                 base_acceleration_m_s2=base_acc)
            modes = mode_damping(structure, sw, mstar, m_c)
        except StructureError as exc:
            raise PredictError(f"--damper: {exc}: the response leaves the map's amplitudes") from None
        except ValueError as exc:
            raise PredictError(f"--damper: {exc}") from None
        solve_s = time.perf_counter() - t0
        peak_bare, peak = float(sw.bare_m.max()), float(np.nanmax(np.fmax(sw.up_m, sw.down_m)))
        data.update({"solve_s": solve_s, "frequency_hz": f.tolist(), "up_m": sw.up_m.tolist(),
                     "down_m": sw.down_m.tolist(), "bare_m": sw.bare_m.tolist(),
                     "jumps_up_hz": sw.jumps_up_hz, "jumps_down_hz": sw.jumps_down_hz,
                     "peak_bare_m": peak_bare, "peak_m": peak, "peak_reduction": peak_bare / peak,
                     "modes": [vars(m) for m in modes]})
    if psd is not None:
        fr = np.geomspace(lo, hi, RANDOM_POINTS)
        s_in = psd_at(fr, *psd)
        t0 = time.perf_counter()
        try:
            rnd = random_response(structure, fr, s_in, np.zeros(structure.n_dof), mstar, m_c, base=True)
        except (StructureError, ValueError) as exc:
            raise PredictError(f"--psd: {exc}") from None
        w4 = (2 * math.pi * fr) ** 4
        acc, acc_bare = rnd.psd_m2_hz * w4, rnd.bare_psd_m2_hz * w4
        data["random"] = {
            "solve_s": time.perf_counter() - t0, "iterations": rnd.iterations,
            "input_rms_m_s2": math.sqrt(np.trapezoid(s_in, fr)),
            "rms_m": rnd.rms_m, "bare_rms_m": rnd.bare_rms_m,
            "rms_acceleration_m_s2": math.sqrt(np.trapezoid(acc, fr)),
            "bare_rms_acceleration_m_s2": math.sqrt(np.trapezoid(acc_bare, fr)),
            "linearised_at_m": rnd.amplitude_m, "frequency_hz": fr.tolist(),
            "input_psd_m2_s4_hz": s_in.tolist(), "acceleration_psd_m2_s4_hz": acc.tolist(),
            "bare_acceleration_psd_m2_s4_hz": acc_bare.tolist()}
    return Prediction(data, sw, rnd)


def figures(out: Path, pred: Prediction) -> list[Path]:
    """``predict.png`` (the stepped sine) and ``random.png`` (the acceleration PSDs), as there are."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    d = pred.data

    def save(name, fig, ax, xlabel, ylabel, title):
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(f"{d['case']}: {title}")
        ax.legend(fontsize=8)
        paths.append(out / name)
        fig.savefig(paths[-1], dpi=110)
        plt.close(fig)

    if pred.sweep is not None:
        sw = pred.sweep
        fig, ax = plt.subplots(figsize=(6.5, 3.8), constrained_layout=True)
        ax.semilogy(sw.frequency_hz, sw.bare_m, "k--", label="bare (container only)")
        ax.semilogy(sw.frequency_hz, sw.up_m, "C0-", label="with the damper, sweep up")
        ax.semilogy(sw.frequency_hz, sw.down_m, "C1:", label="with the damper, sweep down")
        for j in sw.jumps_up_hz + sw.jumps_down_hz:
            ax.axvline(j, color="0.6", lw=0.8)
        save("predict.png", fig, ax, "frequency (Hz)", "attachment amplitude (m)",
             "harmonic balance with the apparent-mass map")
    if pred.random is not None:
        r = d["random"]
        fig, ax = plt.subplots(figsize=(6.5, 3.8), constrained_layout=True)
        ax.loglog(r["frequency_hz"], r["bare_acceleration_psd_m2_s4_hz"], "k--",
                  label=f"bare, RMS {r['bare_rms_acceleration_m_s2']:.3g} m/s²")
        ax.loglog(r["frequency_hz"], r["acceleration_psd_m2_s4_hz"], "C0-",
                  label=f"with the damper, RMS {r['rms_acceleration_m_s2']:.3g} m/s²")
        ax.loglog(r["frequency_hz"], r["input_psd_m2_s4_hz"], "C2:", label="base input")
        save("random.png", fig, ax, "frequency (Hz)", "attachment acceleration PSD ((m/s²)²/Hz)",
             "random base excitation, equivalent linearisation")
    return paths
