"""Dampers coupled two-way to a structure, and the response metrics.

The container follows the attachment DOF of a :class:`~granudamp.structures.Structure`
(its own mass added there) and the force of the particles on the container
goes back into the structure in the same step (see
:func:`granudamp.integrator.run_windows`, ``MOTION_COUPLED``).  The same
command runs the reference under the same load, so the normalized response is
computed in one go: the bare structure (``structure.reference = "bare"``, no
container, no particles: seed 001's "original structure") or the structure
with the empty container (``"empty_container"``: seed 004's "cavity system").
The series and summary keys call the reference ``bare``.

Metrics (``summary.json``):

* ``structure_modes_hz`` - lowest modes of the structure carrying the empty container;
* ``normalized_response`` - ``a_RMS(with damper) / a_RMS(bare)`` at the
  response node (thesis eq. 2.7, seed 001 eqs. 13-14);
* ``windowed_normalized_response`` - the same over consecutive windows
  (0.8 s, thesis Fig. 2.23b), as (window centre s, value) pairs;
* ``vibration_reduction_ratio`` - ``(a - a_k) / a`` of the spectral amplitude
  at the dominant frequency of the bare response (seed 004 eq. 5);
* ``added_damping_ratio`` - free decay only: damping ratio of the attachment
  displacement from the logarithmic decrement of its peaks, less the bare
  structure's;
* ``coupled_energy_balance_residual`` - |load work + base work - (change of
  structure and particle energy) - structural and particle dissipation| over
  the energy input.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from .case import CaseError
from .integrator import MOTION_COUPLED
from .ledger import L_WORK_IN, dissipated_total, mechanical
from .model import Coupling, DamperModel, Motion, Samples, State, advance
from .result import Result
from .structures import (
    Structure,
    StructureError,
    beam,
    from_matrices,
    modal_model,
    sdof,
    taut_string,
)


def build_structure(spec, base_dir: str = ".") -> Structure:
    """A :class:`Structure` from a case's ``structure`` table."""
    try:
        if spec.type == "sdof":
            s = sdof(spec.mass_kg, spec.stiffness_n_m, spec.damping_ratio)
        elif spec.type == "string":
            s = taut_string(spec.length_m, spec.tension_n, spec.mass_per_length_kg_m, spec.n_elements,
                            spec.attach_x_m, spec.bending_stiffness_n_m2, spec.damping_ratio)
        elif spec.type == "beam":
            s = beam(spec.length_m, spec.youngs_modulus_pa, spec.density_kg_m3, spec.outer_diameter_m,
                     spec.wall_m, spec.n_elements, spec.support, spec.attach_x_m, spec.damping_ratio)
        else:
            ray = None
            if spec.rayleigh_alpha is not None or spec.rayleigh_beta is not None:
                ray = (spec.rayleigh_alpha or 0.0, spec.rayleigh_beta or 0.0)
            s = from_matrices(Path(base_dir) / spec.matrices, spec.attach_dof, spec.damping_ratio, ray)
    except StructureError as exc:
        raise CaseError(str(exc)) from None
    if spec.attach_x_m is not None and spec.type in ("string", "beam") and spec.attach_x_m > spec.length_m:
        raise CaseError(f"structure.attach_x_m: {spec.attach_x_m} m is beyond the length {spec.length_m} m")
    return s


def _dof_of(structure: Structure, x_m, dof, key: str, default: int) -> int:
    if dof is not None:
        if not 0 <= dof < structure.n_dof:
            raise CaseError(f"{key}: DOF {dof} does not exist (the structure has {structure.n_dof})")
        return int(dof)
    if x_m is not None:
        if x_m > structure.node_x_m.max() + 1e-12:
            raise CaseError(f"{key}: {x_m} m is beyond the structure")
        return structure.dof_at(x_m)
    return default


