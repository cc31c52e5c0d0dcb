"""Contact laws, as slots: normal, tangential, rolling.

One law serves sphere-sphere and sphere-wall contacts (as in LIGGGHTS
``pair_style gran`` and ``fix wall/gran``): a wall contact is a sphere-sphere
contact whose partner has infinite radius and mass.  The slots are chosen by
integer ids, so that a single cached compiled kernel branches on them:

normal
    ``HERTZ``  Hertz-Mindlin, seed 001 eqs. 1-9, seed 003 eqs. 1-8:
    ``F_n = (4/3) E* sqrt(R*) delta^(3/2) - 2 sqrt(5/6) beta sqrt(S_n m*) v_n``,
    ``S_n = 2 E* sqrt(R* delta)``, ``beta = ln e / sqrt(ln^2 e + pi^2)``.
    ``LINEAR`` Cundall-Strack spring-dashpot (thesis section 1.4.3.1):
    ``F_n = k_n delta - 2 zeta sqrt(k_n m*) v_n``, zeta from e exactly.
tangential
    history spring with dashpot, Coulomb cap ``mu F_n`` (spring and dashpot
    scaled down together while sliding).  The spring force is carried incrementally,
    ``F_s += -k_t v_t dt``, and scaled down with k_t while the contact
    unloads, so the varying Mindlin stiffness never creates energy.  Hertz-Mindlin
    ``k_t = S_t = 8 G* sqrt(R* delta)`` and dashpot
    ``-2 sqrt(5/6) beta sqrt(S_t m*) v_t`` (seed 001 eqs. 6-8); linear
    ``k_t = ratio k_n`` with the same damping ratio as the normal dashpot.
rolling
    constant directional torque (seed 001 eq. 10, seed 002 eq. 12) in the
    LIGGGHTS ``cdt`` form ``M = -mu_r F_n,el R* w_t / |w_t|`` with w_t the
    relative angular velocity without its twist part.  To avoid chatter when
    w_t passes through zero the torque is capped at ``I* |w_t| / dt``, the
    torque that stops the relative rolling in one step (I* the effective
    moment of inertia of the pair).

Every slot books the energy it dissipates, so the ledger splits dissipation
by mechanism: normal damping, tangential damping, sliding friction, rolling.

The normal force may go tensile at the end of a damped contact (the textbook
damping, as EDEM's and LIGGGHTS's defaults); with ``no_tension`` it is
clipped at zero.

Pair parameters are packed in a float64 vector (``PAR_*`` indices below), one
row for particle-particle and one for particle-wall contacts.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .materials import damping_beta, linear_damping_ratio

HERTZ = 0
LINEAR = 1
NORMAL_MODELS = {"hertz_mindlin": HERTZ, "linear": LINEAR}

PAR_ESTAR = 0      # effective Young's modulus E*, Pa
PAR_GSTAR = 1      # effective shear modulus G*, Pa
PAR_BETA = 2       # EDEM damping factor beta (<= 0)
PAR_MU = 3         # sliding friction coefficient
PAR_MU_ROLL = 4    # rolling friction coefficient
PAR_KN = 5         # linear normal stiffness, N/m
PAR_KT = 6         # linear tangential stiffness, N/m
PAR_ZETA = 7       # linear damping ratio
PAR_DAMP_SCALE = 8  # multiplier of both dashpots (1 = textbook)
N_PAR = 9

SQRT_5_6 = math.sqrt(5.0 / 6.0)


def pair_parameters(e_star: float, g_star: float, restitution: float, friction: float,
                    rolling_friction: float, kn_linear: float = 0.0, kt_ratio: float = 2.0 / 7.0,
                    damping_scale: float = 1.0) -> np.ndarray:
    """Pack one contact type's parameters into a vector of length ``N_PAR``."""
    p = np.zeros(N_PAR)
    p[PAR_ESTAR] = e_star
    p[PAR_GSTAR] = g_star
    p[PAR_BETA] = damping_beta(restitution)
    p[PAR_MU] = friction
    p[PAR_MU_ROLL] = rolling_friction
    p[PAR_KN] = kn_linear
    p[PAR_KT] = kt_ratio * kn_linear
    p[PAR_ZETA] = linear_damping_ratio(restitution)
    p[PAR_DAMP_SCALE] = damping_scale
    return p


