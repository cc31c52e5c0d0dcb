"""Random layout: random sequential addition, then overlap relaxation where it jams.

Random sequential addition tries uniform candidates in the cavity's bounding
box and keeps one if it clears the walls and the spheres already placed.
Where that jams before all spheres are in (dense fills, narrow cavities such
as the ring damper), the rest are dropped at random wall-clear points and the
overlaps are removed by iterative projection: each sphere pair is pushed
apart along its normal and each sphere is pushed back inside the walls, until
no overlap larger than 0.1 % of a radius is left.  A fill that still overlaps
after that fails with :class:`FillError` saying how many fit.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..core import interrupt
from ..geometry.containers.base import Container
from ..geometry.containers.mesh import MeshCavity
from ..geometry.mesh import MESH_SLOTS, mesh_contacts, mesh_tables
from ..geometry.primitives import Cavity, wall_contact
from ..sim.neighbours import build_pairs, grid_dims
from .errors import FillError


@njit(cache=True)
def _project(x, radius, cavity, prim_type, prim_data, cav_start, nb_start, nb_j, slack):
    """One sweep of overlap removal; returns the largest overlap over radius."""
    n = x.shape[0]
    worst = 0.0
    for i in range(n):
        for k in range(nb_start[i], nb_start[i + 1]):
            j = nb_j[k]
            dx = x[i, 0] - x[j, 0]
            dy = x[i, 1] - x[j, 1]
            dz = x[i, 2] - x[j, 2]
            rs = radius[i] + radius[j]
            d2 = dx * dx + dy * dy + dz * dz
            if d2 >= rs * rs:
                continue
            d = np.sqrt(d2)
            ov = rs - d
            rel = ov / min(radius[i], radius[j])
            if rel > worst:
                worst = rel
            if d == 0.0:
                dx, dy, dz, d = 1e-9, 0.0, 0.0, 1e-9
            s = 0.5 * (ov * (1.0 + slack)) / d
            x[i, 0] += s * dx
            x[i, 1] += s * dy
            x[i, 2] += s * dz
            x[j, 0] -= s * dx
            x[j, 1] -= s * dy
            x[j, 2] -= s * dz
    for i in range(n):
        ci = cavity[i]
        for kk in range(cav_start[ci], cav_start[ci + 1]):
            delta, nx, ny, nz = wall_contact(prim_type[kk], prim_data, kk, x[i, 0], x[i, 1], x[i, 2],
                                             radius[i] * (1.0 + slack))
            if delta > 0.0:
                rel = delta / radius[i]
                if rel > worst:
                    worst = rel
                x[i, 0] += delta * nx
                x[i, 1] += delta * ny
                x[i, 2] += delta * nz
    return worst


@njit(cache=True)
def sequential_addition(lo, hi, radii, ptype, pdata, seed, attempts, clearance, fixed_pos, fixed_r, stop_on_fail):
    """Random sequential addition in one cavity, compiled, with a cell grid.

    Spheres are tried in the given order; each gets ``attempts`` uniform
    candidates in the bounding box ``lo..hi`` and keeps the first that clears
    the walls, the ``fixed`` spheres (positions ``fixed_pos`` (m, 3), radii
    ``fixed_r`` (m,), e.g. a bed already poured; those whose cells lie outside
    the box are counted in its edge cells) and the spheres already placed by
    ``clearance``.  With ``stop_on_fail`` the first sphere that finds no room
    ends the addition (the box is jammed).

    Returns
    -------
    pos : ndarray (n, 3)
    placed : ndarray (n,) bool
    """
    np.random.seed(seed)  # noqa: NPY002 - Numba's compiled generator has the legacy API only
    n = radii.shape[0]
    nf = fixed_r.shape[0]
    rmax = radii.max()
    if nf > 0:
        rmax = max(rmax, fixed_r.max())
    # at most ~4 million cells (32 MB): a larger cell only checks more neighbours, the spheres placed are the same
    cell, dims = grid_dims(lo, hi, 2.0 * rmax + clearance, 4194304.0, 2.0)
    head = -np.ones(dims[0] * dims[1] * dims[2], np.int64)
    nxt = -np.ones(n + nf, np.int64)
    pos = np.zeros((n + nf, 3))
    allr = np.empty(n + nf)
    placed = np.zeros(n, np.bool_)
    for j in range(nf):
        c = 0
        for d in range(3):
            pos[n + j, d] = fixed_pos[j, d]
            cd = min(max(int((fixed_pos[j, d] - lo[d]) / cell), 0), dims[d] - 1)
            c = c * dims[d] + cd
        allr[n + j] = fixed_r[j]
        nxt[n + j] = head[c]
        head[c] = n + j
    for i in range(n):
        allr[i] = radii[i]
    p = np.empty(3)
    for i in range(n):
        r = radii[i] + clearance
        for _a in range(attempts):
            for d in range(3):
                span = hi[d] - lo[d] - 2.0 * r
                p[d] = lo[d] + r + (np.random.random() * span if span > 0.0 else 0.5 * span)  # noqa: NPY002
            ok = True
            for kk in range(ptype.shape[0]):
                delta, _x, _y, _z = wall_contact(ptype[kk], pdata, kk, p[0], p[1], p[2], r)
                if delta > 0.0:
                    ok = False
                    break
            if not ok:
                continue
            c0 = min(int((p[0] - lo[0]) / cell), dims[0] - 1)
            c1 = min(int((p[1] - lo[1]) / cell), dims[1] - 1)
            c2 = min(int((p[2] - lo[2]) / cell), dims[2] - 1)
            for a0 in range(max(c0 - 1, 0), min(c0 + 2, dims[0])):
                for a1 in range(max(c1 - 1, 0), min(c1 + 2, dims[1])):
                    for a2 in range(max(c2 - 1, 0), min(c2 + 2, dims[2])):
                        j = head[(a0 * dims[1] + a1) * dims[2] + a2]
                        while j >= 0 and ok:
                            dx = p[0] - pos[j, 0]
                            dy = p[1] - pos[j, 1]
                            dz = p[2] - pos[j, 2]
                            cut = r + allr[j]
                            if dx * dx + dy * dy + dz * dz < cut * cut:
                                ok = False
                            j = nxt[j]
            if ok:
                pos[i, 0] = p[0]
                pos[i, 1] = p[1]
                pos[i, 2] = p[2]
                placed[i] = True
                c = (c0 * dims[1] + c1) * dims[2] + c2
                nxt[i] = head[c]
                head[c] = i
                break
        if stop_on_fail and not placed[i]:
            break
    return pos[:n], placed


def _relax(p, r, cav_ids, ptype, pdata, n_rsa, kind, k, sweeps: int = 4000) -> np.ndarray:
    start = np.array([0, ptype.size], np.int64)
    x = np.ascontiguousarray(p, dtype=np.float64)
    skin = 0.5 * float(r.min())
    nb_start, nb_j, _ = build_pairs(x, r, cav_ids, skin, np.empty(0, np.int64),
                                    np.empty(0, np.int64), np.empty((0, 1)))
    ref = x.copy()
    worst = np.inf
    for it in range(sweeps):
        interrupt.check(None, "while placing the spheres")
        worst = _project(x, r, cav_ids, ptype, pdata, start, nb_start, nb_j, 2e-3)
        if worst < 1e-3:
            break
        if it % 5 == 0 or np.max(np.linalg.norm(x - ref, axis=1)) > 0.4 * skin:
            nb_start, nb_j, _ = build_pairs(x, r, cav_ids, skin, np.empty(0, np.int64),
                                            np.empty(0, np.int64), np.empty((0, 1)))
            ref = x.copy()
    if worst >= 1e-3:
        raise FillError(f"filling.count: {r.size} spheres do not fit in cavity {k} of the {kind} "
                        f"container; random addition placed {n_rsa} and relaxation could not "
                        f"remove the overlaps (worst {100 * worst:.1f} % of a radius)")
    return x


def _fits_at_all(cav: Cavity, r: float, rng: np.random.Generator) -> bool:
    pts = rng.uniform(cav.lo, cav.hi, size=(20000, 3))
    return bool(cav.clearance(pts).max() >= r)


def place_random(container: Container, k: int, r: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Non-overlapping random positions (m, container frame) of spheres ``r`` in cavity k.

    Raises
    ------
    FillError
        If the spheres do not fit, with the number that did.
    """
    cav = container.cavities()[k]
    prim_type, prim_data, cav_start = container.packed()
    if not _fits_at_all(cav, float(r.max()), rng):
        raise FillError(f"particles.radius_m: spheres of radius {r.max():g} m are larger than "
                        f"cavity {k} of the {container.kind} container")
    if isinstance(cav, MeshCavity):
        return _rsa_mesh(cav, r, rng, 1e-3 * float(r.min()), container.kind, k)
    ptype = prim_type[cav_start[k]:cav_start[k + 1]]
    pdata = prim_data[cav_start[k]:cav_start[k + 1]]
    order = np.argsort(-r, kind="stable")  # large spheres first
    p_sorted, ok_sorted = sequential_addition(cav.lo, cav.hi, r[order], ptype, pdata,
                                              int(rng.integers(2 ** 31)), 2000, 1e-3 * float(r.min()),
                                              np.zeros((0, 3)), np.zeros(0), False)
    p = np.empty_like(p_sorted)
    ok = np.empty_like(ok_sorted)
    p[order] = p_sorted
    ok[order] = ok_sorted
    if not ok.all():
        # jammed: drop the rest anywhere clear of the walls, then relax
        for i in np.flatnonzero(~ok):
            for _ in range(1000):
                c = rng.uniform(cav.lo, cav.hi, size=(64, 3))
                good = np.flatnonzero(cav.clearance(c) >= r[i])
                if good.size:
                    p[i] = c[good[0]]
                    break
        p = _relax(p, r, np.zeros(r.size, np.int64), ptype, pdata, int(ok.sum()), container.kind, k)
    return p


