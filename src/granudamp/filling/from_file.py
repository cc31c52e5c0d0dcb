"""Initial positions read from a file (``filling.layout = "file"``).

For restarting from another code's packing (the peers' ``geom/*_particles.txt``
of LIGGGHTS and YADE), a CAD export or an earlier run: a whitespace- or
comma-separated text file of one sphere per row, ``x y z`` or ``x y z r``
(m, container frame; ``#`` starts a comment).  Each sphere must lie in one of
the case's cavities without overlapping its walls, and no two spheres may
overlap, both to 2e-3 of a radius (the contact law would otherwise start with
a stored elastic energy the ledger did not book).  That is twice the random
layout's own tolerance (:mod:`.random`), so that a dense fill granudamp placed
itself reads back (its last projection sweep can leave 1.01e-3).  A radius
column must match the case's radii (``particles``).
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from ..core.errors import first_line
from ..geometry.containers.base import Container
from .errors import FillError

#: Overlap allowed at the start (with a wall or another sphere), as a fraction of the radius: twice the random
#: layout's 1e-3, which its last sweep meets only to the sweep's own measure
OVERLAP_TOL = 2e-3


def read_positions(path: Path, radii: np.ndarray, container: Container, chosen: list[int]
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The spheres of ``path``, sorted by cavity: (positions m (n, 3), radii m (n,), cavity (n,)).

    Parameters
    ----------
    path : Path
        The positions file.
    radii : ndarray (n,)
        The case's sphere radii, m (their number is the file's row count).
    container : Container
    chosen : list of int
        The cavities the spheres may be in (``filling.cavities``).

    Raises
    ------
    FillError
        One line naming ``filling.positions_path`` and the problem (the row, for a sphere).
    """
    key = "filling.positions_path"
    if not path.is_file():
        raise FillError(f"{key}: {path} is not a file")
    try:       # commas or whitespace between the numbers: read once, commas as spaces
        data = np.loadtxt(io.StringIO(path.read_text().replace(",", " ")), comments="#", ndmin=2)
    except ValueError as exc:
        raise FillError(f"{key}: {path.name}: not a table of numbers ({first_line(exc)})") from None
    if data.shape[1] not in (3, 4):
        raise FillError(f"{key}: {path.name} has {data.shape[1]} columns; give x y z or x y z r (m)")
    if data.shape[0] != radii.size:
        raise FillError(f"{key}: {path.name} has {data.shape[0]} spheres, the case asks for {radii.size} "
                        f"(filling.count)")
    if not np.all(np.isfinite(data)):
        row = int(np.flatnonzero(~np.all(np.isfinite(data), axis=1))[0])
        raise FillError(f"{key}: {path.name} row {row + 1}: not a finite number")
    pos = np.ascontiguousarray(data[:, :3])
    if data.shape[1] == 4:
        bad = np.flatnonzero(np.abs(data[:, 3] - radii) > 1e-9 * radii)
        if bad.size:
            i = int(bad[0])
            raise FillError(f"{key}: {path.name} row {i + 1}: radius {data[i, 3]:.6g} m, the case's is "
                            f"{radii[i]:.6g} m")
    cavity = np.full(radii.size, -1, np.int64)
    cavs = container.cavities()
    for k in chosen:
        fits = np.min(cavs[k].gaps(pos), axis=1) >= radii * (1.0 - OVERLAP_TOL)
        cavity[(cavity < 0) & fits] = k
    if np.any(cavity < 0):
        i = int(np.flatnonzero(cavity < 0)[0])
        raise FillError(f"{key}: {path.name} row {i + 1}: the sphere at ({pos[i, 0]:.6g}, {pos[i, 1]:.6g}, "
                        f"{pos[i, 2]:.6g}) m is in none of the cavities {chosen} or overlaps a wall")
    pairs = cKDTree(pos).query_pairs(2.0 * float(radii.max()), output_type="ndarray")
    if pairs.size:
        d = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
        over = np.flatnonzero(d < (radii[pairs[:, 0]] + radii[pairs[:, 1]])
                              - OVERLAP_TOL * np.minimum(radii[pairs[:, 0]], radii[pairs[:, 1]]))
        if over.size:
            a, b = sorted(int(x) for x in pairs[over[0]])
            raise FillError(f"{key}: {path.name} rows {a + 1} and {b + 1}: the spheres overlap")
    order = np.argsort(cavity, kind="stable")
    return pos[order], radii[order], cavity[order]