# per-contact history row: tangential spring, and the previous step's forces
# and stored energies (for the trapezoidal energy booking)
H_FS = 0        # 0..2 tangential spring force on i, N
H_FN = 3        # normal force (along n) of the previous step, N
H_FT = 4        # 4..6 tangential force on i of the previous step, N
H_M = 7         # 7..9 rolling torque on i of the previous step, N m
H_EN = 10       # normal elastic energy after the previous step, J
H_ET = 11       # tangential spring energy after the previous step, J
H_FD = 12       # 12..14 tangential dashpot force on i of the previous step, N
H_KT = 15       # tangential stiffness of the previous step, N/m
N_HIST = 16


@njit(cache=True)
def normal_tangential(model, no_tension, par, delta, nx, ny, nz, vx, vy, vz, ux, uy, uz,
                      rstar, mstar, hist, k, dt):
    """Normal and tangential force of one contact, with its energy booking.

    The forces use the relative velocity predicted to the end of the step
    (``u``); the energy is booked with the trapezoidal power
    ``-1/2 (F_old + F_new) . v_half dt`` minus the change of the energy
    stored in the contact.  With velocity Verlet the kinetic energy of a
    sphere changes by exactly ``1/2 (F_n + F_n+1) . v_n+1/2 dt`` per step
    (up to a telescoping boundary term), so this booking makes the ledger
    close to round-off, whatever the force law does.

    Parameters
    ----------
    model : int
        ``HERTZ`` or ``LINEAR``.
    no_tension : bool
        Clip the normal force at zero.
    par : ndarray (N_PAR,)
        Pair parameters.
    delta : float
        Overlap, m (> 0).
    nx, ny, nz : float
        Unit normal pointing from the partner (or wall) to sphere i.
    vx, vy, vz : float
        Velocity of i's contact point relative to the partner's over the step
        (half-step velocities), m/s: increments the spring and books power.
    ux, uy, uz : float
        The same predicted to the end of the step, m/s: drives the dashpots.
    rstar, mstar : float
        Effective radius (m) and mass (kg).
    hist : ndarray (m, N_HIST)
        Contact history (``H_*`` columns); row k is read and updated.
    dt : float
        Time step, s.

    Returns
    -------
    fx, fy, fz : force on i, N (normal + tangential)
    tx, ty, tz : its tangential part, N (for the torques)
    fn_el : elastic normal force, N (for rolling resistance)
    d_normal, d_tangential, d_friction : energy dissipated in this step, J
    e_elastic : elastic energy stored in the contact after the step, J
    fox, foy, foz : the contact's force on i of the previous step, N
    """
    vn = vx * nx + vy * ny + vz * nz
    vtx = vx - vn * nx
    vty = vy - vn * ny
    vtz = vz - vn * nz
    un = ux * nx + uy * ny + uz * nz
    utx = ux - un * nx
    uty = uy - un * ny
    utz = uz - un * nz
    ds = par[PAR_DAMP_SCALE]
    if model == HERTZ:
        sq = math.sqrt(rstar * delta)
        kn = (4.0 / 3.0) * par[PAR_ESTAR] * sq
        kt = 8.0 * par[PAR_GSTAR] * sq
        gn = -2.0 * SQRT_5_6 * par[PAR_BETA] * math.sqrt(2.0 * par[PAR_ESTAR] * sq * mstar) * ds
        gt = -2.0 * SQRT_5_6 * par[PAR_BETA] * math.sqrt(kt * mstar) * ds
        e_n = 0.4 * kn * delta * delta
    else:
        kn = par[PAR_KN]
        kt = par[PAR_KT]
        gn = 2.0 * par[PAR_ZETA] * math.sqrt(kn * mstar) * ds
        gt = 2.0 * par[PAR_ZETA] * math.sqrt(kt * mstar) * ds
        e_n = 0.5 * kn * delta * delta
    fn_el = kn * delta
    fn = fn_el - gn * un
    if no_tension and fn < 0.0:
        fn = 0.0

    # tangential spring force (incremental, Mindlin-Deresiewicz style): rotate
    # it onto the current tangent plane keeping its length; while the contact
    # unloads (k_t falls) scale it with k_t, so that a change of stiffness
    # never creates energy (the history rescaling of Agnolin & Roux 2007, as
    # LAMMPS ``mindlin_rescale``); then add the increment -k_t v_t dt
    x0 = hist[k, 0]
    x1 = hist[k, 1]
    x2 = hist[k, 2]
    old2 = x0 * x0 + x1 * x1 + x2 * x2
    if old2 > 0.0:
        xn = x0 * nx + x1 * ny + x2 * nz
        x0 -= xn * nx
        x1 -= xn * ny
        x2 -= xn * nz
        new2 = x0 * x0 + x1 * x1 + x2 * x2
        s = math.sqrt(old2 / new2) if new2 > 0.0 else 0.0
        kt_old = hist[k, H_KT]
        if kt < kt_old:
            s *= kt / kt_old
        x0 *= s
        x1 *= s
        x2 *= s
    x0 -= kt * vtx * dt
    x1 -= kt * vty * dt
    x2 -= kt * vtz * dt
    tx = x0 - gt * utx
    ty = x1 - gt * uty
    tz = x2 - gt * utz
    cap = par[PAR_MU] * fn if fn > 0.0 else 0.0
    t2 = tx * tx + ty * ty + tz * tz
    sliding = t2 > cap * cap
    if sliding:
        # gross sliding: the Coulomb force along the trial force; spring and
        # dashpot are scaled down together, so the spring never takes over
        # force from the dashpot (no stored energy appears at the transition)
        s = cap / math.sqrt(t2)
        tx *= s
        ty *= s
        tz *= s
        x0 *= s
        x1 *= s
        x2 *= s
    e_t = 0.5 * (x0 * x0 + x1 * x1 + x2 * x2) / kt if kt > 0.0 else 0.0

    # trapezoidal booking against the previous step
    fn_old = hist[k, H_FN]
    to0 = hist[k, H_FT]
    to1 = hist[k, H_FT + 1]
    to2 = hist[k, H_FT + 2]
    d_normal = -0.5 * (fn_old + fn) * vn * dt - (e_n - hist[k, H_EN])
    d_t = (-0.5 * ((to0 + tx) * vtx + (to1 + ty) * vty + (to2 + tz) * vtz) * dt
           - (e_t - hist[k, H_ET]))
    # the dashpot's share while sticking, by the same trapezoid; everything a
    # sliding step dissipates is sliding friction, and the spring's stiffness
    # changes (micro-slip) count as friction too
    if sliding:
        dx0 = 0.0
        dx1 = 0.0
        dx2 = 0.0
        d_tangential = 0.0
    else:
        dx0 = tx - x0
        dx1 = ty - x1
        dx2 = tz - x2
        d_tangential = -0.5 * ((hist[k, H_FD] + dx0) * vtx + (hist[k, H_FD + 1] + dx1) * vty
                               + (hist[k, H_FD + 2] + dx2) * vtz) * dt
    d_friction = d_t - d_tangential
    hist[k, H_FD] = dx0
    hist[k, H_FD + 1] = dx1
    hist[k, H_FD + 2] = dx2
    hist[k, 0] = x0
    hist[k, 1] = x1
    hist[k, 2] = x2
    hist[k, H_FN] = fn
    hist[k, H_FT] = tx
    hist[k, H_FT + 1] = ty
    hist[k, H_FT + 2] = tz
    hist[k, H_EN] = e_n
    hist[k, H_ET] = e_t
    hist[k, H_KT] = kt
    return (fn * nx + tx, fn * ny + ty, fn * nz + tz, tx, ty, tz, fn_el,
            d_normal, d_tangential, d_friction, e_n + e_t,
            fn_old * nx + to0, fn_old * ny + to1, fn_old * nz + to2)