def _rsa_mesh(cav: MeshCavity, r: np.ndarray, rng: np.random.Generator, clearance: float, kind: str,
              k: int, batch: int = 256, batches: int = 40) -> np.ndarray:
    """Random sequential addition in a mesh cavity (large spheres first), clear of the mesh by ``clearance``.

    Each sphere gets up to ``batches`` batches of uniform candidates in the
    bounding box; the first that clears the mesh (signed distance) and the
    spheres already placed is kept.
    """
    order = np.argsort(-r, kind="stable")
    pos = np.zeros((r.size, 3))
    done = []
    for n_placed, i in enumerate(order):
        interrupt.check(None, "while placing the spheres")
        ri = r[i] + clearance
        for _b in range(batches):
            c = rng.uniform(cav.lo + ri, cav.hi - ri, size=(batch, 3))
            c = c[cav.clearance(c) >= ri]
            if done and c.size:
                d = np.linalg.norm(c[:, None, :] - pos[done][None, :, :], axis=2)
                c = c[np.all(d >= ri + r[done][None, :], axis=1)]
            if c.size:
                pos[i] = c[0]
                done.append(i)
                break
        else:
            # jammed: the rest go anywhere clear of the mesh, then the overlaps are relaxed away
            for j in order[n_placed:]:
                for _b in range(batches):
                    c = rng.uniform(cav.lo, cav.hi, size=(batch, 3))
                    c = c[cav.clearance(c) >= r[j] + clearance]
                    if c.size:
                        pos[j] = c[0]
                        break
            return _relax_mesh(pos, r, cav, n_placed, kind, k)
    return pos