def load_table(load, duration_s: float, dt_s: float, base_dir: str = "."):
    """Rows t, g(t), base displacement, base velocity, sampled finely enough for the load."""
    kind = load.type
    if kind.startswith("recorded"):
        from .engine import read_csv
        data = read_csv(Path(base_dir) / load.recorded_csv, "load.recorded_csv")
        if data.shape[1] != 2 or data.shape[0] < 2 or np.any(np.diff(data[:, 0]) <= 0):
            raise CaseError("load.recorded_csv: need two columns (time_s, value) with increasing times")
        t, g = data[:, 0] - data[0, 0], data[:, 1]
    else:
        f = load.frequency_hz or max(load.start_hz or 1.0, load.end_hz or 1.0)
        n = int(math.ceil(duration_s * f * 400)) + 2
        t = np.linspace(0.0, duration_s * 1.001, n)
        if kind in ("harmonic_force", "base_harmonic"):
            g = load.amplitude * np.sin(2 * math.pi * load.frequency_hz * t)
        elif kind == "sine_sweep":
            rate = (load.end_hz - load.start_hz) / duration_s
            g = load.amplitude * np.sin(2 * math.pi * (load.start_hz * t + 0.5 * rate * t * t))
        else:
            g = np.zeros_like(t)
    ub = np.zeros_like(t)
    vb = np.zeros_like(t)
    if kind in ("base_harmonic", "recorded_base"):
        if kind == "base_harmonic":
            # base acceleration a0 sin(w t): displacement -a0/w^2 sin(w t), which starts with its
            # full velocity, as a prescribed harmonic motion does
            om = 2 * math.pi * load.frequency_hz
            ub = -load.amplitude / om ** 2 * np.sin(om * t)
            vb = -load.amplitude / om * np.cos(om * t)
        else:
            dt = np.diff(t)
            vb = np.r_[0.0, np.cumsum(0.5 * (g[1:] + g[:-1]) * dt)]
            ub = np.r_[0.0, np.cumsum(0.5 * (vb[1:] + vb[:-1]) * dt)]
    return np.vstack([t, g, ub, vb])


def _rms(a):
    return float(np.sqrt(np.mean(a ** 2))) if a.size else float("nan")


def log_decrement_damping(t: np.ndarray, u: np.ndarray) -> float:
    """Damping ratio from the positive peaks of a free decay (least squares on ln peaks)."""
    i = np.flatnonzero((u[1:-1] > u[:-2]) & (u[1:-1] >= u[2:]) & (u[1:-1] > 0)) + 1
    if i.size < 3:
        return float("nan")
    tp, up = t[i], np.log(u[i])
    slope = np.polyfit(tp, up, 1)[0]            # -zeta w
    wd = 2 * math.pi / np.mean(np.diff(tp))
    zw = -slope
    return float(zw / math.sqrt(wd * wd + zw * zw))


def dominant_amplitude(t: np.ndarray, a: np.ndarray, f_hz: float | None = None):
    """Frequency (Hz) of the largest spectral line of ``a`` and the amplitude there."""
    n = a.size
    spec = np.abs(np.fft.rfft(a * np.hanning(n))) * 2 / np.sum(np.hanning(n))
    freqs = np.fft.rfftfreq(n, t[1] - t[0])
    k = int(np.argmax(spec[1:]) + 1) if f_hz is None else int(np.argmin(np.abs(freqs - f_hz)))
    return float(freqs[k]), float(spec[k])


def _initial_modal(case, modal, state):
    ld = case.load
    if ld.type != "free_decay":
        return
    k = ld.initial_mode - 1
    if k >= modal.omega_rad_s.size:
        raise CaseError(f"load.initial_mode: mode {ld.initial_mode} is not among the retained modes")
    pa = modal.phi_attach[k]
    if abs(pa) < 1e-12:
        raise CaseError(f"load.initial_mode: mode {ld.initial_mode} does not move the attachment")
    state[0, k] = ld.initial_displacement_m / pa


