"""Neighbour search: a cell list that builds a Verlet list with a skin.

The Verlet list holds every pair (i, j), i < j, of spheres in the same cavity
whose surfaces are closer than ``skin``.  It stays valid until some sphere has
moved more than ``skin / 2`` since the build, which the integrator checks
every step.  The list is stored in compressed rows: the partners of sphere i
are ``nb_j[nb_start[i]:nb_start[i + 1]]``, each with a contact-history row
``nb_xi[k]`` (see :mod:`granudamp.physics.contact`) that is carried over from the previous list when the pair
survives a rebuild.

The cell list costs O(N): spheres are binned in cubic cells of side
``2 r_max + skin`` over their bounding box, and each sphere is compared with
the spheres of its 27 surrounding cells only.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _scan_cells(i, x, radius, cavity, skin, cid, dims, count, order, out, offset):
    """Partners j > i of sphere i within the skin; written to ``out[offset:]``
    unless ``out`` is empty.  Returns their number."""
    c = cid[i]
    cz = c % dims[2]
    cy = (c // dims[2]) % dims[1]
    cx = c // (dims[1] * dims[2])
    found = 0
    for ax in range(max(cx - 1, 0), min(cx + 2, dims[0])):
        for ay in range(max(cy - 1, 0), min(cy + 2, dims[1])):
            for az in range(max(cz - 1, 0), min(cz + 2, dims[2])):
                c2 = (ax * dims[1] + ay) * dims[2] + az
                for q in range(count[c2], count[c2 + 1]):
                    j = order[q]
                    if j <= i or cavity[j] != cavity[i]:
                        continue
                    dx = x[i, 0] - x[j, 0]
                    dy = x[i, 1] - x[j, 1]
                    dz = x[i, 2] - x[j, 2]
                    cut = radius[i] + radius[j] + skin
                    if dx * dx + dy * dy + dz * dz < cut * cut:
                        if out.shape[0] > 0:
                            out[offset + found] = j
                        found += 1
    return found


@njit(cache=True)
def bucket_sort(key, nkeys):
    """Indices grouped by key, in increasing index within a key (a counting sort).

    Parameters
    ----------
    key : ndarray (m,) int64
        Values in ``[0, nkeys)``.
    nkeys : int

    Returns
    -------
    start : ndarray (nkeys + 1,) int64
        Key c holds ``order[start[c]:start[c + 1]]``.
    order : ndarray (m,) int64
    """
    start = np.zeros(nkeys + 1, np.int64)
    for k in range(key.shape[0]):
        start[key[k] + 1] += 1
    for c in range(nkeys):
        start[c + 1] += start[c]
    order = np.empty(key.shape[0], np.int64)
    fill = start[:-1].copy()
    for k in range(key.shape[0]):
        order[fill[key[k]]] = k
        fill[key[k]] += 1
    return start, order


@njit(cache=True)
def grid_dims(lo, hi, cell, max_cells, grow):
    """A cell grid over the box ``lo..hi`` (m) with cells of at least ``cell`` (m) and at most ``max_cells`` cells.

    The cell grows by the factor ``grow`` until the grid has no more than ``max_cells`` cells; each
    dimension is capped at 1e6 + 1 cells, so that far-flung positions or a huge box cannot overflow the
    count.  A larger cell only puts more spheres in each cell: a search of the neighbouring cells
    finds the same pairs.

    Returns
    -------
    cell : float
        The cell's edge, m.
    dims : ndarray (3,) int64
        Cells along x, y and z.
    """
    dims = np.empty(3, np.int64)
    while True:
        total = 1.0
        for d in range(3):
            dims[d] = max(1, int(min((hi[d] - lo[d]) / cell, 1e6)) + 1)
            total *= dims[d]
        if total <= max_cells:
            return cell, dims
        cell *= grow


@njit(cache=True)
def build_pairs(x, radius, cavity, skin, old_start, old_j, old_xi):
    """Build the Verlet list with a cell list and carry tangential history over.

    Parameters
    ----------
    x : ndarray (n, 3)
        Sphere centres, m.
    radius : ndarray (n,)
        Radii, m.
    cavity : ndarray (n,) int64
        Cavity of each sphere; spheres of different cavities never pair.
    skin : float
        Extra surface gap within which a pair is listed, m.
    old_start, old_j, old_xi : ndarray
        The previous list (``old_start`` of length n + 1, or length 0 for
        none) and its contact-history rows (m_old, ncol); the new rows have
        the same number of columns.

    Positions must be finite (the integrator checks before it calls).

    Returns
    -------
    nb_start : ndarray (n + 1,) int64
    nb_j : ndarray (m,) int64
    nb_xi : ndarray (m, ncol) float64
    """
    n = x.shape[0]
    rmax = 0.0
    lo = np.empty(3)
    hi = np.empty(3)
    for d in range(3):
        lo[d] = 1e300
        hi[d] = -1e300
    for i in range(n):
        if radius[i] > rmax:
            rmax = radius[i]
        for d in range(3):
            if x[i, d] < lo[d]:
                lo[d] = x[i, d]
            if x[i, d] > hi[d]:
                hi[d] = x[i, d]
    cell, dims = grid_dims(lo, hi, 2.0 * rmax + skin, 8 * n + 64, 1.5)
    ncell = dims[0] * dims[1] * dims[2]
    cid = np.empty(n, np.int64)
    for i in range(n):
        cx = max(0, min(int((x[i, 0] - lo[0]) / cell), dims[0] - 1))
        cy = max(0, min(int((x[i, 1] - lo[1]) / cell), dims[1] - 1))
        cz = max(0, min(int((x[i, 2] - lo[2]) / cell), dims[2] - 1))
        cid[i] = (cx * dims[1] + cy) * dims[2] + cz
    count, order = bucket_sort(cid, ncell)

    nb_start = np.zeros(n + 1, np.int64)
    empty = np.empty(0, np.int64)
    for i in range(n):  # first pass: count
        nb_start[i + 1] = nb_start[i] + _scan_cells(i, x, radius, cavity, skin, cid, dims, count,
                                                    order, empty, 0)
    nb_j = np.empty(nb_start[n], np.int64)
    for i in range(n):  # second pass: fill
        _scan_cells(i, x, radius, cavity, skin, cid, dims, count, order, nb_j, nb_start[i])
    m = nb_start[n]
    ncol = old_xi.shape[1]
    nb_xi = np.zeros((m, ncol))
    if old_start.shape[0] == n + 1:
        for i in range(n):
            for k in range(nb_start[i], nb_start[i + 1]):
                j = nb_j[k]
                for q in range(old_start[i], old_start[i + 1]):
                    if old_j[q] == j:
                        for c in range(ncol):
                            nb_xi[k, c] = old_xi[q, c]
                        break
    return nb_start, nb_j, nb_xi
