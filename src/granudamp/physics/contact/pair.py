"""One contact: the slots composed, normal -> tangential (-> rolling, called by the loop).

One law serves sphere-sphere and sphere-wall contacts (as LIGGGHTS
``pair_style gran`` and ``fix wall/gran``): a wall contact is a contact with
a partner of infinite radius and mass (``R* = R``, ``m* = m``).

Every slot books the energy it dissipates, so the ledger splits dissipation
by mechanism: normal damping, tangential damping, sliding friction, rolling.
With velocity Verlet the kinetic energy of a sphere changes by
``1/2 (F_n + F_n+1) . v_n+1/2 dt`` per step plus ``dt^2/8m (|F_n+1|^2 - |F_n|^2)``,
which telescopes to the ends of a run, and every slot books that trapezoid
less the change of its stored energy, so the ledger closes whatever the laws
do, up to that boundary term and to booking the previous force along the
current normal and arm (about 1e-5 of the dissipation over whole cycles).
"""

from __future__ import annotations

from numba import njit

from .history import N_HIST
from .normal import normal_force, normal_release
from .params import PAR_MU
from .rolling import rolling_release
from .tangential import tangential_force, tangential_release


@njit(cache=True, inline="always")
def contact_force(law, no_tension, par, delta, nx, ny, nz, vx, vy, vz, ux, uy, uz,
                  rstar, cn, ct, hist, k, dt):
    """Normal and tangential force of one contact, with its energy booking.

    Parameters
    ----------
    law : int
        Kernel id of the normal law.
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
    rstar : float
        Effective radius, m.
    cn, ct : float
        The pair's dashpot constants (:func:`.normal.damping_constants` of its effective mass).
    hist : ndarray (m, N_HIST)
        Contact history; row k is read and updated.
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
    fn, fn_el, fn_old, kt, gt, e_n, d_normal = normal_force(law, no_tension, par, delta, vn, un,
                                                           rstar, cn, ct, hist, k, dt)
    tx, ty, tz, to0, to1, to2, d_tangential, d_friction, e_t = tangential_force(
        par[PAR_MU], fn, kt, gt, nx, ny, nz, vtx, vty, vtz, utx, uty, utz, hist, k, dt)
    return (fn * nx + tx, fn * ny + ty, fn * nz + tz, tx, ty, tz, fn_el,
            d_normal, d_tangential, d_friction, e_n + e_t,
            fn_old * nx + to0, fn_old * ny + to1, fn_old * nz + to2)


@njit(cache=True)
def release(hist, k, nx, ny, nz, vx, vy, vz, wx, wy, wz, dt):
    """Close the books of a contact that opened during this step, and clear its row.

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
    vn = vx * nx + vy * ny + vz * nz
    d_normal, fn = normal_release(hist, k, vn, dt)
    tx = vx - vn * nx
    ty = vy - vn * ny
    tz = vz - vn * nz
    d_tangential, d_friction, t0, t1, t2 = tangential_release(hist, k, tx, ty, tz, dt)
    d_rolling = rolling_release(hist, k, wx, wy, wz, dt)
    for c in range(N_HIST):
        hist[k, c] = 0.0
    return (d_normal, d_tangential, d_friction, d_rolling,
            fn * nx + t0, fn * ny + t1, fn * nz + t2)
