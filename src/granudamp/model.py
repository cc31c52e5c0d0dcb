"""A fixed damper model and the mutable state of plain arrays it steps.

:class:`DamperModel` holds everything that does not change during a run
(radii, masses, the container's primitives, the pair parameter tables, the
motion, the time step); :class:`State` holds the arrays the compiled loop
mutates.  :func:`advance` is the thin Python shell around the compiled
:func:`granudamp.integrator.run_windows`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .contact import N_HIST
from .integrator import MOTION_NONE, run_windows
from .ledger import N_LEDGER, N_STATE
from .neighbours import build_pairs


@dataclass
class Motion:
    """Prescribed container motion, in kernel form.

    Attributes
    ----------
    kind : int
        ``MOTION_NONE``, ``MOTION_HARMONIC`` or ``MOTION_TABLE``.
    params : ndarray (6,)
        Harmonic: amplitude m, angular frequency rad/s, phase rad, unit direction (3,).
    table_t_s, table_x_m, table_v_m_s : ndarray
        Tabulated motion, shapes (m,), (m, 3), (m, 3).
    rotation_rad_s : float
        Steady rotation about the container's x axis, rad/s.
    period_s : float
        Length of one cycle for the per-cycle ledger, s.
    """

    kind: int = MOTION_NONE
    params: np.ndarray = field(default_factory=lambda: np.zeros(6))
    table_t_s: np.ndarray = field(default_factory=lambda: np.zeros(2))
    table_x_m: np.ndarray = field(default_factory=lambda: np.zeros((2, 3)))
    table_v_m_s: np.ndarray = field(default_factory=lambda: np.zeros((2, 3)))
    rotation_rad_s: float = 0.0
    period_s: float = 1.0
    coupling: "Coupling | None" = None


@dataclass
class Coupling:
    """A structure integrated in step with the spheres (``MOTION_COUPLED``).

    Attributes
    ----------
    modal : ndarray (4, k)
        Rows omega (rad/s), zeta, phi at the attachment DOF, load participation.
    state : ndarray (4, k)
        Rows q, q', q'' and the modal damping force (mutated).
    load : ndarray (4, m)
        Rows t (s), load value g(t) (N, or m/s^2 for base excitation), base
        displacement (m) and base velocity (m/s).
    axis : ndarray (3,)
        Direction of the structure's motion at the attachment (the damper's axis).
    acc : ndarray (5,)
        Load work, structural damping, particles' work on the structure (J),
        and the previous particle force and load value (mutated).
    """

    modal: np.ndarray
    state: np.ndarray
    load: np.ndarray
    axis: np.ndarray
    acc: np.ndarray = field(default_factory=lambda: np.zeros(5))


@dataclass
class DamperModel:
    """Everything fixed during a run.

    Attributes
    ----------
    radius_m, mass_kg, inertia_kg_m2 : ndarray (n,)
        Sphere radii, masses and moments of inertia ``(2/5) m R^2``.
    cavity : ndarray (n,) int64
        Cavity index of each sphere.
    prim_type, prim_data, cavity_start : ndarray
        The container's wall primitives (see :mod:`granudamp.containers`).
    normal_model : int
        ``contact.HERTZ`` or ``contact.LINEAR``.
    no_tension : bool
        Clip the normal force at zero.
    pp_par, pw_par : ndarray (N_PAR,)
        Particle-particle and particle-wall contact parameters.
    gravity_m_s2 : ndarray (3,)
    dt_s : float
        Time step, s.
    skin_m : float
        Verlet-list skin, m.
    motion : Motion
    """

    radius_m: np.ndarray
    mass_kg: np.ndarray
    inertia_kg_m2: np.ndarray
    cavity: np.ndarray
    prim_type: np.ndarray
    prim_data: np.ndarray
    cavity_start: np.ndarray
    normal_model: int
    no_tension: bool
    pp_par: np.ndarray
    pw_par: np.ndarray
    gravity_m_s2: np.ndarray
    dt_s: float
    skin_m: float
    motion: Motion

    @property
    def n(self) -> int:
        """Number of spheres."""
        return int(self.radius_m.size)

    @property
    def nprim_max(self) -> int:
        """Largest number of primitives of one cavity."""
        return int(np.diff(self.cavity_start).max())


@dataclass
class State:
    """The arrays the compiled loop mutates (world frame, SI).

    Attributes
    ----------
    x_m, v_m_s, w_rad_s : ndarray (n, 3)
        Positions, velocities, angular velocities.
    f_n, t_nm : ndarray (n, 3)
        Forces and torques of the last evaluation.
    nb_start, nb_j, nb_xi : ndarray
        Verlet list and its contact history (m, N_HIST) (see :mod:`granudamp.contact`).
    x_ref_m : ndarray (n, 3)
        Positions at the last list build.
    wall_xi : ndarray (n * nprim_max, N_HIST)
        History of sphere-wall contacts.
    ledger_J : ndarray (N_LEDGER,)
        Cumulative energy ledger.
    step : int
        Global step counter (time ``step * dt`` from the start of the excitation).
    """

    x_m: np.ndarray
    v_m_s: np.ndarray
    w_rad_s: np.ndarray
    f_n: np.ndarray
    t_nm: np.ndarray
    nb_start: np.ndarray
    nb_j: np.ndarray
    nb_xi: np.ndarray
    x_ref_m: np.ndarray
    wall_xi: np.ndarray
    ledger_J: np.ndarray
    step: int = 0

    @classmethod
    def initial(cls, model: DamperModel, x_m: np.ndarray, v_m_s: np.ndarray | None = None,
                w_rad_s: np.ndarray | None = None) -> "State":
        """A state at the given positions; forces start as gravity alone."""
        n = model.n
        x = np.ascontiguousarray(x_m, dtype=np.float64).reshape(n, 3).copy()
        v = np.zeros((n, 3)) if v_m_s is None else np.array(v_m_s, dtype=np.float64).reshape(n, 3)
        w = np.zeros((n, 3)) if w_rad_s is None else np.array(w_rad_s, dtype=np.float64).reshape(n, 3)
        f = model.mass_kg[:, None] * model.gravity_m_s2[None, :]
        nb_start, nb_j, nb_xi = build_pairs(x, model.radius_m, model.cavity, model.skin_m,
                                            np.empty(0, np.int64), np.empty(0, np.int64),
                                            np.empty((0, N_HIST)))
        return cls(x, v, w, f, np.zeros((n, 3)), nb_start, nb_j, nb_xi, x.copy(),
                   np.zeros((n * model.nprim_max, N_HIST)), np.zeros(N_LEDGER), 0)


@dataclass
class Samples:
    """Output of :func:`advance`, one row per window (the window's end).

    Attributes
    ----------
    time_s : (m,)
    ledger_J : (m, N_LEDGER) cumulative
    state_J : (m, N_STATE) kinetic translational, rotational, gravitational, elastic
    container_displacement_m, container_velocity_m_s : (m, 3)
    force_on_container_n : (m, 3) window mean
    """

    time_s: np.ndarray
    ledger_J: np.ndarray
    state_J: np.ndarray
    container_displacement_m: np.ndarray
    container_velocity_m_s: np.ndarray
    force_on_container_n: np.ndarray
    modal: np.ndarray | None = None
    structure_J: np.ndarray | None = None

    FIELDS = ("time_s", "ledger_J", "state_J", "container_displacement_m", "container_velocity_m_s",
              "force_on_container_n")

    @classmethod
    def empty(cls) -> "Samples":
        return cls(np.zeros(0), np.zeros((0, N_LEDGER)), np.zeros((0, N_STATE)),
                   np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)))

    @classmethod
    def concat(cls, parts: list["Samples"]) -> "Samples":
        if not parts:
            return cls.empty()
        out = cls(*[np.concatenate([getattr(p, k) for p in parts]) for k in cls.FIELDS])
        if all(p.modal is not None for p in parts):
            out.modal = np.concatenate([p.modal for p in parts])
            out.structure_J = np.concatenate([p.structure_J for p in parts])
        return out


class SimulationError(RuntimeError):
    """A run blew up: NaN, or a sphere through a wall."""

    def __init__(self, message: str, step: int, time_s: float, sphere: int, samples: Samples):
        super().__init__(message)
        self.step = step
        self.time_s = time_s
        self.sphere = sphere
        self.samples = samples


def advance(model: DamperModel, state: State, n_windows: int, steps_per_window: int,
            moving: bool = True) -> Samples:
    """Run ``n_windows`` output windows of ``steps_per_window`` steps.

    Parameters
    ----------
    moving : bool
        False holds the container still at its pose of t = 0 (settling).

    Raises
    ------
    SimulationError
        On NaN or a sphere outside its cavity; the samples up to the failure
        are attached.
    """
    m = model.motion
    out_ledger = np.zeros((n_windows, N_LEDGER))
    out_state = np.zeros((n_windows, N_STATE))
    out_disp = np.zeros((n_windows, 3))
    out_vel = np.zeros((n_windows, 3))
    out_force = np.zeros((n_windows, 3))
    kind = m.kind if moving else MOTION_NONE
    rot = m.rotation_rad_s if moving else 0.0
    cp = m.coupling
    if cp is not None and moving:
        smodal, sstate, sload, saxis, sacc = cp.modal, cp.state, cp.load, cp.axis, cp.acc
        out_modal = np.zeros((n_windows, 3 * smodal.shape[1] + 3))
    else:
        smodal, sstate, sload = np.zeros((4, 0)), np.zeros((4, 0)), np.zeros((4, 2))
        sload[0, 1] = 1.0
        saxis, sacc, out_modal = np.zeros(3), np.zeros(5), np.zeros((n_windows, 0))
    res = run_windows(state.x_m, state.v_m_s, state.w_rad_s, state.f_n, state.t_nm,
                      state.nb_start, state.nb_j, state.nb_xi, state.x_ref_m, state.wall_xi,
                      model.nprim_max, model.radius_m, model.mass_kg, model.inertia_kg_m2,
                      model.cavity, model.prim_type, model.prim_data, model.cavity_start,
                      model.normal_model, model.no_tension, model.pp_par, model.pw_par,
                      model.gravity_m_s2, kind, m.params, m.table_t_s, m.table_x_m, m.table_v_m_s,
                      rot, model.dt_s, state.step if moving else 0, n_windows, steps_per_window,
                      model.skin_m, state.ledger_J, out_ledger, out_state, out_disp, out_vel,
                      out_force, smodal, sstate, sload, saxis, sacc, out_modal)
    state.nb_start, state.nb_j, state.nb_xi, done, status, bad, _rebuilds, at_step = res
    t0 = state.step if moving else 0
    times = (t0 + steps_per_window * np.arange(1, done + 1)) * model.dt_s
    if moving:
        state.step += done * steps_per_window
    samples = Samples(times, out_ledger[:done], out_state[:done], out_disp[:done], out_vel[:done],
                      out_force[:done])
    if cp is not None and moving:
        k3 = 3 * smodal.shape[1]
        samples.modal = out_modal[:done, :k3]      # q, q'', q' of every retained mode
        samples.structure_J = out_modal[:done, k3:]  # load work, damping, particles' work
    if status != 0:
        t_fail = at_step * model.dt_s
        phase = "" if moving else " while settling"
        what = "a non-finite position or velocity" if status == 1 else "its centre outside the container"
        raise SimulationError(
            f"simulation blew up at step {at_step} (t = {t_fail:.6g} s{phase}): sphere {bad} has "
            f"{what}; try a smaller dt", int(at_step), t_fail, int(bad), samples)
    return samples