@njit(cache=True)
def release(hist, k, nx, ny, nz, vx, vy, vz, wx, wy, wz, dt):
    """Close the books of a contact that opened during this step.

    Books the last half of the trapezoidal power of its previous forces and
    the energy it still stored, and clears the history row.

    Parameters
    ----------
    hist : ndarray (m, N_HIST)
    k : int
        Row of the contact.
    nx, ny, nz : float
        Current normal (from the partner or wall to sphere i).
    vx, vy, vz : float
        Half-step relative velocity of the contact point, m/s.
    wx, wy, wz : float
        Half-step relative angular velocity, rad/s.

    Returns
    -------
    d_normal, d_tangential, d_friction, d_rolling : energy dissipated, J
    fox, foy, foz : the contact's previous force on i, N (for the wall work)
    """
    fn = hist[k, H_FN]
    t0 = hist[k, H_FT]
    t1 = hist[k, H_FT + 1]
    t2 = hist[k, H_FT + 2]
    vn = vx * nx + vy * ny + vz * nz
    d_normal = -0.5 * fn * vn * dt + hist[k, H_EN]
    tx = vx - vn * nx
    ty = vy - vn * ny
    tz = vz - vn * nz
    d_t = -0.5 * (t0 * tx + t1 * ty + t2 * tz) * dt + hist[k, H_ET]
    d_tangential = -0.5 * (hist[k, H_FD] * tx + hist[k, H_FD + 1] * ty + hist[k, H_FD + 2] * tz) * dt
    d_rolling = -0.5 * (hist[k, H_M] * wx + hist[k, H_M + 1] * wy + hist[k, H_M + 2] * wz) * dt
    for c in range(N_HIST):
        hist[k, c] = 0.0
    return (d_normal, d_tangential, d_t - d_tangential, d_rolling,
            fn * nx + t0, fn * ny + t1, fn * nz + t2)


