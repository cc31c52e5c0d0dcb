"""Triangle-mesh walls: reading and checking a closed mesh, its kernel tables, the sphere-triangle contact.

A mesh container's cavity is the inside of a closed, consistently wound
triangle mesh (STL or OBJ, read with ``trimesh``).  The kernels see it as
plain arrays (:class:`MeshTables`, container frame):

* per triangle: a vertex, the unit normal pointing into the cavity, and per
  edge the edge's canonical start point P, unit direction u and length L
  (the same numbers for both triangles of the edge) and the in-plane unit
  normal m pointing into the triangle;
* the owner of each edge and vertex (the lowest-numbered triangle that has
  it), whether the edge or vertex is *active* (a ridge seen from the cavity;
  flat and valley edges never carry a contact of their own), and for each
  vertex the edges that meet there;
* a uniform cell grid over the mesh's bounding box; each cell lists the
  triangles closer to it than a *reach* (the largest sphere radius plus the
  Verlet skin), so a sphere centre in a cell finds in that cell's list every
  triangle within the reach of it.

The time loop does not scan a cell's list every step.  As LIGGGHTS keeps
neighbour lists of mesh elements, each sphere keeps a *candidate list*
(:func:`mesh_candidates`): the triangles of its cell whose exact distance
to the centre is below r + skin/2 (``MESH_LIST_SKIN`` of the skin in
:mod:`granudamp.sim.kernels`).  The triangles do not move in the container
frame, so the list holds every triangle the sphere can touch until its
centre has moved skin/2 in the container frame (rotation included); the
kernel then rebuilds that sphere's list alone.  The candidates keep the cell list's order
(increasing triangle), and a triangle that is not touched adds no contact,
so the contacts found among the candidates are bitwise those found by
scanning the whole cell (:func:`mesh_contacts`): when a list is rebuilt
changes nothing in the results.

The contact (:func:`mesh_contacts`) splits space into the Voronoi regions of
the mesh's features, as for a convex polyhedron: a sphere touches a *face*
when its centre projects inside the triangle, an *edge* when it lies outside
both triangles of the edge and between its ends, a *vertex* when it lies
behind the vertex along every edge that meets there.  Each edge and vertex
is evaluated by its owner only, and only where it is a ridge; the "inside
the triangle" test admits points a hair (``SEAM_TOL`` of a cell) outside, so
no point above a flat seam falls between two triangles, and the same plane
found through two coplanar triangles at a seam is kept once.  So a sphere
at a shared edge or vertex gets exactly one contact, and crossing a flat
seam changes neither the overlap nor the normal: a tessellated floor is a
plane.  This is the approach of LIGGGHTS's
``mesh/surface`` (Kloss et al. 2012, Prog. Comput. Fluid Dyn. 12:140), where
contacts on flat edges are suppressed in favour of the faces.

:func:`mesh_assign` keeps up to :data:`MESH_SLOTS` wall contacts per sphere,
each remembering its feature and last normal: a contact on a new feature
takes over the history of a contact that ended in the same step with a
normal within 60 degrees (a sphere rolling from one triangle to the next
keeps its tangential spring and rolling torque).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

#: Wall contacts one sphere may have with a mesh at once (history slots).
MESH_SLOTS = 6

# columns of tri_f
TF_P0, TF_N, TF_E = 0, 3, 6          # a vertex, the inward normal, then per edge e: 10 columns from TF_E + 10 e
EF_P, EF_U, EF_M, EF_L = 0, 3, 6, 9  # inside an edge block: start point, direction, in-plane normal, length
N_TF = TF_E + 30
# columns of tri_i: per edge e at 3 e: owner, neighbour slot (t' * 3 + e'), active; per vertex k at 9 + 3 k:
# vertex id, owner-and-active, unused; then the triangle's coplanar patch
TI_VERT = 9
TI_PLANE = 17
N_TI = 18
# a cos(angle) above this makes two triangles coplanar (their edge flat)
FLAT_COS = 1.0 - 1e-10
# a point this far (times the grid's cell side) outside a triangle's edge still projects inside it
SEAM_TOL = 1e-12


class MeshError(ValueError):
    """A mesh that cannot serve as a container (one line: the problem and the triangle)."""


@dataclass(frozen=True)
class MeshTables:
    """The arrays the kernels read for a mesh cavity (see the module docstring).

    Attributes
    ----------
    cavity : int
        The cavity whose spheres touch the mesh (-1: no mesh).
    tri_f : ndarray (T, N_TF) float64
    tri_i : ndarray (T, N_TI) int64
    vert_x : ndarray (V, 3)
        Vertices, m, container frame.
    vinc_start, vinc : ndarray (V + 1,), (K, 2) int64
        Edges meeting at each vertex: (edge slot t * 3 + e, 1 if the vertex is the edge's end).
    grid_f : ndarray (5,)
        Grid origin (3), m, cell side, m, and the reach, m: each cell lists
        every triangle closer than this to some point of the cell.
    grid_d : ndarray (3,) int64
        Cells along x, y, z.
    cell_start, cell_tri : ndarray (C + 1,), (K,) int64
        The triangles listed in each cell.
    tri_v : ndarray (T, 3, 3)
        Vertices of each triangle, wound outward (for the signed distance of the filling).
    tri_region : ndarray (T,) int64
        The wall region of each triangle (0: the container's own wall material and contact).
    feat_region : ndarray (4 T + V,) int64
        The region of each contact feature id (faces, edges and vertices, see
        :func:`mesh_contacts`): its triangle's (a vertex: its lowest triangle's).
    """

    cavity: int
    tri_f: np.ndarray
    tri_i: np.ndarray
    vert_x: np.ndarray
    vinc_start: np.ndarray
    vinc: np.ndarray
    grid_f: np.ndarray
    grid_d: np.ndarray
    cell_start: np.ndarray
    cell_tri: np.ndarray
    tri_v: np.ndarray
    tri_region: np.ndarray
    feat_region: np.ndarray

    @classmethod
    def empty(cls) -> MeshTables:
        """No mesh."""
        return cls(-1, np.zeros((0, N_TF)), np.zeros((0, N_TI), np.int64), np.zeros((0, 3)),
                   np.zeros(1, np.int64), np.zeros((0, 2), np.int64), np.array([0.0, 0.0, 0.0, 1.0, 0.0]),
                   np.ones(3, np.int64), np.zeros(2, np.int64), np.zeros(0, np.int64), np.zeros((0, 3, 3)),
                   np.zeros(0, np.int64), np.zeros(1, np.int64))

    @property
    def n_slots(self) -> int:
        """Mesh wall slots per sphere (0 without a mesh)."""
        return MESH_SLOTS if self.cavity >= 0 else 0


# ---------------------------------------------------------------- reading and checking

def read_mesh(path: str | Path, scale: float = 1.0, rotate_deg=(0.0, 0.0, 0.0), translate_m=(0.0, 0.0, 0.0),
              key: str = "container.path"):
    """Vertices (m) and faces of a mesh file, transformed: scaled, rotated about x, y, z (in that order), moved.

    Raises
    ------
    MeshError
        The file is missing or not a triangle mesh trimesh can read.
    """
    import trimesh

    p = Path(path)
    if not p.is_file():
        raise MeshError(f"{key}: no mesh file {str(p)!r}")
    if p.suffix.lower() not in (".stl", ".obj"):
        raise MeshError(f"{key}: {p.name} is not an STL or OBJ file")
    try:
        m = trimesh.load(str(p), force="mesh", process=True)
    except Exception as exc:
        raise MeshError(f"{key}: {p.name} cannot be read as a mesh ({first_words(exc)})") from None
    if not isinstance(m, trimesh.Trimesh) or len(m.faces) == 0:
        raise MeshError(f"{key}: {p.name} holds no triangles")
    v = np.asarray(m.vertices, float) * float(scale)
    rot = np.eye(3)
    for ax, deg in enumerate(rotate_deg):
        a = math.radians(float(deg))
        c, s = math.cos(a), math.sin(a)
        i, j = [(1, 2), (2, 0), (0, 1)][ax]
        r = np.eye(3)
        r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
        rot = r @ rot
    v = v @ rot.T + np.asarray(translate_m, float)
    return v, np.asarray(m.faces, np.int64)


def first_words(exc: Exception) -> str:
    return (str(exc).strip().splitlines() or [type(exc).__name__])[0][:120]


def mesh_defects(vertices: np.ndarray, faces: np.ndarray, radius_m: float | None = None) -> list[str]:
    """Every defect of a closed container mesh, one line each naming the problem and a triangle.

    Checks: degenerate triangles (zero area), edges not shared by exactly two
    triangles (holes, non-manifold), neighbours wound inconsistently, normals
    pointing inward (negative volume), and, given a sphere radius, a cavity
    narrower than a sphere's diameter: along an axis of its bounding box, or
    anywhere (:func:`inscribed_radius_bounds`: the largest sphere that fits
    is provably smaller).
    """
    out = []
    tri = vertices[faces]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    area2 = np.linalg.norm(cross, axis=1)
    scale = float(np.ptp(vertices, axis=0).max()) if len(vertices) else 1.0
    bad = np.flatnonzero(area2 <= 1e-12 * scale * scale)
    if bad.size:
        out.append(f"degenerate triangle {bad[0]} (zero area; {bad.size} in all)")
    # directed edges: each must appear once, and its reverse once
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    owner = np.tile(np.arange(len(faces)), 3)
    und = np.sort(e, axis=1)
    _u, inv, counts = np.unique(und, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    if np.any(counts == 1):
        t = owner[np.flatnonzero(counts[inv] == 1)[0]]
        out.append(f"not watertight: triangle {t} has an edge no other triangle shares "
                   f"({int(np.sum(counts == 1))} open edges: a hole)")
    if np.any(counts > 2):
        t = owner[np.flatnonzero(counts[inv] > 2)[0]]
        out.append(f"non-manifold edge at triangle {t} (shared by more than two triangles)")
    _d, dcounts = np.unique(e, axis=0, return_counts=True)
    if np.any(dcounts > 1) and not np.any(counts > 2):
        dup = {tuple(r) for r in _d[dcounts > 1]}
        t = next(owner[k] for k in range(len(e)) if tuple(e[k]) in dup)
        out.append(f"inconsistent winding: triangle {t} is wound against a neighbour (a flipped normal)")
    if not out:
        vol = float(np.sum(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])))) / 6.0
        if vol <= 0:
            out.append("normals point inward: every triangle (from triangle 0) is wound clockwise seen from "
                       "outside (negative volume); flip the winding")
        elif radius_m is not None:
            lo, hi = vertices.min(axis=0), vertices.max(axis=0)
            if float(np.min(hi - lo)) < 2.0 * radius_m:
                ax = int(np.argmin(hi - lo))
                out.append(f"the mesh is {hi[ax] - lo[ax]:.4g} m across along {'xyz'[ax]}, less than a sphere's "
                           f"diameter {2 * radius_m:.4g} m (mesh units?)")
            else:
                for n in (8, 24, 48):      # coarse first: most cavities show a sphere's room at once
                    low, high = inscribed_radius_bounds(vertices, faces, n)
                    if low >= radius_m or high < radius_m:
                        break
                if high < radius_m:
                    out.append(f"the cavity is nowhere as wide as a sphere's diameter {2 * radius_m:.4g} m: the "
                               f"largest sphere that fits has a radius of at most {high:.4g} m")
    return out


def inscribed_radius_bounds(vertices: np.ndarray, faces: np.ndarray, n: int = 24) -> tuple[float, float]:
    """Bounds (m) on the radius of the largest sphere inside a closed outward-wound mesh.

    The signed distance is evaluated at the centres of cubic cells of side
    ``s`` (``n`` along the bounding box's longest side).  Its largest value is
    a lower bound; since the distance is 1-Lipschitz and every point of the
    box is within ``s sqrt(3) / 2`` of a centre, that plus ``s sqrt(3) / 2``
    (and at most half the box's smallest side) is an upper bound.  So a
    sphere of radius above the upper bound fits nowhere; between the bounds
    the grid cannot tell.
    """
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    s = float(np.max(hi - lo)) / n
    axes = [lo[d] + s * (np.arange(max(1, int(np.ceil((hi[d] - lo[d]) / s)))) + 0.5) for d in range(3)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    low = float(signed_distance(np.ascontiguousarray(pts), np.ascontiguousarray(vertices[faces])).max())
    return low, min(max(low, 0.0) + 0.5 * math.sqrt(3.0) * s, 0.5 * float(np.min(hi - lo)))


def mesh_volume_m3(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Enclosed volume of a closed outward-wound mesh, m^3 (divergence theorem)."""
    tri = vertices[faces]
    return float(np.sum(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])))) / 6.0