def simulate_coupled(built, progress=None, t_start=None) -> Result:
    """Run a coupled case and the bare structure; a Result with ``structure`` series."""
    from .engine import _state_energies, _summary, settle

    t_start = t_start or time.perf_counter()
    case, model = built.case, built.model
    sp, ld = case.structure, case.load
    structure = build_structure(sp, case.base_dir)
    axis = np.asarray(sp.direction, float)
    axis /= np.linalg.norm(axis)
    base = ld.type in ("base_harmonic", "recorded_base")
    load_dof = None if base or ld.type == "free_decay" else _dof_of(structure, ld.at_x_m, ld.dof, "load.at_x_m",
                                                                     structure.attach_dof)
    resp = _dof_of(structure, sp.response_x_m, sp.response_dof, "structure.response_x_m", structure.attach_dof)
    m_cont = built.container.mass_kg
    try:
        modal = modal_model(structure, m_cont, model.dt_s, load_dof, base, [structure.attach_dof, resp])
        ref_mass = m_cont if sp.reference == "empty_container" else 0.0
        bare_modal = modal_model(structure, ref_mass, model.dt_s, load_dof, base, [structure.attach_dof, resp])
    except StructureError as exc:
        raise CaseError(str(exc)) from None
    table = load_table(ld, sp.duration_s, model.dt_s, case.base_dir)
    n_samples = int(round(sp.duration_s / sp.sample_s))
    sps = built.steps_per_sample

    results = {}
    for label, mm, particles in (("damper", modal, True), ("bare", bare_modal, False)):
        if particles:
            m = model
            x0 = built.positions_m
        else:
            m = DamperModel(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, np.int64), model.prim_type,
                            model.prim_data, model.cavity_start, model.normal_model, model.no_tension,
                            model.pp_par, model.pw_par, model.gravity_m_s2, model.dt_s, model.skin_m,
                            model.motion)  # replaced below
            x0 = np.zeros((0, 3))
        coupling = Coupling(np.vstack([mm.omega_rad_s, mm.zeta, mm.phi_attach, mm.phi_load]),
                            np.zeros((4, mm.omega_rad_s.size)), table, axis)
        _initial_modal(case, mm, coupling.state)
        m.motion = Motion(MOTION_COUPLED, rotation_rad_s=model.motion.rotation_rad_s, period_s=sp.duration_s,
                          coupling=coupling)
        st = State.initial(m, x0)
        info = settle(built, st) if particles else {"settled": True, "settle_s": 0.0, "settle_steps": 0,
                                                    "settle_dissipated_J": 0.0, "elastic_J": 0.0}
        u0 = float(mm.phi_attach @ coupling.state[0] + table[2, 0])
        st.x_m += u0 * axis
        st.x_ref_m += u0 * axis
        st.ledger_J[:] = 0.0
        st.step = 0
        e0 = _state_energies(m, st, info["elastic_J"])
        parts = []
        done = 0
        chunk = max(1, min(n_samples, 50))
        t_loop = time.perf_counter()
        while done < n_samples:
            k = min(chunk, n_samples - done)
            parts.append(advance(m, st, k, sps, moving=True))
            done += k
            if progress is not None and particles:
                progress(done * sps * m.dt_s, n_samples * sps * m.dt_s, done * sps)
        results[label] = (Samples.concat(parts), mm, info, time.perf_counter() - t_loop, e0)

    s, mm, info, loop_s, e0_particles = results["damper"]
    sb, mb = results["bare"][0], results["bare"][1]
    k = mm.omega_rad_s.size
    kb = mb.omega_rad_s.size
    t = s.time_s
    g_at = np.interp(t, table[0], table[1])
    ub_at = np.interp(t, table[0], table[2])
    abase = g_at if base else 0.0

    def series(sam, mod, nk):
        q, qa, qd = sam.modal[:, :nk], sam.modal[:, nk:2 * nk], sam.modal[:, 2 * nk:3 * nk]
        disp = q @ mod.phi_out.T + (ub_at[:, None] if base else 0.0)
        acc = qa @ mod.phi_out.T + (abase[:, None] if base else 0.0)
        energy = 0.5 * np.sum(qd ** 2, axis=1) + 0.5 * np.sum((mod.omega_rad_s * q) ** 2, axis=1)
        return disp, acc, energy

    disp, acc, e_struct = series(s, mm, k)
    disp_b, acc_b, _ = series(sb, mb, kb)
    a_resp, a_bare = acc[:, 1], acc_b[:, 1]
    eta = _rms(a_resp) / _rms(a_bare) if _rms(a_bare) > 0 else float("nan")
    win = max(1, int(round(sp.window_s / sp.sample_s)))
    windowed = [(float(t[i:i + win].mean()), _rms(a_resp[i:i + win]) / _rms(a_bare[i:i + win]))
                for i in range(0, t.size - win + 1, win) if _rms(a_bare[i:i + win]) > 0]
    f_dom, amp_bare = dominant_amplitude(t, a_bare)
    _, amp_damp = dominant_amplitude(t, a_resp, f_dom)
    vrr = (amp_bare - amp_damp) / amp_bare if amp_bare > 0 else float("nan")
    frf = None
    if ld.type == "sine_sweep":
        frf = sweep_response(t, a_resp, a_bare, ld, sp.duration_s)
    added = None
    if ld.type == "free_decay":
        added = log_decrement_damping(t, disp[:, 0]) - log_decrement_damping(t, disp_b[:, 0])

    # coupled balance: inputs = load work + base work on the particles
    w_load, d_struct, w_part = s.structure_J[-1]
    work_in = s.ledger_J[-1, L_WORK_IN]
    e0_struct = 0.5 * np.sum((mm.omega_rad_s * _initial_q(case, mm)) ** 2)
    d_mech_p = mechanical(s.state_J[-1]) - mechanical(e0_particles)
    e_in = w_load + (work_in + w_part)
    lhs = (e_struct[-1] - e0_struct) + d_mech_p + d_struct + dissipated_total(s.ledger_J[-1])
    scale = max(abs(e_in), abs(e0_struct), 1e-300)
    residual = abs(e_in - lhs) / scale

    steps_exc = n_samples * sps
    first = Samples(np.zeros(1), np.zeros((1, s.ledger_J.shape[1])), e0_particles[None],
                    s.container_displacement_m[:1], s.container_velocity_m_s[:1], np.zeros((1, 3)))
    s_full = Samples.concat([first, Samples(*[getattr(s, f) for f in Samples.FIELDS])])
    summary = _summary(built, s_full, info, steps_exc, loop_s, time.perf_counter() - t_start,
                       cycles=(0, 1, n_samples))
    freqs = structure.natural_frequencies_hz(m_cont, 5)
    summary.update({
        "structure": structure.name,
        "reference": sp.reference,
        "structure_modes_hz": [float(f) for f in freqs],
        "structure_modes_bare_hz": [float(f) for f in structure.natural_frequencies_hz(0.0, 5)],
        "modes_retained": int(k), "modes_dropped": int(mm.dropped),
        "response_dof": resp, "attach_dof": int(structure.attach_dof),
        "rms_acceleration_m_s2": _rms(a_resp), "rms_acceleration_bare_m_s2": _rms(a_bare),
        "normalized_response": eta,
        "windowed_normalized_response": windowed,
        "dominant_frequency_hz": f_dom, "vibration_reduction_ratio": vrr,
        "added_damping_ratio": added,
        "frequency_response": frf,
        "load_work_J": float(w_load), "structure_damping_J": float(d_struct),
        "particle_dissipation_J": float(dissipated_total(s.ledger_J[-1])),
        "coupled_energy_balance_residual": float(residual),
    })
    summary.update(structure.info)
    series_out = {"time_s": t, "displacement_m": disp, "acceleration_m_s2": acc, "bare_displacement_m": disp_b,
                  "bare_acceleration_m_s2": acc_b, "structure_energy_J": e_struct,
                  "labels": ["attachment", "response"]}
    return Result(case.name, case.model_dump(mode="json"), model.radius_m.copy(), model.mass_kg.copy(),
                  built.container, axis, s_full, n_samples, 0, 1, summary, [], structure=series_out)


