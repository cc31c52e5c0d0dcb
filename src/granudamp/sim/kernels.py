"""The compiled time loop: velocity Verlet for spheres in a moving container.

Positions and velocities are in the inertial (world) frame.  The container
pose at time t is a translation ``X(t)`` and a rotation by ``Omega t`` about
its own x axis through ``X(t)``; walls are evaluated in the container frame,
``p = R(t)^T (x - X(t))``, so wall contacts are exact for the analytic
primitives of :mod:`granudamp.geometry.primitives`.  The wall's velocity at a contact
point q is ``V + Omega e_x x (q - X)`` with V the secant velocity
``(X(t_{n+1}) - X(t_n)) / dt`` of the step, which makes the relative
displacement of a contact over a step exact.

One step (velocity Verlet, as LIGGGHTS ``nve/sphere``):

1. **drift**: half kick ``v += dt/2 F/m``, ``w += dt/2 T/I``, drift
   ``x += dt v``, and the velocities predicted to the end of the step with
   the old forces (for the dashpots); the forces restart from gravity.  Then,
   serially, the Verlet list is rebuilt if a sphere has moved more than
   skin/2;
2. **contacts**: each sphere's wall contacts, and the contacts of its own
   half of the Verlet list (pairs i < j), evaluated with the half-step
   velocities and summed from zero; every contact books its dissipation and
   the container's work into the sphere's own row of a per-sphere ledger;
3. **kick**: the second half kick, with the sphere's force: gravity, then
   the forces of the pairs in which it is the second sphere (in increasing
   first sphere), then the sum of its own contacts.

Serially the three are fused in one sweep: sphere i's own contacts add their
reaction to the later spheres j > i at once, so i has all its forces at the
end of its own iteration, where it is kicked and drifted to the next step.
On threads (Numba ``prange`` over blocks of spheres) the contacts sweep
writes the reaction on j to a per-pair table and the sum of the sphere's own
contacts to a per-sphere row; a second sweep gathers them in the same order
and kicks and drifts.  Every sweep writes only its sphere's own rows, so no
atomics are needed and every sum is taken in the same order: the results are
bitwise the same serially and on any number of threads.  The per-sphere
ledger rows are summed into the ledger at the end of each output window.  A
compact per-contact flag says which contacts touched at the last step, so an
open contact's history row is never read.

:func:`run_windows` runs a number of output windows in one compiled call and
writes one sample per window: the cumulative ledger, the state energies, the
container displacement and velocity and the window-mean force the particles
exert on the container.  Kernels take arrays and scalars only.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..geometry.mesh import SEAM_TOL, contacts_among, mesh_assign, mesh_candidates, mesh_contacts
from ..geometry.primitives import wall_contact
from ..physics.contact.normal import H_EN, damping_constants
from ..physics.contact.pair import contact_force, release
from ..physics.contact.params import PAR_MU_ROLL
from ..physics.contact.rolling import H_M, rolling_torque
from ..physics.ledger import (
    L_FRICTION_PP,
    L_FRICTION_PW,
    L_NORMAL_PP,
    L_NORMAL_PW,
    L_ROLLING_PP,
    L_ROLLING_PW,
    L_TANGENTIAL_PP,
    L_TANGENTIAL_PW,
    L_WORK_IN,
    S_ELASTIC,
    S_GRAV,
    S_KIN_ROT,
    S_KIN_TRANS,
)
from .motion import (
    MOTION_COUPLED,
    SM_PHI_ATTACH,
    SS_Q,
    SS_QA,
    SS_QD,
    container_translation,
    coupled_position,
    load_at,
    structure_kick,
)
from .neighbours import bucket_sort, build_pairs

STATUS_OK = 0
STATUS_NAN = 1
STATUS_ESCAPED = 2
STATUS_FAST = 3      # a sphere moved more than its radius in one step

# a sphere's candidate triangles reach this fraction of the skin beyond its radius (at most 1: the cells' reach)
MESH_LIST_SKIN = 0.5


# columns of the per-pair force table (threaded sweeps): the force and the torque on the second sphere j
PF_FJ, PF_TJ = 0, 3
N_PF = 6
# columns of the per-pair constants: R*, the dashpot constants, the effective moment of inertia
PC_RSTAR, PC_CN, PC_CT, PC_IEFF = 0, 1, 2, 3   # PC_IEFF holds I* / dt
N_PC = 4


@njit(cache=True)
def pair_tables(nb_start, nb_j, nb_xi, radius, mass, inertia, law, pp_par, dt):
    """Per-pair tables of a Verlet list, rebuilt with it.

    Returns
    -------
    on : ndarray (m,) uint8
        1 where the contact touched at the last step (its history is not zero).
    pc : ndarray (m, N_PC)
        R* (m), the dashpot constants (:func:`damping_constants` of m*), I* / dt (kg m^2/s).
    rev_start, rev_k : ndarray (n + 1,), (m,) int64
        For each sphere j, the pairs k in which it is the second sphere, in increasing k.
    """
    n = radius.shape[0]
    m = nb_j.shape[0]
    on = np.zeros(m, np.uint8)
    pc = np.empty((m, N_PC))
    for i in range(n):
        for k in range(nb_start[i], nb_start[i + 1]):
            j = nb_j[k]
            on[k] = 1 if nb_xi[k, H_EN] != 0.0 else 0
            pc[k, PC_RSTAR] = radius[i] * radius[j] / (radius[i] + radius[j])
            cn, ct = damping_constants(law, pp_par, mass[i] * mass[j] / (mass[i] + mass[j]))
            pc[k, PC_CN] = cn
            pc[k, PC_CT] = ct
            pc[k, PC_IEFF] = inertia[i] * inertia[j] / (inertia[i] + inertia[j]) / dt
    rev_start, rev_k = bucket_sort(nb_j, n)
    return on, pc, rev_start, rev_k


@njit(cache=True)
def wall_tables(wall_xi, mass, inertia, law, pw_par, dt):
    """Per-sphere wall constants (dashpot constants with m* = m, and I / dt) and the wall contact flags."""
    n = mass.shape[0]
    wc = np.empty((n, 3))
    for i in range(n):
        cn, ct = damping_constants(law, pw_par, mass[i])
        wc[i, 0] = cn
        wc[i, 1] = ct
        wc[i, 2] = inertia[i] / dt
    won = np.zeros(wall_xi.shape[0], np.uint8)
    for s in range(wall_xi.shape[0]):
        won[s] = 1 if wall_xi[s, H_EN] != 0.0 else 0
    return wc, won


# what one sweep over a block of spheres does (bit flags)
SW_FUSED = 1      # contacts, forces added to both spheres at once (serial)
SW_TABLES = 2     # contacts, forces to the per-contact tables (threaded)
SW_GATHER = 4     # add the forces from the tables
SW_KICK = 8       # the second half kick
SW_DRIFT = 16     # the next step's half kick and drift


@njit(cache=True)
def sweep(i0, i1, mode, x, v, w, f, tq, vp, wp, x_ref, disp2, mass, inertia, gravity, dt,
          wall_xi, won, wc, own, nprim_max, radius, cavity, prim_type, prim_data, cav_start, mesh,
          law, no_tension, pw_par, pp_par, nb_start, nb_j, nb_xi, on, pc, pf, rev_start, rev_k,
          X0, X1, X2, V0, V1, V2, U0, U1, U2, ct, st, rot_omega, led, fc, eel):
    """One sweep over spheres ``i0 <= i < i1``: any of contacts, gather, kick, drift (``mode``).

    Contacts (``SW_FUSED`` or ``SW_TABLES``): sphere i against the walls of
    its cavity (in the container frame), then the pairs of its own half of
    the Verlet list (i < j), summed from zero.  Each contact books its
    dissipation and the walls' work into ``led[i]``, the force on the
    container into ``fc[i]`` and its stored elastic energy into ``eel[i]``
    (J).  ``SW_FUSED`` adds the reaction of each pair to sphere j at once and
    the sum to sphere i at the end; since pairs have i < j, sphere i then has
    all its forces and ``SW_KICK`` kicks it there.  ``SW_TABLES`` writes the
    reactions to ``pf`` (per pair, ``on`` saying which touch) and the sum to
    ``own[i]`` instead, and ``SW_GATHER`` adds them in the fused order: the
    pairs in which i is the second sphere, in index order, then its own sum.
    So the serial (fused) and threaded (tables, then gather) sweeps give
    bitwise the same forces.

    ``SW_DRIFT`` starts the next step: half kick, drift, the velocities
    predicted to the end of the step with the old forces (for the dashpots),
    the force reset to gravity and the squared displacement since the last
    list build (``disp2[i]``).  The loop body is written out, not called per
    sphere: a Numba call passing many arrays would cost more than the work.
    """
    half = 0.5 * dt
    mur_w = pw_par[PAR_MU_ROLL]
    mur_p = pp_par[PAR_MU_ROLL]
    (mesh_cav, m_tri_f, m_tri_i, m_vert_x, m_vinc_start, m_vinc, m_grid_f, m_grid_d, m_cell_start, m_cell_tri,
     m_found, m_slot, m_feat, m_nrm, m_cand, m_ncand, m_xl, m_skin, m_feat_region, m_pw, m_wc) = mesh
    mesh_slots = m_feat.shape[1] if mesh_cav >= 0 else 0
    m_tol = SEAM_TOL * m_grid_f[3]
    m_reach = MESH_LIST_SKIN * m_skin       # a candidate list holds the triangles within r + m_reach ...
    m_trigger = m_reach * m_reach           # ... and is rebuilt once the centre has moved m_reach
    fused = (mode & SW_FUSED) != 0
    contacts = (mode & (SW_FUSED | SW_TABLES)) != 0
    for i in range(i0, i1):
        if contacts:
            # the sphere's own contacts (walls, then pairs i < j) are summed here, from zero
            lf0 = 0.0
            lf1 = 0.0
            lf2 = 0.0
            lt0 = 0.0
            lt1 = 0.0
            lt2 = 0.0
            e_w = 0.0
            ci = cavity[i]
            px = x[i, 0] - X0
            py = x[i, 1] - X1
            pz = x[i, 2] - X2
            lx = px
            ly = ct * py + st * pz
            lz = -st * py + ct * pz
            ri = radius[i]
            k0 = cav_start[ci]
            npk = cav_start[ci + 1] - k0
            nslot = nprim_max + mesh_slots
            nmk = 0
            if ci == mesh_cav:
                # the sphere's candidate triangles, rebuilt once it has moved skin/2 in the container frame
                e0 = lx - m_xl[i, 0]
                e1 = ly - m_xl[i, 1]
                e2 = lz - m_xl[i, 2]
                if m_ncand[i] < 0 or not e0 * e0 + e1 * e1 + e2 * e2 <= m_trigger:
                    m_ncand[i] = mesh_candidates(lx, ly, lz, ri + m_reach * (1.0 + 1e-6), m_tri_i, m_vert_x,
                                                 m_grid_f, m_grid_d, m_cell_start, m_cell_tri, m_cand[i])
                    m_xl[i, 0] = lx
                    m_xl[i, 1] = ly
                    m_xl[i, 2] = lz
                nf = contacts_among(lx, ly, lz, ri, m_tri_f, m_tri_i, m_vert_x, m_vinc_start, m_vinc, m_tol,
                                    m_cand[i], 0, m_ncand[i], m_found[i])
                held = nf > 0
                for ms in range(mesh_slots):
                    if won[i * nslot + nprim_max + ms] == 1:
                        held = True
                if held:
                    mesh_assign(i, nf, m_found, m_feat, m_nrm, won, i * nslot + nprim_max, m_slot)
                    nmk = mesh_slots
                else:
                    for ms in range(mesh_slots):   # no contact now or at the last step: the slots stay free
                        m_feat[i, ms] = -1
            for kw in range(npk + nmk):
                wpar = pw_par           # the wall's law: the container's, or a mesh region's
                wcn = wc[i, 0]
                wct = wc[i, 1]
                wmur = mur_w
                if kw < npk:
                    kk = k0 + kw
                    slot = i * nslot + kw
                    delta, nlx, nly, nlz = wall_contact(prim_type[kk], prim_data, kk, lx, ly, lz, ri)
                else:
                    ms = kw - npk
                    slot = i * nslot + nprim_max + ms
                    delta = m_slot[i, ms, 0]
                    nlx = m_slot[i, ms, 1]
                    nly = m_slot[i, ms, 2]
                    nlz = m_slot[i, ms, 3]
                    reg = m_feat_region[m_feat[i, ms]] if m_feat[i, ms] >= 0 else 0
                    if reg > 0:
                        wpar = m_pw[reg]
                        wcn = m_wc[i, reg, 0]
                        wct = m_wc[i, reg, 1]
                        wmur = wpar[PAR_MU_ROLL]
                if delta <= 0.0 and won[slot] == 0:
                    continue
                nx = nlx
                ny = ct * nly - st * nlz
                nz = st * nly + ct * nlz
                a = ri - delta if delta > 0.0 else ri
                qy = x[i, 1] - a * ny
                qz = x[i, 2] - a * nz
                rvy = -rot_omega * (qz - X2)  # wall velocity from the rotation
                rvz = rot_omega * (qy - X1)
                # velocity of the sphere's contact point, v - a (w x n), relative to the wall
                cvx = v[i, 0] - a * (w[i, 1] * nz - w[i, 2] * ny) - V0
                cvy = v[i, 1] - a * (w[i, 2] * nx - w[i, 0] * nz) - V1 - rvy
                cvz = v[i, 2] - a * (w[i, 0] * ny - w[i, 1] * nx) - V2 - rvz
                if delta <= 0.0:
                    dn, dtg, dfr, drl, fox, foy, foz = release(wall_xi, slot, nx, ny, nz, cvx, cvy, cvz,
                                                               w[i, 0] - rot_omega, w[i, 1], w[i, 2], dt)
                    won[slot] = 0
                    led[i, L_NORMAL_PW] += dn
                    led[i, L_TANGENTIAL_PW] += dtg
                    led[i, L_FRICTION_PW] += dfr
                    led[i, L_ROLLING_PW] += drl
                    led[i, L_WORK_IN] += 0.5 * (fox * V0 + foy * (V1 + rvy) + foz * (V2 + rvz)) * dt
                    continue
                cux = vp[i, 0] - a * (wp[i, 1] * nz - wp[i, 2] * ny) - U0
                cuy = vp[i, 1] - a * (wp[i, 2] * nx - wp[i, 0] * nz) - U1 - rvy
                cuz = vp[i, 2] - a * (wp[i, 0] * ny - wp[i, 1] * nx) - U2 - rvz
                mo0 = wall_xi[slot, H_M]  # previous rolling torque about the container axis (x)
                fx, fy, fz, tx, ty, tz, fn_el, dn, dtg, dfr, ee, fox, foy, foz = contact_force(
                    law, no_tension, wpar, delta, nx, ny, nz, cvx, cvy, cvz, cux, cuy, cuz,
                    ri, wcn, wct, wall_xi, slot, dt)
                mx, my, mz, drl = rolling_torque(wmur, fn_el, ri, wp[i, 0] - rot_omega, wp[i, 1],
                                                 wp[i, 2], w[i, 0] - rot_omega, w[i, 1], w[i, 2],
                                                 nx, ny, nz, wc[i, 2], wall_xi, slot, dt)
                won[slot] = 1
                wtx = -a * (ny * tz - nz * ty) + mx
                wty = -a * (nz * tx - nx * tz) + my
                wtz = -a * (nx * ty - ny * tx) + mz
                lf0 += fx
                lf1 += fy
                lf2 += fz
                lt0 += wtx
                lt1 += wty
                lt2 += wtz
                led[i, L_NORMAL_PW] += dn
                led[i, L_TANGENTIAL_PW] += dtg
                led[i, L_FRICTION_PW] += dfr
                led[i, L_ROLLING_PW] += drl
                # work of the wall on the sphere: trapezoid of force times wall velocity
                led[i, L_WORK_IN] += 0.5 * ((fox + fx) * V0 + (foy + fy) * (V1 + rvy)
                                            + (foz + fz) * (V2 + rvz) + (mo0 + mx) * rot_omega) * dt
                fc[i, 0] -= fx
                fc[i, 1] -= fy
                fc[i, 2] -= fz
                e_w += ee
            e_p = 0.0
            for k in range(nb_start[i], nb_start[i + 1]):
                j = nb_j[k]
                dx = x[i, 0] - x[j, 0]
                dy = x[i, 1] - x[j, 1]
                dz = x[i, 2] - x[j, 2]
                rs = ri + radius[j]
                d2 = dx * dx + dy * dy + dz * dz
                if d2 >= rs * rs and on[k] == 0:
                    continue
                dist = math.sqrt(d2)
                delta = rs - dist
                inv = 1.0 / dist
                nx = dx * inv
                ny = dy * inv
                nz = dz * inv
                if delta < 0.0:
                    delta = 0.0
                ai = ri - 0.5 * delta
                aj = radius[j] - 0.5 * delta
                sx = ai * w[i, 0] + aj * w[j, 0]
                sy = ai * w[i, 1] + aj * w[j, 1]
                sz = ai * w[i, 2] + aj * w[j, 2]
                rvx = v[i, 0] - v[j, 0] - (sy * nz - sz * ny)
                rvy = v[i, 1] - v[j, 1] - (sz * nx - sx * nz)
                rvz = v[i, 2] - v[j, 2] - (sx * ny - sy * nx)
                if delta <= 0.0:
                    dn, dtg, dfr, drl, _a, _b, _c = release(nb_xi, k, nx, ny, nz, rvx, rvy, rvz,
                                                            w[i, 0] - w[j, 0], w[i, 1] - w[j, 1],
                                                            w[i, 2] - w[j, 2], dt)
                    on[k] = 0
                    led[i, L_NORMAL_PP] += dn
                    led[i, L_TANGENTIAL_PP] += dtg
                    led[i, L_FRICTION_PP] += dfr
                    led[i, L_ROLLING_PP] += drl
                    continue
                sx = ai * wp[i, 0] + aj * wp[j, 0]
                sy = ai * wp[i, 1] + aj * wp[j, 1]
                sz = ai * wp[i, 2] + aj * wp[j, 2]
                rux = vp[i, 0] - vp[j, 0] - (sy * nz - sz * ny)
                ruy = vp[i, 1] - vp[j, 1] - (sz * nx - sx * nz)
                ruz = vp[i, 2] - vp[j, 2] - (sx * ny - sy * nx)
                rstar = pc[k, PC_RSTAR]
                fx, fy, fz, tx, ty, tz, fn_el, dn, dtg, dfr, ee, _a, _b, _c = contact_force(
                    law, no_tension, pp_par, delta, nx, ny, nz, rvx, rvy, rvz, rux, ruy, ruz,
                    rstar, pc[k, PC_CN], pc[k, PC_CT], nb_xi, k, dt)
                mx, my, mz, drl = rolling_torque(mur_p, fn_el, rstar, wp[i, 0] - wp[j, 0],
                                                 wp[i, 1] - wp[j, 1], wp[i, 2] - wp[j, 2],
                                                 w[i, 0] - w[j, 0], w[i, 1] - w[j, 1],
                                                 w[i, 2] - w[j, 2], nx, ny, nz, pc[k, PC_IEFF], nb_xi, k, dt)
                cx = ny * tz - nz * ty
                cy = nz * tx - nx * tz
                cz = nx * ty - ny * tx
                on[k] = 1
                tix = -ai * cx + mx
                tiy = -ai * cy + my
                tiz = -ai * cz + mz
                tjx = -aj * cx - mx
                tjy = -aj * cy - my
                tjz = -aj * cz - mz
                lf0 += fx
                lf1 += fy
                lf2 += fz
                lt0 += tix
                lt1 += tiy
                lt2 += tiz
                if fused:
                    f[j, 0] -= fx
                    f[j, 1] -= fy
                    f[j, 2] -= fz
                    tq[j, 0] += tjx
                    tq[j, 1] += tjy
                    tq[j, 2] += tjz
                else:
                    pf[k, PF_FJ] = -fx
                    pf[k, PF_FJ + 1] = -fy
                    pf[k, PF_FJ + 2] = -fz
                    pf[k, PF_TJ] = tjx
                    pf[k, PF_TJ + 1] = tjy
                    pf[k, PF_TJ + 2] = tjz
                led[i, L_NORMAL_PP] += dn
                led[i, L_TANGENTIAL_PP] += dtg
                led[i, L_FRICTION_PP] += dfr
                led[i, L_ROLLING_PP] += drl
                e_p += ee
            eel[i] = e_w + e_p
            if fused:
                f[i, 0] += lf0
                f[i, 1] += lf1
                f[i, 2] += lf2
                tq[i, 0] += lt0
                tq[i, 1] += lt1
                tq[i, 2] += lt2
            else:
                own[i, 0] = lf0
                own[i, 1] = lf1
                own[i, 2] = lf2
                own[i, 3] = lt0
                own[i, 4] = lt1
                own[i, 5] = lt2
        if mode & SW_GATHER:
            fx = f[i, 0]
            fy = f[i, 1]
            fz = f[i, 2]
            tx = tq[i, 0]
            ty = tq[i, 1]
            tz = tq[i, 2]
            for q in range(rev_start[i], rev_start[i + 1]):
                k = rev_k[q]
                if on[k]:
                    fx += pf[k, PF_FJ]
                    fy += pf[k, PF_FJ + 1]
                    fz += pf[k, PF_FJ + 2]
                    tx += pf[k, PF_TJ]
                    ty += pf[k, PF_TJ + 1]
                    tz += pf[k, PF_TJ + 2]
            f[i, 0] = fx + own[i, 0]
            f[i, 1] = fy + own[i, 1]
            f[i, 2] = fz + own[i, 2]
            tq[i, 0] = tx + own[i, 3]
            tq[i, 1] = ty + own[i, 4]
            tq[i, 2] = tz + own[i, 5]
        im = half / mass[i]
        ii = half / inertia[i]
        if mode & SW_KICK:
            for d in range(3):
                v[i, d] += im * f[i, d]
                w[i, d] += ii * tq[i, d]
        if mode & SW_DRIFT:
            for d in range(3):
                v[i, d] += im * f[i, d]
                w[i, d] += ii * tq[i, d]
                x[i, d] += dt * v[i, d]
                vp[i, d] = v[i, d] + im * f[i, d]
                wp[i, d] = w[i, d] + ii * tq[i, d]
            f[i, 0] = mass[i] * gravity[0]
            f[i, 1] = mass[i] * gravity[1]
            f[i, 2] = mass[i] * gravity[2]
            tq[i, 0] = 0.0
            tq[i, 1] = 0.0
            tq[i, 2] = 0.0
            e0 = x[i, 0] - x_ref[i, 0]
            e1 = x[i, 1] - x_ref[i, 1]
            e2 = x[i, 2] - x_ref[i, 2]
            disp2[i] = e0 * e0 + e1 * e1 + e2 * e2


@njit(cache=True, parallel=True)
def threaded_sweep(bounds, mode, x, v, w, f, tq, vp, wp, x_ref, disp2, mass, inertia, gravity, dt,
                   wall_xi, won, wc, own, nprim_max, radius, cavity, prim_type, prim_data, cav_start, mesh,
                   law, no_tension, pw_par, pp_par, nb_start, nb_j, nb_xi, on, pc, pf, rev_start, rev_k,
                   X0, X1, X2, V0, V1, V2, U0, U1, U2, ct, st, rot_omega, led, fc, eel):
    """:func:`sweep` over the blocks ``bounds[c]:bounds[c + 1]`` on Numba's threads."""
    for c in prange(bounds.shape[0] - 1):
        sweep(bounds[c], bounds[c + 1], mode, x, v, w, f, tq, vp, wp, x_ref, disp2, mass, inertia, gravity, dt,
              wall_xi, won, wc, own, nprim_max, radius, cavity, prim_type, prim_data, cav_start, mesh,
              law, no_tension, pw_par, pp_par, nb_start, nb_j, nb_xi, on, pc, pf, rev_start, rev_k,
              X0, X1, X2, V0, V1, V2, U0, U1, U2, ct, st, rot_omega, led, fc, eel)