@njit(cache=True)
def rolling_torque(mu_roll, fn_el, rstar, wx, wy, wz, vx, vy, vz, nx, ny, nz, inertia_eff,
                   hist, k, dt):
    """Rolling-resistance torque on sphere i and the energy it dissipates.

    Parameters
    ----------
    mu_roll : float
        Rolling friction coefficient.
    fn_el : float
        Elastic normal force, N.
    rstar : float
        Effective radius, m.
    wx, wy, wz : float
        Angular velocity of i relative to its partner, predicted to the end
        of the step, rad/s (sets the torque's direction and cap).
    vx, vy, vz : float
        The same at the half step, rad/s (books the power).
    nx, ny, nz : float
        Contact normal.
    inertia_eff : float
        Effective moment of inertia of the pair, kg m^2.
    hist : ndarray (m, N_HIST)
        Contact history; the torque is stored in columns ``H_M``.
    dt : float
        Time step, s.

    Returns
    -------
    mx, my, mz : torque on i, N m (the partner gets the opposite)
    d_rolling : energy dissipated in this step, J
    """
    mx = 0.0
    my = 0.0
    mz = 0.0
    if mu_roll > 0.0 and fn_el > 0.0:
        wn = wx * nx + wy * ny + wz * nz
        ax = wx - wn * nx
        ay = wy - wn * ny
        az = wz - wn * nz
        w = math.sqrt(ax * ax + ay * ay + az * az)
        if w > 0.0:
            m = mu_roll * fn_el * rstar
            cap = inertia_eff * w / dt
            if m > cap:
                m = cap
            s = -m / w
            mx = s * ax
            my = s * ay
            mz = s * az
    d = -0.5 * ((hist[k, H_M] + mx) * vx + (hist[k, H_M + 1] + my) * vy
                + (hist[k, H_M + 2] + mz) * vz) * dt
    hist[k, H_M] = mx
    hist[k, H_M + 1] = my
    hist[k, H_M + 2] = mz
    return mx, my, mz, d