def sweep_response(t, a, a_bare, load, duration_s, n_windows: int = 40):
    """Acceleration amplitude per newton over a linear sine sweep, with and without the damper.

    The record is cut into windows; in each the sweep's mean frequency and the
    peak-to-peak amplitude over two give one point of the frequency response.

    Returns
    -------
    list of (frequency Hz, with damper m/s^2/N, bare m/s^2/N)
    """
    edges = np.linspace(0.0, duration_s, n_windows + 1)
    rate = (load.end_hz - load.start_hz) / duration_s
    out = []
    for t0, t1 in zip(edges[:-1], edges[1:]):
        sel = (t >= t0) & (t < t1)
        if sel.sum() < 4:
            continue
        f = load.start_hz + rate * 0.5 * (t0 + t1)
        out.append((float(f), float(np.ptp(a[sel]) / 2 / abs(load.amplitude)),
                    float(np.ptp(a_bare[sel]) / 2 / abs(load.amplitude))))
    return out


def _initial_q(case, mm):
    q = np.zeros((4, mm.omega_rad_s.size))
    _initial_modal(case, mm, q)
    return q[0]


def s_ref(result: Result) -> str:
    """The reference of a coupled result's normalized response."""
    return result.summary.get("reference", "bare")


def write_structure_plots(result: Result, directory) -> list:
    """``response.png`` (with and without damper, overlaid) and ``normalized_response.png``."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    d = result.structure
    out = []
    fig = Figure(figsize=(9, 6))
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.add_subplot(211), fig.add_subplot(212, sharex=None)
    t = d["time_s"]
    ref = "bare structure" if s_ref(result) == "bare" else "empty container"
    ax1.plot(t, d["bare_displacement_m"][:, 1] * 1e3, lw=0.8, label=ref)
    ax1.plot(t, d["displacement_m"][:, 1] * 1e3, lw=0.8, label="with damper")
    ax1.set_ylabel("displacement, mm")
    ax2.plot(t, d["bare_acceleration_m_s2"][:, 1], lw=0.6, label=ref)
    ax2.plot(t, d["acceleration_m_s2"][:, 1], lw=0.6, label="with damper")
    ax2.set_ylabel("acceleration, m/s²")
    ax2.set_xlabel("time, s")
    s = result.summary
    ax1.set_title(f"{result.case_name}: response at DOF {s['response_dof']}; normalized RMS response "
                  f"{s['normalized_response']:.3f}")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    p = Path(directory) / "response.png"
    fig.savefig(p, dpi=140)
    out.append(p)
    if s["windowed_normalized_response"]:
        fig = Figure(figsize=(7, 4))
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(111)
        w = np.asarray(s["windowed_normalized_response"])
        ax.plot(w[:, 0], w[:, 1], "o-")
        ax.axhline(1.0, color="k", lw=0.6)
        ax.set_xlabel("window centre, s")
        ax.set_ylabel(f"a_RMS with damper / a_RMS {'bare' if s_ref(result) == 'bare' else 'empty container'}")
        ax.set_title(f"{result.case_name}: windowed normalized response")
        ax.grid(alpha=0.3)
        fig.tight_layout()
        p = Path(directory) / "normalized_response.png"
        fig.savefig(p, dpi=140)
        out.append(p)
    return out
