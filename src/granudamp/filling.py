"""Initial placement of the spheres in the cavities.

``random`` layout: random sequential addition (uniform candidates in the
cavity's bounding box, kept if they clear the walls and the spheres already
placed).  Where that jams before all spheres are in (dense fills, narrow
cavities such as the ring damper), the rest are dropped at random wall-clear
points and the overlaps are removed by iterative projection: each sphere pair
is pushed apart along its normal and each sphere is pushed back inside the
walls, until no overlap larger than 0.1 % of a radius is left.  A fill that
still overlaps after that fails with :class:`FillError` saying how many fit.

``grid`` layout: a regular monodisperse grid packed against the low corner
of the cavity (the floor-tile monolayer of the thesis, Table 4.2).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .containers import Cavity, Container
from .integrator import wall_contact
from .neighbours import build_pairs


class FillError(ValueError):
    """The spheres asked for do not fit."""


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
            delta, nx, ny, nz = wall_contact(prim_type[kk], prim_data[kk], x[i, 0], x[i, 1], x[i, 2],
                                             radius[i] * (1.0 + slack))
            if delta > 0.0:
                rel = delta / radius[i]
                if rel > worst:
                    worst = rel
                x[i, 0] += delta * nx
                x[i, 1] += delta * ny
                x[i, 2] += delta * nz
    return worst


def _rsa(cav: Cavity, radii: np.ndarray, rng: np.random.Generator, clearance: float,
         attempts: int = 200) -> tuple[np.ndarray, np.ndarray]:
    """Random sequential addition; returns positions (n, 3) and a placed mask."""
    n = radii.size
    pos = np.zeros((n, 3))
    placed = np.zeros(n, bool)
    count = 0
    for i in np.argsort(-radii, kind="stable"):  # large spheres first
        r = radii[i] + clearance
        for _ in range(attempts):
            cand = rng.uniform(cav.lo + r, cav.hi - r, size=(64, 3)) if np.all(cav.hi - cav.lo > 2 * r) \
                else rng.uniform(cav.lo, cav.hi, size=(64, 3))
            ok = cav.clearance(cand) >= r
            if count and ok.any():
                d = np.linalg.norm(cand[ok, None, :] - pos[None, placed, :], axis=2)
                free = np.all(d >= radii[placed][None, :] + r, axis=1)
                idx = np.flatnonzero(ok)[free]
            else:
                idx = np.flatnonzero(ok)
            if idx.size:
                pos[i] = cand[idx[0]]
                placed[i] = True
                count += 1
                break
    return pos, placed


def _fits_at_all(cav: Cavity, r: float, rng: np.random.Generator) -> bool:
    pts = rng.uniform(cav.lo, cav.hi, size=(20000, 3))
    return bool(cav.clearance(pts).max() >= r)


def place(container: Container, radii: np.ndarray, cavity_of: np.ndarray, layout: str,
          rng: np.random.Generator, grid_counts=None, grid_gap_m: float = 1e-5) -> np.ndarray:
    """Non-overlapping initial positions in the container frame, m, shape (n, 3).

    Parameters
    ----------
    container : Container
    radii : ndarray (n,)
        Sphere radii, m.
    cavity_of : ndarray (n,) int
        The cavity each sphere goes into.
    layout : {"random", "grid"}
    rng : numpy Generator (seeded by the case, for reproducibility)
    grid_counts : (3,) ints, for the grid layout
    grid_gap_m : float
        Gap between the grid and the low walls, m.

    Raises
    ------
    FillError
        If the spheres do not fit, with the number that did.
    """
    cavs = container.cavities()
    pos = np.zeros((radii.size, 3))
    prim_type, prim_data, cav_start = container.packed()
    for k, cav in enumerate(cavs):
        sel = np.flatnonzero(cavity_of == k)
        if sel.size == 0:
            continue
        r = radii[sel]
        if not _fits_at_all(cav, float(r.max()), rng):
            raise FillError(f"particles.radius_m: spheres of radius {r.max():g} m are larger than "
                            f"cavity {k} of the {container.kind} container")
        if layout == "grid":
            pos[sel] = _grid(cav, r, sel.size, grid_counts, grid_gap_m)
            continue
        p, ok = _rsa(cav, r, rng, clearance=1e-3 * float(r.min()))
        if not ok.all():
            # jammed: drop the rest anywhere clear of the walls, then relax
            missing = np.flatnonzero(~ok)
            for i in missing:
                for _ in range(1000):
                    c = rng.uniform(cav.lo, cav.hi, size=(64, 3))
                    good = np.flatnonzero(cav.clearance(c) >= r[i])
                    if good.size:
                        p[i] = c[good[0]]
                        break
            p = _relax(p, r, np.zeros(sel.size, np.int64), prim_type[cav_start[k]:cav_start[k + 1]],
                       prim_data[cav_start[k]:cav_start[k + 1]], ok.sum(), container.kind, k)
        pos[sel] = p
    return pos


def _relax(p, r, cav_ids, ptype, pdata, n_rsa, kind, k, sweeps: int = 4000) -> np.ndarray:
    start = np.array([0, ptype.size], np.int64)
    x = np.ascontiguousarray(p, dtype=np.float64)
    skin = 0.5 * float(r.min())
    nb_start, nb_j, _ = build_pairs(x, r, cav_ids, skin, np.empty(0, np.int64),
                                    np.empty(0, np.int64), np.empty((0, 1)))
    ref = x.copy()
    worst = np.inf
    for it in range(sweeps):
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


def _grid(cav: Cavity, r: np.ndarray, n: int, counts, gap: float) -> np.ndarray:
    if np.ptp(r) > 0:
        raise FillError("filling.layout: the grid layout needs a single radius")
    counts = np.asarray(counts, int)
    if counts.prod() < n:
        raise FillError(f"filling.grid_counts: {counts.tolist()} holds {counts.prod()} spheres, "
                        f"fewer than the {n} asked for")
    rad = float(r[0])
    idx = np.array(list(np.ndindex(*counts)))[:n]
    room = (cav.hi - cav.lo) - 2.0 * rad * counts
    g = np.clip(np.minimum(gap, room / 2.0), 0.0, None)  # no gap where the row fills the cavity
    pos = cav.lo + rad + g + idx * 2.0 * rad
    if np.any(pos + rad > cav.hi + 1e-9) or np.any(cav.clearance(pos) < rad - 1e-9):
        raise FillError(f"filling.grid_counts: a {counts.tolist()} grid of radius {rad:g} m spheres "
                        f"does not fit in the cavity")
    return pos