@njit(cache=True)
def _project_mesh(x, radius, m, found, slack):
    """Push every sphere out of the mesh walls; returns the largest overlap over radius."""
    worst = 0.0
    for i in range(x.shape[0]):
        nf = mesh_contacts(x[i, 0], x[i, 1], x[i, 2], radius[i] * (1.0 + slack), m[0], m[1], m[2], m[3], m[4],
                           m[5], m[6], m[7], m[8], found)
        for c in range(nf):
            rel = found[c, 0] / radius[i]
            if rel > worst:
                worst = rel
            for d in range(3):
                x[i, d] += found[c, 0] * found[c, 1 + d]
    return worst


def _relax_mesh(p, r, cav: MeshCavity, n_rsa: int, kind: str, k: int, sweeps: int = 4000) -> np.ndarray:
    """Overlap removal in a mesh cavity (as :func:`_relax`, with the mesh walls)."""
    t = mesh_tables(cav.vertices, cav.faces, float(r.max()))
    m = (t.tri_f, t.tri_i, t.vert_x, t.vinc_start, t.vinc, t.grid_f, t.grid_d, t.cell_start, t.cell_tri)
    found = np.zeros((MESH_SLOTS, 5))
    x = np.ascontiguousarray(p, dtype=np.float64)
    ids = np.zeros(r.size, np.int64)
    none_t, none_d, start = np.zeros(0, np.int64), np.zeros((0, 7)), np.zeros(2, np.int64)
    skin = 0.5 * float(r.min())
    worst = np.inf
    for it in range(sweeps):
        interrupt.check(None, "while placing the spheres")
        if it % 5 == 0:
            nb_start, nb_j, _ = build_pairs(x, r, ids, skin, np.empty(0, np.int64), np.empty(0, np.int64),
                                            np.empty((0, 1)))
        worst = max(_project(x, r, ids, none_t, none_d, start, nb_start, nb_j, 2e-3),
                    _project_mesh(x, r, m, found, 2e-3))
        if worst < 1e-3:
            break
    if worst >= 1e-3:
        raise FillError(f"filling.count: {r.size} spheres do not fit in cavity {k} of the {kind} "
                        f"container; random addition placed {n_rsa} and relaxation could not "
                        f"remove the overlaps (worst {100 * worst:.1f} % of a radius)")
    return x