# ---------------------------------------------------------------- the kernel tables

def mesh_tables(vertices: np.ndarray, faces: np.ndarray, rmax_m: float, cavity: int = 0,
                skin_m: float = 0.0, tri_region: np.ndarray | None = None) -> MeshTables:
    """Kernel tables of a checked, outward-wound closed mesh for spheres of radius up to ``rmax_m``.

    ``skin_m`` is the Verlet skin of the time loop: the cells list the
    triangles within ``rmax_m + skin_m`` (the reach of a candidate list).
    ``tri_region`` (T,) gives each triangle's wall region (default: all 0,
    the container's own); a coplanar patch is one face feature only within
    one region, so a sphere crossing a flat seam between two regions takes
    the new region's wall law (its history carried, as across any feature).
    """
    v = np.ascontiguousarray(vertices, float)
    f = np.asarray(faces, np.int64)
    nt = len(f)
    region = np.zeros(nt, np.int64) if tri_region is None else np.asarray(tri_region, np.int64)
    if region.shape != (nt,):
        raise ValueError(f"tri_region has shape {region.shape}, the mesh has {nt} triangles")
    tri = v[f]
    n_out = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n_in = -n_out / np.linalg.norm(n_out, axis=1)[:, None]
    tri_f = np.zeros((nt, N_TF))
    tri_i = np.zeros((nt, N_TI), np.int64)
    tri_f[:, TF_P0:TF_P0 + 3] = tri[:, 0]
    tri_f[:, TF_N:TF_N + 3] = n_in
    # edges: slot (t, e) joins f[t, e] and f[t, (e + 1) % 3]
    edge_of = {}
    for t in range(nt):
        for e in range(3):
            a, b = int(f[t, e]), int(f[t, (e + 1) % 3])
            edge_of.setdefault((min(a, b), max(a, b)), []).append(t * 3 + e)
    vinc_lists = [[] for _ in range(len(v))]
    for (a, b), slots in edge_of.items():
        s0, s1 = sorted(slots)           # the owner is the lower triangle
        p = v[a]
        d = v[b] - v[a]
        L = float(np.linalg.norm(d))
        u = d / L
        ta, tb = s0 // 3, s1 // 3
        cosang = float(n_in[ta] @ n_in[tb])
        flat = cosang > FLAT_COS
        # the third vertex of the neighbour behind the owner's plane: a ridge seen from the cavity
        third_b = v[f[tb, (s1 % 3 + 2) % 3]]
        ridge = (not flat) and float((third_b - p) @ n_in[ta]) < 0.0
        for s in (s0, s1):
            t, e = s // 3, s % 3
            w = v[f[t, (e + 2) % 3]] - p
            m = w - (w @ u) * u
            m /= np.linalg.norm(m)
            if s == s1 and flat:
                m = -tri_f[s0 // 3, TF_E + 10 * (s0 % 3) + EF_M:TF_E + 10 * (s0 % 3) + EF_M + 3]
            c = TF_E + 10 * e
            tri_f[t, c + EF_P:c + EF_P + 3] = p
            tri_f[t, c + EF_U:c + EF_U + 3] = u
            tri_f[t, c + EF_M:c + EF_M + 3] = m
            tri_f[t, c + EF_L] = L
            tri_i[t, 3 * e] = 1 if s == s0 else 0
            tri_i[t, 3 * e + 1] = s1 if s == s0 else s0
            tri_i[t, 3 * e + 2] = 1 if ridge else 0
        vinc_lists[a].append((s0, 0))
        vinc_lists[b].append((s0, 1))
    # vertices: owner = lowest incident triangle; active where a ridge meets
    vert_owner = np.full(len(v), nt, np.int64)
    for t in range(nt):
        for k in range(3):
            vert_owner[f[t, k]] = min(vert_owner[f[t, k]], t)
    vert_active = np.zeros(len(v), bool)
    for vid, lst in enumerate(vinc_lists):
        vert_active[vid] = any(tri_i[s // 3, 3 * (s % 3) + 2] for s, _end in lst)
    for t in range(nt):
        for k in range(3):
            vid = f[t, k]
            tri_i[t, TI_VERT + 3 * k] = vid
            tri_i[t, TI_VERT + 3 * k + 1] = 1 if (vert_owner[vid] == t and vert_active[vid]) else 0
    # faces: the plane of a coplanar patch (joined across flat edges) is one feature, kept across its seams
    group = np.arange(nt)

    def root(a):
        while group[a] != a:
            group[a] = group[group[a]]
            a = group[a]
        return a

    for t in range(nt):
        for e in range(3):
            nb = tri_i[t, 3 * e + 1] // 3
            if float(n_in[t] @ n_in[nb]) > FLAT_COS and region[t] == region[nb]:
                ra, rb = root(t), root(nb)
                group[max(ra, rb)] = min(ra, rb)
    tri_i[:, TI_PLANE] = [root(t) for t in range(nt)]
    vinc_start = np.zeros(len(v) + 1, np.int64)
    vinc_start[1:] = np.cumsum([len(lst) for lst in vinc_lists])
    vinc = np.asarray([pair for lst in vinc_lists for pair in lst], np.int64).reshape(-1, 2)
    grid_f, grid_d, cell_start, cell_tri = bin_triangles(tri, rmax_m, rmax_m + skin_m)
    tri_v = np.ascontiguousarray(tri)
    # the region of each feature id: faces (their patch's lowest triangle) and edges by triangle, vertices by
    # their lowest triangle
    feat_region = np.zeros(4 * nt + len(v), np.int64)
    feat_region[:nt] = region
    feat_region[nt:4 * nt] = np.repeat(region, 3)
    has = vert_owner < nt
    feat_region[4 * nt:][has] = region[vert_owner[has]]
    return MeshTables(int(cavity), tri_f, tri_i, v, vinc_start, vinc, grid_f, grid_d, cell_start, cell_tri, tri_v,
                      region, feat_region)


def bin_triangles(tri: np.ndarray, rmax_m: float, reach_m: float | None = None, max_cells: int = 2_000_000):
    """Cell grid over the triangles' bounding box: each cell lists the triangles within ``reach_m`` of it.

    The cells are cubes of side ``2 rmax_m`` (grown while there would be more
    than ``max_cells``).  A triangle is listed in a cell when its exact
    distance to the cell's centre is below the reach plus the cell's half
    diagonal (and a rounding margin): a superset of the triangles within the
    reach of some point of the cell, without the cells that only a long
    slanted triangle's bounding box touches.  Each list is in increasing
    triangle order.

    Returns
    -------
    grid_f : ndarray (5,)
        Origin (3), cell side and reach, m.
    grid_d : ndarray (3,) int64
    cell_start, cell_tri : ndarray (C + 1,), (K,) int64
    """
    reach = float(rmax_m if reach_m is None else reach_m)
    lo = tri.min(axis=(0, 1))
    hi = tri.max(axis=(0, 1))
    h = max(2.0 * rmax_m, 1e-9)
    while True:
        dims = np.maximum(1, np.ceil((hi - lo) / h).astype(np.int64))
        if int(np.prod(dims)) <= max_cells:
            break
        h *= 1.5
    pad = reach * (1.0 + 1e-6) + 1e-9 * float(np.max(hi - lo))
    tlo = np.clip(np.floor((tri.min(axis=1) - pad - lo) / h).astype(np.int64), 0, dims - 1)
    thi = np.clip(np.floor((tri.max(axis=1) + pad - lo) / h).astype(np.int64), 0, dims - 1)
    tv = np.ascontiguousarray(tri, dtype=np.float64)
    count = np.zeros(int(np.prod(dims)) + 1, np.int64)
    _bin_pass(tv, lo, h, dims, tlo, thi, pad + 0.5 * math.sqrt(3.0) * h, count, count, False)
    cell_start = np.cumsum(count)
    cell_tri = np.zeros(int(cell_start[-1]), np.int64)
    fill = cell_start.copy()
    _bin_pass(tv, lo, h, dims, tlo, thi, pad + 0.5 * math.sqrt(3.0) * h, fill, cell_tri, True)
    return np.r_[lo, h, reach], dims, cell_start, cell_tri


@njit(cache=True)
def _bin_pass(tv, lo, h, dims, tlo, thi, cut, fill, cell_tri, write):
    """Count (``write`` False: ``fill[cell + 1] += 1``) or write (``cell_tri[fill[cell]]``) the cell lists."""
    cut2 = cut * cut
    for t in range(tv.shape[0]):
        for a in range(tlo[t, 0], thi[t, 0] + 1):
            for b in range(tlo[t, 1], thi[t, 1] + 1):
                for c in range(tlo[t, 2], thi[t, 2] + 1):
                    d2 = _closest_on_triangle(lo[0] + (a + 0.5) * h, lo[1] + (b + 0.5) * h, lo[2] + (c + 0.5) * h,
                                              tv[t, 0], tv[t, 1], tv[t, 2])
                    if d2 >= cut2:
                        continue
                    cell = (a * dims[1] + b) * dims[2] + c
                    if write:
                        cell_tri[fill[cell]] = t
                        fill[cell] += 1
                    else:
                        fill[cell + 1] += 1


# ---------------------------------------------------------------- the contact (compiled)

@njit(cache=True)
def _inside(tri_f, s, lx, ly, lz, tol):
    """Whether a point is on the triangle's side of edge slot s, or within ``tol`` (m) outside it."""
    t = s // 3
    c = TF_E + 10 * (s % 3)
    sv = ((lx - tri_f[t, c]) * tri_f[t, c + EF_M] + (ly - tri_f[t, c + 1]) * tri_f[t, c + EF_M + 1]
          + (lz - tri_f[t, c + 2]) * tri_f[t, c + EF_M + 2])
    return sv > -tol


@njit(cache=True)
def _along(tri_f, s, lx, ly, lz):
    """Position of a point's projection along edge slot s from its canonical start, m."""
    t = s // 3
    c = TF_E + 10 * (s % 3)
    return ((lx - tri_f[t, c]) * tri_f[t, c + EF_U] + (ly - tri_f[t, c + 1]) * tri_f[t, c + EF_U + 1]
            + (lz - tri_f[t, c + 2]) * tri_f[t, c + EF_U + 2])


@njit(cache=True)
def _cell_of(lx, ly, lz, grid_f, grid_d):
    """The grid cell of a point (clamped to the grid)."""
    h = grid_f[3]
    cx = min(max(int(math.floor((lx - grid_f[0]) / h)), 0), grid_d[0] - 1)
    cy = min(max(int(math.floor((ly - grid_f[1]) / h)), 0), grid_d[1] - 1)
    cz = min(max(int(math.floor((lz - grid_f[2]) / h)), 0), grid_d[2] - 1)
    return (cx * grid_d[1] + cy) * grid_d[2] + cz


@njit(cache=True)
def mesh_contacts(lx, ly, lz, r, tri_f, tri_i, vert_x, vinc_start, vinc, grid_f, grid_d, cell_start, cell_tri,
                  out):
    """The contacts of a sphere with a mesh: one per touched feature (face, ridge edge, ridge vertex).

    Scans every triangle of the centre's cell (:func:`contacts_among` does the work).

    Parameters
    ----------
    lx, ly, lz : float
        Sphere centre, m, container frame.
    r : float
        Sphere radius, m (at most the reach of the grid, ``grid_f[4]``).
    tri_f ... cell_tri : the :class:`MeshTables` arrays.
    out : ndarray (k, 5)
        Filled with (overlap m, unit normal from the wall to the centre (3), feature id) per contact;
        feature ids are the face's coplanar patch (its lowest triangle), T + edge slot (edge, the
        owner's slot), 4 T + vertex (vertex).

    Returns
    -------
    int
        Number of contacts written (at most ``k``).  A face contact is found
        while the centre is within r of the triangle's plane on either side,
        so a centre just through the wall shows as an overlap above r.
    """
    cell = _cell_of(lx, ly, lz, grid_f, grid_d)
    return contacts_among(lx, ly, lz, r, tri_f, tri_i, vert_x, vinc_start, vinc, SEAM_TOL * grid_f[3], cell_tri,
                          cell_start[cell], cell_start[cell + 1], out)


@njit(cache=True)
def mesh_candidates(lx, ly, lz, cut, tri_i, vert_x, grid_f, grid_d, cell_start, cell_tri, row):
    """A sphere's candidate list: the triangles of its cell closer than ``cut`` (m) to the centre.

    ``cut`` is r + skin, at most the grid's reach.  The triangles are written
    to ``row`` (at least as long as the cell's list) in the cell's order;
    returns their number.
    """
    cell = _cell_of(lx, ly, lz, grid_f, grid_d)
    cut2 = cut * cut
    k = 0
    for q in range(cell_start[cell], cell_start[cell + 1]):
        t = cell_tri[q]
        d2 = _closest_on_triangle(lx, ly, lz, vert_x[tri_i[t, TI_VERT]], vert_x[tri_i[t, TI_VERT + 3]],
                                  vert_x[tri_i[t, TI_VERT + 6]])
        if d2 < cut2:
            row[k] = t
            k += 1
    return k


@njit(cache=True, inline="always")
def contacts_among(lx, ly, lz, r, tri_f, tri_i, vert_x, vinc_start, vinc, tol, tris, q0, q1, out):
    """The contacts of a sphere with the triangles ``tris[q0:q1]`` (see :func:`mesh_contacts`).

    ``tol`` (m) is the seam tolerance, ``SEAM_TOL`` times the grid's cell
    side.  Given any list in increasing triangle order that holds every
    triangle the sphere touches, the contacts are bitwise the same.
    """
    nt = tri_f.shape[0]
    found = 0
    cap = out.shape[0]
    reject = r * (1.0 + 1e-9)
    for q in range(q0, q1):
        t = tris[q]
        # every point of the triangle is at least |g| from the centre: a plane farther than r (and a rounding
        # margin) leaves no face, edge or vertex of this triangle in contact
        g0 = ((lx - tri_f[t, 0]) * tri_f[t, TF_N] + (ly - tri_f[t, 1]) * tri_f[t, TF_N + 1]
              + (lz - tri_f[t, 2]) * tri_f[t, TF_N + 2])
        if not abs(g0) < reject:
            continue
        in0 = _inside(tri_f, 3 * t, lx, ly, lz, tol)
        in1 = _inside(tri_f, 3 * t + 1, lx, ly, lz, tol)
        in2 = _inside(tri_f, 3 * t + 2, lx, ly, lz, tol)
        if in0 and in1 and in2:
            nx, ny, nz = tri_f[t, TF_N], tri_f[t, TF_N + 1], tri_f[t, TF_N + 2]
            g = (lx - tri_f[t, 0]) * nx + (ly - tri_f[t, 1]) * ny + (lz - tri_f[t, 2]) * nz
            dup = False        # the same plane, found through a coplanar neighbour at a seam
            for p in range(found):
                if (out[p, 4] < nt and out[p, 1] * nx + out[p, 2] * ny + out[p, 3] * nz > FLAT_COS
                        and abs(out[p, 0] - (r - g)) <= tol):
                    dup = True
            if -r < g < r and found < cap and not dup:
                out[found, 0] = r - g
                out[found, 1] = nx
                out[found, 2] = ny
                out[found, 3] = nz
                out[found, 4] = tri_i[t, TI_PLANE]
                found += 1
            continue
        for e in range(3):
            if tri_i[t, 3 * e] != 1 or tri_i[t, 3 * e + 2] != 1:
                continue                              # not the owner, or not a ridge
            inside = in0 if e == 0 else (in1 if e == 1 else in2)
            if inside or _inside(tri_f, tri_i[t, 3 * e + 1], lx, ly, lz, tol):
                continue
            lam = _along(tri_f, 3 * t + e, lx, ly, lz)
            c = TF_E + 10 * e
            if not (0.0 < lam < tri_f[t, c + EF_L]):
                continue
            dx = lx - (tri_f[t, c] + lam * tri_f[t, c + EF_U])
            dy = ly - (tri_f[t, c + 1] + lam * tri_f[t, c + EF_U + 1])
            dz = lz - (tri_f[t, c + 2] + lam * tri_f[t, c + EF_U + 2])
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            if 0.0 < d < r and found < cap:
                out[found, 0] = r - d
                out[found, 1] = dx / d
                out[found, 2] = dy / d
                out[found, 3] = dz / d
                out[found, 4] = nt + 3 * t + e
                found += 1
        for k in range(3):
            if tri_i[t, TI_VERT + 3 * k + 1] != 1:
                continue                              # not the owner, or not where a ridge meets
            vid = tri_i[t, TI_VERT + 3 * k]
            dx = lx - vert_x[vid, 0]
            dy = ly - vert_x[vid, 1]
            dz = lz - vert_x[vid, 2]
            d = math.sqrt(dx * dx + dy * dy + dz * dz)
            if not (0.0 < d < r):
                continue
            behind = True
            for p in range(vinc_start[vid], vinc_start[vid + 1]):
                s = vinc[p, 0]
                lam = _along(tri_f, s, lx, ly, lz)
                if vinc[p, 1] == 0:
                    if lam > 0.0:
                        behind = False
                        break
                elif lam < tri_f[s // 3, TF_E + 10 * (s % 3) + EF_L]:
                    behind = False
                    break
            if behind and found < cap:
                out[found, 0] = r - d
                out[found, 1] = dx / d
                out[found, 2] = dy / d
                out[found, 3] = dz / d
                out[found, 4] = 4 * nt + vid
                found += 1
    return found


@njit(cache=True, inline="always")
def mesh_assign(i, nf, found, feat, nrm, won, base, slot_out):
    """Give sphere i's mesh contacts of this step their history slots.

    Parameters
    ----------
    i : int
        The sphere.
    nf : int
        Number of contacts in ``found[i]`` (from :func:`mesh_contacts`).
    found : ndarray (n, MESH_SLOTS, 5)
    feat : ndarray (n, MESH_SLOTS) int64
        Feature of each slot at the last step (-1: free); updated.
    nrm : ndarray (n, MESH_SLOTS, 3)
        Normal of each slot at the last step (container frame); updated.
    won : ndarray uint8
        Wall contact flags; the slot s of sphere i is ``won[base + s]``.
    slot_out : ndarray (n, MESH_SLOTS, 4)
        Written: per slot, overlap (> 0 a contact; 0 a contact that ended,
        to be released; -1 none) and the container-frame normal.

    A contact keeps the slot of its feature; a contact on a new feature
    takes the slot of a contact that ended in this step with the closest
    normal, if within 60 degrees (history carried to the next triangle),
    else a free slot.
    """
    ns = feat.shape[1]
    taken = 0          # bit s: slot s has a contact this step
    placed = 0         # bit c: found contact c has a slot
    for c in range(nf):
        f = int(found[i, c, 4])
        for s in range(ns):
            if feat[i, s] == f and won[base + s] == 1 and not (taken >> s) & 1:
                taken |= 1 << s
                placed |= 1 << c
                slot_out[i, s, 0] = found[i, c, 0]
                for d in range(3):
                    slot_out[i, s, 1 + d] = found[i, c, 1 + d]
                break
    for c in range(nf):
        if (placed >> c) & 1:
            continue
        best = -1
        best_cos = 0.5
        for s in range(ns):
            if (taken >> s) & 1 or won[base + s] == 0:
                continue
            cs = found[i, c, 1] * nrm[i, s, 0] + found[i, c, 2] * nrm[i, s, 1] + found[i, c, 3] * nrm[i, s, 2]
            if cs > best_cos:
                best_cos = cs
                best = s
        if best < 0:
            for s in range(ns):
                if not (taken >> s) & 1 and won[base + s] == 0:
                    best = s
                    break
        if best < 0:
            continue                               # more contacts than slots: not expected
        taken |= 1 << best
        placed |= 1 << c
        feat[i, best] = int(found[i, c, 4])
        slot_out[i, best, 0] = found[i, c, 0]
        for d in range(3):
            slot_out[i, best, 1 + d] = found[i, c, 1 + d]
    for s in range(ns):
        if (taken >> s) & 1:
            for d in range(3):
                nrm[i, s, d] = slot_out[i, s, 1 + d]
        elif won[base + s] == 1:
            slot_out[i, s, 0] = 0.0                # ended: released with its last normal
            for d in range(3):
                slot_out[i, s, 1 + d] = nrm[i, s, d]
            feat[i, s] = -1
        else:
            slot_out[i, s, 0] = -1.0
            feat[i, s] = -1


# ---------------------------------------------------------------- signed distance (filling, checks)

@njit(cache=True)
def _closest_on_triangle(px, py, pz, a, b, c):
    """Squared distance from a point to a triangle (Ericson, Real-Time Collision Detection, 5.1.5)."""
    abx, aby, abz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    acx, acy, acz = c[0] - a[0], c[1] - a[1], c[2] - a[2]
    apx, apy, apz = px - a[0], py - a[1], pz - a[2]
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        return apx * apx + apy * apy + apz * apz
    bpx, bpy, bpz = px - b[0], py - b[1], pz - b[2]
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    if d3 >= 0.0 and d4 <= d3:
        return bpx * bpx + bpy * bpy + bpz * bpz
    vc = d1 * d4 - d3 * d2
    if vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        v = d1 / (d1 - d3)
        qx, qy, qz = a[0] + v * abx, a[1] + v * aby, a[2] + v * abz
        return (px - qx) ** 2 + (py - qy) ** 2 + (pz - qz) ** 2
    cpx, cpy, cpz = px - c[0], py - c[1], pz - c[2]
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    if d6 >= 0.0 and d5 <= d6:
        return cpx * cpx + cpy * cpy + cpz * cpz
    vb = d5 * d2 - d1 * d6
    if vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        w = d2 / (d2 - d6)
        qx, qy, qz = a[0] + w * acx, a[1] + w * acy, a[2] + w * acz
        return (px - qx) ** 2 + (py - qy) ** 2 + (pz - qz) ** 2
    va = d3 * d6 - d5 * d4
    if va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        qx, qy, qz = b[0] + w * (c[0] - b[0]), b[1] + w * (c[1] - b[1]), b[2] + w * (c[2] - b[2])
        return (px - qx) ** 2 + (py - qy) ** 2 + (pz - qz) ** 2
    den = 1.0 / (va + vb + vc)
    v = vb * den
    w = vc * den
    qx, qy, qz = a[0] + abx * v + acx * w, a[1] + aby * v + acy * w, a[2] + abz * v + acz * w
    return (px - qx) ** 2 + (py - qy) ** 2 + (pz - qz) ** 2


@njit(cache=True)
def signed_distance(points, tri_v):
    """Distance from each point to the mesh, m, positive inside; shape (n,).

    The sign is the generalized winding number (sum of the triangles' solid
    angles, van Oosterom & Strackee 1983), exact for a closed outward-wound mesh.
    """
    n = points.shape[0]
    nt = tri_v.shape[0]
    out = np.empty(n)
    box_lo = np.empty((nt, 3))      # each triangle's bounding box: the exact distance only where it can win
    box_hi = np.empty((nt, 3))
    for t in range(nt):
        for d in range(3):
            box_lo[t, d] = min(tri_v[t, 0, d], tri_v[t, 1, d], tri_v[t, 2, d])
            box_hi[t, d] = max(tri_v[t, 0, d], tri_v[t, 1, d], tri_v[t, 2, d])
    for i in range(n):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        best = 1e300
        wind = 0.0
        for t in range(nt):
            gx = max(box_lo[t, 0] - px, 0.0, px - box_hi[t, 0])
            gy = max(box_lo[t, 1] - py, 0.0, py - box_hi[t, 1])
            gz = max(box_lo[t, 2] - pz, 0.0, pz - box_hi[t, 2])
            if gx * gx + gy * gy + gz * gz < best:
                d2 = _closest_on_triangle(px, py, pz, tri_v[t, 0], tri_v[t, 1], tri_v[t, 2])
                if d2 < best:
                    best = d2
            ax, ay, az = tri_v[t, 0, 0] - px, tri_v[t, 0, 1] - py, tri_v[t, 0, 2] - pz
            bx, by, bz = tri_v[t, 1, 0] - px, tri_v[t, 1, 1] - py, tri_v[t, 1, 2] - pz
            cx, cy, cz = tri_v[t, 2, 0] - px, tri_v[t, 2, 1] - py, tri_v[t, 2, 2] - pz
            la = math.sqrt(ax * ax + ay * ay + az * az)
            lb = math.sqrt(bx * bx + by * by + bz * bz)
            lc = math.sqrt(cx * cx + cy * cy + cz * cz)
            det = ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
            den = (la * lb * lc + (ax * bx + ay * by + az * bz) * lc + (bx * cx + by * cy + bz * cz) * la
                   + (cx * ax + cy * ay + cz * az) * lb)
            wind += 2.0 * math.atan2(det, den)
        d = math.sqrt(best)
        out[i] = d if wind > 2.0 * math.pi else -d
    return out


def voxel_surface(occupied: np.ndarray, h_m: float, origin_m=(0.0, 0.0, 0.0)):
    """The outward-wound surface of a union of cubic cells (test and validation geometry).

    Every face of an occupied cell that borders an empty one becomes two
    triangles, so flat walls come tessellated (a square per cell, split on a
    diagonal) and re-entrant corners give ridge edges and vertices.

    Parameters
    ----------
    occupied : ndarray (nx, ny, nz) bool
    h_m : float
        Cell side, m.
    origin_m : (3,) floats
        Low corner of cell (0, 0, 0), m.

    Returns
    -------
    vertices : ndarray (nv, 3), m
    faces : ndarray (nt, 3) int64
    """
    occ = np.pad(np.asarray(occupied, bool), 1)
    index: dict = {}
    verts: list = []
    faces: list = []

    def vid(p):
        if p not in index:
            index[p] = len(verts)
            verts.append(p)
        return index[p]

    for ax in range(3):
        e = np.zeros(3, int)
        e[ax] = 1
        a1, a2 = (ax + 1) % 3, (ax + 2) % 3
        for c in zip(*np.nonzero(occ)):
            for sgn in (1, -1):
                nb = tuple(np.asarray(c) + sgn * e)
                if occ[nb]:
                    continue
                base = np.asarray(c) - 1 + (e if sgn > 0 else 0)
                u = np.zeros(3, int)
                u[a1] = 1
                w = np.zeros(3, int)
                w[a2] = 1
                q = [tuple(base), tuple(base + u), tuple(base + u + w), tuple(base + w)]
                ids = [vid(p) for p in q]
                if sgn < 0:
                    ids = ids[::-1]
                faces.append((ids[0], ids[1], ids[2]))
                faces.append((ids[0], ids[2], ids[3]))
    v = np.asarray(verts, float) * h_m + np.asarray(origin_m, float)
    return v, np.asarray(faces, np.int64)