@njit(cache=True, parallel=False)
def run_windows(x, v, w, f, tq, nb_start, nb_j, nb_xi, x_ref, wall_xi, nprim_max,
                radius, mass, inertia, cavity, prim_type, prim_data, cav_start, mesh_in,
                law, no_tension, pp_par, pw_par, gravity,
                mtype, mpar, tab_t, tab_x, tab_v, rot_omega,
                dt, step0, n_windows, steps_per_window, skin, ledger,
                out_ledger, out_state, out_disp, out_vel, out_force,
                smodal, sstate, sload, saxis, sacc, out_modal, threaded, nchunks):
    """Advance ``n_windows * steps_per_window`` steps from global step ``step0``.

    Time is ``t = step dt`` from the start of the excitation.  The state arrays
    (x, v, w, f, tq, x_ref, wall_xi, ledger) are updated in place; the Verlet
    list may be rebuilt and is returned.  With ``threaded`` the sweeps over
    the spheres run on Numba's threads; the results are bitwise the same
    either way.

    With ``mtype == MOTION_COUPLED`` the container's translation along
    ``saxis`` is ``phi_attach . q + u_base(t)``: the modal coordinates
    (``sstate`` rows q, q', q'', damping force) are stepped by the same
    velocity Verlet as the spheres, driven by the load ``phi_load g(t)`` and
    by the force of the particles on the container; ``sload`` rows are the
    load table t, g(t), u_base(t), v_base(t).  ``sacc`` accumulates the load's
    work, the structure's damping and the particles' work on the structure
    (trapezoidal, as the ledger).  Other motions ignore these arrays.

    ``mesh_in`` is the container's triangle mesh: (cavity, the
    :class:`granudamp.geometry.mesh.MeshTables` arrays from ``tri_f`` to
    ``cell_tri``, the state's ``mesh_feat`` and ``mesh_nrm``, updated, the
    tables' ``feat_region`` and the model's ``wall_pars``: a mesh contact on a
    feature of region k > 0 takes row k's wall law); cavity -1 for none.
    Each sphere keeps a candidate list of triangles
    (:func:`granudamp.geometry.mesh.mesh_candidates`, within r +
    ``MESH_LIST_SKIN`` skin), rebuilt inside the contacts sweep, for that
    sphere alone, once it has moved ``MESH_LIST_SKIN`` skin in the container
    frame; the lists start empty at each call and do not change the results.

    Returns
    -------
    nb_start, nb_j, nb_xi : the current Verlet list and its history
    windows_done : int
        Number of windows completed (less than ``n_windows`` on failure).
    status : int
        ``STATUS_OK``, ``STATUS_NAN``, ``STATUS_ESCAPED`` or ``STATUS_FAST``.
    bad_sphere : int
        Index of the sphere that failed, or -1.
    rebuilds : int
        Number of Verlet-list rebuilds.
    step : int
        Global step reached (where the failure was found, on failure).
    """
    n = x.shape[0]
    half = 0.5 * dt
    step = step0
    trigger = (0.5 * skin) ** 2
    nl = ledger.shape[0]
    vp = np.empty_like(v)
    wp = np.empty_like(w)
    disp2 = np.zeros(n)
    led = np.zeros((n, nl))        # per-sphere ledger of the window
    fc = np.zeros((n, 3))          # per-sphere force on the container, summed over the window
    eel = np.zeros(n)              # per-sphere elastic energy of the last step
    on, pc, rev_start, rev_k = pair_tables(nb_start, nb_j, nb_xi, radius, mass, inertia, law, pp_par, dt)
    pf = np.empty((nb_j.shape[0], N_PF))
    wc, won = wall_tables(wall_xi, mass, inertia, law, pw_par, dt)
    own = np.empty((n, 6))         # per sphere: the force and torque of its own contacts (threaded)
    (mesh_cav, m_tri_f, m_tri_i, m_vert_x, m_vinc_start, m_vinc, m_grid_f, m_grid_d, m_cell_start, m_cell_tri,
     m_feat, m_nrm, m_feat_region, m_pw) = mesh_in
    # per sphere and wall region: the dashpot constants (row 0 is the container's own wall, as wc)
    m_wc = np.zeros((n if m_pw.shape[0] > 1 else 0, m_pw.shape[0], 2))
    for i in range(m_wc.shape[0]):
        for r in range(m_pw.shape[0]):
            cn, ct_ = damping_constants(law, m_pw[r], mass[i])
            m_wc[i, r, 0] = cn
            m_wc[i, r, 1] = ct_
    m_found = np.zeros((n, m_feat.shape[1], 5))   # per sphere: its mesh contacts of the step, and their slots
    m_slot = np.zeros((n, m_feat.shape[1], 4))
    # per sphere: its candidate triangles (-1: to be built), and its container-frame centre when they were
    cap = 1
    for c in range(m_cell_start.shape[0] - 1):
        cap = max(cap, m_cell_start[c + 1] - m_cell_start[c])
    m_cand = np.zeros((n if mesh_cav >= 0 else 0, cap), np.int64)
    m_ncand = np.full(n, -1, np.int64)
    m_xl = np.zeros((n, 3))
    mesh = (mesh_cav, m_tri_f, m_tri_i, m_vert_x, m_vinc_start, m_vinc, m_grid_f, m_grid_d, m_cell_start,
            m_cell_tri, m_found, m_slot, m_feat, m_nrm, m_cand, m_ncand, m_xl, skin, m_feat_region, m_pw, m_wc)
    coupled = mtype == MOTION_COUPLED
    nmodes = smodal.shape[1]
    nchunks = max(1, min(n, nchunks))   # contiguous blocks of spheres, one task each
    bounds = np.empty(nchunks + 1, np.int64)
    for c in range(nchunks + 1):
        bounds[c] = (c * n) // nchunks
    if coupled:
        X0, X1, X2 = coupled_position(smodal, sstate, saxis, load_at(sload, step * dt)[0])
    else:
        X0, X1, X2, _, _, _ = container_translation(mtype, mpar, tab_t, tab_x, tab_v, step * dt)
    rebuilds = 0
    for win in range(n_windows):
        # the first step's half kick and drift (later steps drift at the end of the step before)
        if threaded:
            threaded_sweep(bounds, SW_DRIFT, x, v, w, f, tq, vp, wp, x_ref, disp2, mass, inertia, gravity, dt,
                           wall_xi, won, wc, own, nprim_max, radius, cavity, prim_type, prim_data, cav_start, mesh,
                           law, no_tension, pw_par, pp_par, nb_start, nb_j, nb_xi, on, pc, pf, rev_start, rev_k,
                           X0, X1, X2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, rot_omega, led, fc, eel)
        else:
            sweep(0, n, SW_DRIFT, x, v, w, f, tq, vp, wp, x_ref, disp2, mass, inertia, gravity, dt,
                  wall_xi, won, wc, own, nprim_max, radius, cavity, prim_type, prim_data, cav_start, mesh,
                  law, no_tension, pw_par, pp_par, nb_start, nb_j, nb_xi, on, pc, pf, rev_start, rev_k,
                  X0, X1, X2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, rot_omega, led, fc, eel)
        for s_ in range(steps_per_window):
            maxd2 = 0.0
            for i in range(n):
                dd = disp2[i]
                if dd > maxd2:
                    maxd2 = dd
                elif not dd <= maxd2:  # NaN
                    return nb_start, nb_j, nb_xi, win, STATUS_NAN, i, rebuilds, step
            if maxd2 > 1e300:
                for i in range(n):
                    if not (abs(x[i, 0]) + abs(x[i, 1]) + abs(x[i, 2]) < 1e300):
                        return nb_start, nb_j, nb_xi, win, STATUS_NAN, i, rebuilds, step
            step += 1
            t = step * dt
            if coupled:
                # structure: half kick and drift of the modal coordinates
                for kk in range(nmodes):
                    sstate[SS_QD, kk] += half * sstate[SS_QA, kk]
                    sstate[SS_Q, kk] += dt * sstate[SS_QD, kk]
                ub, vb, g = load_at(sload, t)
                Y0, Y1, Y2 = coupled_position(smodal, sstate, saxis, ub)
                ua = vb
                for kk in range(nmodes):
                    ua += smodal[SM_PHI_ATTACH, kk] * (sstate[SS_QD, kk] + half * sstate[SS_QA, kk])
                U0 = ua * saxis[0]
                U1 = ua * saxis[1]
                U2 = ua * saxis[2]
                fb0 = 0.0                   # the force on the container so far in the window
                fb1 = 0.0
                fb2 = 0.0
                for i in range(n):
                    fb0 += fc[i, 0]
                    fb1 += fc[i, 1]
                    fb2 += fc[i, 2]
            else:
                Y0, Y1, Y2, U0, U1, U2 = container_translation(mtype, mpar, tab_t, tab_x, tab_v, t)
            V0 = (Y0 - X0) / dt
            V1 = (Y1 - X1) / dt
            V2 = (Y2 - X2) / dt
            X0 = Y0
            X1 = Y1
            X2 = Y2
            theta = rot_omega * t
            ct = math.cos(theta)
            st = math.sin(theta)
            if maxd2 > trigger:
                # a sphere that moves more than its radius in one step has left the physics behind
                # (and its position may be too large for the cell list)
                for i in range(n):
                    vv = v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1] + v[i, 2] * v[i, 2]
                    if vv * dt * dt > radius[i] * radius[i]:
                        return nb_start, nb_j, nb_xi, win, STATUS_FAST, i, rebuilds, step
                nb_start, nb_j, nb_xi = build_pairs(x, radius, cavity, skin, nb_start, nb_j, nb_xi)
                on, pc, rev_start, rev_k = pair_tables(nb_start, nb_j, nb_xi, radius, mass, inertia, law,
                                                       pp_par, dt)
                pf = np.empty((nb_j.shape[0], N_PF))
                for i in range(n):
                    x_ref[i, 0] = x[i, 0]
                    x_ref[i, 1] = x[i, 1]
                    x_ref[i, 2] = x[i, 2]
                rebuilds += 1
            # the contacts, the second half kick, and (but at a window's end) the next step's drift
            mode = SW_KICK
            if s_ < steps_per_window - 1:
                mode = SW_KICK | SW_DRIFT
            if threaded:
                threaded_sweep(bounds, SW_TABLES, x, v, w, f, tq, vp, wp, x_ref, disp2, mass, inertia, gravity, dt,
                               wall_xi, won, wc, own, nprim_max, radius, cavity, prim_type, prim_data, cav_start, mesh,
                               law, no_tension, pw_par, pp_par, nb_start, nb_j, nb_xi, on, pc, pf, rev_start, rev_k,
                               X0, X1, X2, V0, V1, V2, U0, U1, U2, ct, st, rot_omega, led, fc, eel)
                threaded_sweep(bounds, SW_GATHER | mode, x, v, w, f, tq, vp, wp,
                               x_ref, disp2, mass, inertia, gravity, dt, wall_xi, won, wc, own, nprim_max, radius,
                               cavity, prim_type, prim_data, cav_start, mesh, law, no_tension, pw_par, pp_par, nb_start,
                               nb_j, nb_xi, on, pc, pf, rev_start, rev_k, X0, X1, X2, V0, V1, V2, U0, U1, U2, ct, st,
                               rot_omega, led, fc, eel)
            else:
                sweep(0, n, SW_FUSED | mode, x, v, w, f, tq, vp, wp, x_ref, disp2,
                      mass, inertia, gravity, dt, wall_xi, won, wc, own, nprim_max, radius, cavity, prim_type,
                      prim_data, cav_start, mesh, law, no_tension, pw_par, pp_par, nb_start, nb_j, nb_xi, on, pc, pf,
                      rev_start, rev_k, X0, X1, X2, V0, V1, V2, U0, U1, U2, ct, st, rot_omega, led, fc, eel)
            if coupled:
                fa0 = 0.0                   # ... and after this step: the difference is this step's force
                fa1 = 0.0
                fa2 = 0.0
                for i in range(n):
                    fa0 += fc[i, 0]
                    fa1 += fc[i, 1]
                    fa2 += fc[i, 2]
                fz = (fa0 - fb0) * saxis[0] + (fa1 - fb1) * saxis[1] + (fa2 - fb2) * saxis[2]
                structure_kick(smodal, sstate, sacc, fz, g, dt)

        # one output sample at the end of the window
        e_el = 0.0
        for i in range(n):
            e_el += eel[i]
            for c in range(nl):
                ledger[c] += led[i, c]
                led[i, c] = 0.0
        out_ledger[win, :] = ledger
        kt = 0.0
        kr = 0.0
        pg = 0.0
        for i in range(n):
            kt += 0.5 * mass[i] * (v[i, 0] ** 2 + v[i, 1] ** 2 + v[i, 2] ** 2)
            kr += 0.5 * inertia[i] * (w[i, 0] ** 2 + w[i, 1] ** 2 + w[i, 2] ** 2)
            pg -= mass[i] * (gravity[0] * x[i, 0] + gravity[1] * x[i, 1] + gravity[2] * x[i, 2])
        out_state[win, S_KIN_TRANS] = kt
        out_state[win, S_KIN_ROT] = kr
        out_state[win, S_GRAV] = pg
        out_state[win, S_ELASTIC] = e_el
        if coupled:
            Z0, Z1, Z2 = X0, X1, X2
            _ub, ua, _g = load_at(sload, step * dt)
            for kk in range(nmodes):
                ua += smodal[SM_PHI_ATTACH, kk] * sstate[SS_QD, kk]
                out_modal[win, kk] = sstate[SS_Q, kk]
                out_modal[win, nmodes + kk] = sstate[SS_QA, kk]
                out_modal[win, 2 * nmodes + kk] = sstate[SS_QD, kk]
            for j in range(3):
                out_modal[win, 3 * nmodes + j] = sacc[j]
            U0 = ua * saxis[0]
            U1 = ua * saxis[1]
            U2 = ua * saxis[2]
        else:
            Z0, Z1, Z2, U0, U1, U2 = container_translation(mtype, mpar, tab_t, tab_x, tab_v, step * dt)
        out_disp[win, 0] = Z0
        out_disp[win, 1] = Z1
        out_disp[win, 2] = Z2
        out_vel[win, 0] = U0
        out_vel[win, 1] = U1
        out_vel[win, 2] = U2
        for d in range(3):
            s = 0.0
            for i in range(n):
                s += fc[i, d]
                fc[i, d] = 0.0
            out_force[win, d] = s / steps_per_window

        # health check: NaN, or a sphere centre through a wall
        theta = rot_omega * step * dt
        ct = math.cos(theta)
        st = math.sin(theta)
        for i in range(n):
            if not (math.isfinite(x[i, 0]) and math.isfinite(x[i, 1]) and math.isfinite(x[i, 2])
                    and math.isfinite(v[i, 0]) and math.isfinite(v[i, 1]) and math.isfinite(v[i, 2])):
                return nb_start, nb_j, nb_xi, win + 1, STATUS_NAN, i, rebuilds, step
            py = x[i, 1] - Z1
            pz = x[i, 2] - Z2
            ly = ct * py + st * pz
            lz = -st * py + ct * pz
            ci = cavity[i]
            for kk in range(cav_start[ci], cav_start[ci + 1]):
                delta, _a, _b, _c = wall_contact(prim_type[kk], prim_data, kk, x[i, 0] - Z0, ly, lz,
                                                 radius[i])
                if delta > radius[i]:
                    return nb_start, nb_j, nb_xi, win + 1, STATUS_ESCAPED, i, rebuilds, step
            if ci == mesh_cav:
                # through a triangle, or out of the mesh's grid by more than a radius
                nf = mesh_contacts(x[i, 0] - Z0, ly, lz, radius[i], m_tri_f, m_tri_i, m_vert_x, m_vinc_start,
                                   m_vinc, m_grid_f, m_grid_d, m_cell_start, m_cell_tri, m_found[i])
                out = False
                for c in range(nf):
                    if m_found[i, c, 0] > radius[i]:
                        out = True
                lc = (x[i, 0] - Z0, ly, lz)
                for d in range(3):
                    if (lc[d] < m_grid_f[d] - radius[i]
                            or lc[d] > m_grid_f[d] + m_grid_d[d] * m_grid_f[3] + radius[i]):
                        out = True
                if out:
                    return nb_start, nb_j, nb_xi, win + 1, STATUS_ESCAPED, i, rebuilds, step
    return nb_start, nb_j, nb_xi, n_windows, STATUS_OK, -1, rebuilds, step
