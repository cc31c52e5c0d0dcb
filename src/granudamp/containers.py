"""Rigid containers built from analytic wall primitives.

Every container is described in its own frame (the *container frame*), which
coincides with the world frame when the container is at rest at its initial
pose.  Cylindrical containers have their axis along the local x axis; angles
around it are measured in the y-z plane from +y towards +z.  A container holds
one or more *cavities*; each sphere belongs to one cavity and only touches that
cavity's walls and the spheres in the same cavity (the partitions between
cavities are solid).

A cavity is the intersection of the regions bounded by its primitives, so that
every edge between two primitives is a concave corner seen from inside and a
sphere-wall contact can be evaluated primitive by primitive, exactly:

``PLANE``     point p, unit normal a pointing into the cavity: gap ``(x - p).a - R``
``CYL_IN``    sphere inside a cylinder of radius r, axis through p along a
``CYL_OUT``   sphere outside a cylinder (the inner wall of an annulus)

Primitives are packed into plain arrays for the compiled kernels:
``prim_type`` (P,) int64, ``prim_data`` (P, 7) float64 = (p, a, r) and
``cavity_start`` (ncav + 1,) int64, the primitives of cavity k being
``cavity_start[k]:cavity_start[k+1]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import integrate

PLANE = 0
CYL_IN = 1
CYL_OUT = 2


@dataclass
class Cavity:
    """One closed cavity: its primitives, bounding box and volume.

    Attributes
    ----------
    primitives : list of (int, ndarray (7,))
        (type, data) pairs as described in the module docstring.
    lo, hi : ndarray (3,)
        Axis-aligned bounding box of the cavity, m, container frame.
    volume_m3 : float
        Exact volume of the cavity, m^3.
    """

    primitives: list
    lo: np.ndarray
    hi: np.ndarray
    volume_m3: float

    def gaps(self, points: np.ndarray) -> np.ndarray:
        """Distance from each point to each wall, m; shape (n, n_primitives).

        Positive inside the cavity.  Valid near the cavity (used for insertion
        and containment checks).
        """
        pts = np.atleast_2d(points)
        out = np.empty((pts.shape[0], len(self.primitives)))
        for k, (kind, d) in enumerate(self.primitives):
            p, a, r = d[:3], d[3:6], d[6]
            rel = pts - p
            if kind == PLANE:
                out[:, k] = rel @ a
            else:
                axial = rel @ a
                rho = np.linalg.norm(rel - axial[:, None] * a, axis=1)
                out[:, k] = (r - rho) if kind == CYL_IN else (rho - r)
        return out

    def clearance(self, points: np.ndarray) -> np.ndarray:
        """Smallest distance to any wall, m, shape (n,); negative outside."""
        return self.gaps(points).min(axis=1)


def _plane(point, normal) -> tuple:
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    return (PLANE, np.r_[np.asarray(point, float), n, 0.0])


def _cyl(kind, radius, point=(0.0, 0.0, 0.0), axis=(1.0, 0.0, 0.0)) -> tuple:
    return (kind, np.r_[np.asarray(point, float), np.asarray(axis, float), float(radius)])


@dataclass
class Container:
    """Base of all containers.  Subclasses fill :meth:`cavities`.

    ``mass_kg`` is the container's own mass (used by structures and by the
    mass filling ratio).
    """

    mass_kg: float = 0.0

    kind: str = field(default="", init=False)

    def cavities(self) -> list[Cavity]:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def volume_m3(self) -> float:
        """Total volume of all cavities, m^3."""
        return float(sum(c.volume_m3 for c in self.cavities()))


    def packed(self):
        """Return ``(prim_type, prim_data, cavity_start)`` arrays for the kernels."""
        cavs = self.cavities()
        types, data, start = [], [], [0]
        for c in cavs:
            for kind, d in c.primitives:
                types.append(kind)
                data.append(d)
            start.append(len(types))
        return (np.asarray(types, np.int64), np.asarray(data, np.float64).reshape(-1, 7),
                np.asarray(start, np.int64))


@dataclass
class Box(Container):
    """Rectangular box cavity centred on the origin, optionally divided.

    Parameters
    ----------
    size_m : (3,) floats
        Inner dimensions along x, y, z, m.
    compartments : (3,) ints
        Number of equal compartments along each axis (the floor-tile damper
        uses 1, 1, 1; a divided box e.g. 4, 1, 1).
    partition_thickness_m : float
        Thickness of each internal partition, m.
    """

    size_m: tuple = (0.5, 0.138, 0.022)
    compartments: tuple = (1, 1, 1)
    partition_thickness_m: float = 0.0

    def __post_init__(self):
        self.kind = "box"

    def _cells(self):
        size = np.asarray(self.size_m, float)
        nc = np.asarray(self.compartments, int)
        t = self.partition_thickness_m
        inner = (size - (nc - 1) * t) / nc
        for idx in np.ndindex(*nc):
            lo = -size / 2 + np.asarray(idx) * (inner + t)
            yield lo, lo + inner

    def cavities(self) -> list[Cavity]:
        out = []
        for lo, hi in self._cells():
            prims = []
            for ax in range(3):
                e = np.zeros(3)
                e[ax] = 1.0
                prims.append(_plane(lo, e))
                prims.append(_plane(hi, -e))
            out.append(Cavity(prims, lo.copy(), hi.copy(), float(np.prod(hi - lo))))
        return out



def _sector_area(r_in: float, r_out: float, span_rad: float, half_wall_m: float) -> float:
    """Area of an annular sector of angular span ``span_rad`` whose two radial
    sides are moved inwards by ``half_wall_m`` (half the radial wall), m^2.

    At radius r each side removes the angle ``asin(h / r)``, so the area is
    ``int_{r_in}^{r_out} (span - 2 asin(h/r)) r dr``.
    """
    if half_wall_m <= 0.0:
        return 0.5 * span_rad * (r_out ** 2 - r_in ** 2)
    val, _ = integrate.quad(lambda r: (span_rad - 2.0 * math.asin(min(1.0, half_wall_m / r))) * r,
                            r_in, r_out)
    return val


@dataclass
class Annulus(Container):
    """Annular ring cavity, or n equal sector cavities of an annulus.

    The axis is the local x axis, the cavity spans ``-L/2 <= x <= L/2`` and
    ``inner_diameter/2 <= r <= outer_diameter/2``.  With ``n_cavities = 1`` it
    is the rootless cable (ring) damper; with n >= 2 the annulus is divided by
    n radial walls of thickness ``radial_wall_m`` (the pipe clamp dampers of
    seeds 002 and 003).  Cavity k spans the angles
    ``first_angle + k 360/n ... first_angle + (k + 1) 360/n`` (degrees, from
    +y towards +z).
    """

    inner_diameter_m: float = 0.1
    outer_diameter_m: float = 0.188
    length_m: float = 0.4587
    n_cavities: int = 1
    radial_wall_m: float = 0.0
    first_angle_deg: float = 0.0

    def __post_init__(self):
        self.kind = "annulus" if self.n_cavities == 1 else "sector_clamp"

    def cavities(self) -> list[Cavity]:
        ri, ro, half = self.inner_diameter_m / 2, self.outer_diameter_m / 2, self.length_m / 2
        base = [_plane((-half, 0, 0), (1, 0, 0)), _plane((half, 0, 0), (-1, 0, 0)),
                _cyl(CYL_IN, ro), _cyl(CYL_OUT, ri)]
        n = int(self.n_cavities)
        if n == 1:
            vol = math.pi * (ro ** 2 - ri ** 2) * self.length_m
            return [Cavity(base, np.array([-half, -ro, -ro]), np.array([half, ro, ro]), vol)]
        span = 2 * math.pi / n
        h = self.radial_wall_m / 2
        area = _sector_area(ri, ro, span, h)
        out = []
        for k in range(n):
            t0 = math.radians(self.first_angle_deg) + k * span
            t1 = t0 + span
            # inward normals of the two radial sides (towards the sector's inside)
            n0 = np.array([0.0, -math.sin(t0), math.cos(t0)])
            n1 = np.array([0.0, math.sin(t1), -math.cos(t1)])
            prims = base + [_plane(h * n0, n0), _plane(h * n1, n1)]
            # bounding box of the sector in y-z, from sampled boundary points
            ang = np.linspace(t0, t1, 181)
            ys = np.r_[ro * np.cos(ang), ri * np.cos(ang)]
            zs = np.r_[ro * np.sin(ang), ri * np.sin(ang)]
            lo = np.array([-half, ys.min(), zs.min()])
            hi = np.array([half, ys.max(), zs.max()])
            out.append(Cavity(list(prims), lo, hi, area * self.length_m))
        return out



@dataclass
class Cylinder(Container):
    """Closed cylindrical cavity (the shaft damper of seed 004), axis local x."""

    diameter_m: float = 0.12
    length_m: float = 0.045

    def __post_init__(self):
        self.kind = "cylinder"

    def cavities(self) -> list[Cavity]:
        r, half = self.diameter_m / 2, self.length_m / 2
        prims = [_plane((-half, 0, 0), (1, 0, 0)), _plane((half, 0, 0), (-1, 0, 0)), _cyl(CYL_IN, r)]
        return [Cavity(prims, np.array([-half, -r, -r]), np.array([half, r, r]),
                       math.pi * r * r * self.length_m)]



def surface_mesh(container: Container, segments: int = 72):
    """Triangulated wall surface of every cavity, for VTK output.

    Returns
    -------
    vertices : ndarray (nv, 3), m, container frame
    triangles : ndarray (nt, 3) int64
    """
    verts: list = []
    tris: list = []

    def quad(a, b, c, d):
        k = len(verts)
        verts.extend([a, b, c, d])
        tris.extend([(k, k + 1, k + 2), (k, k + 2, k + 3)])

    if isinstance(container, Box):
        for lo, hi in container._cells():
            x0, y0, z0 = lo
            x1, y1, z1 = hi
            c = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
                 (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
            for f in ((0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (2, 3, 7, 6), (1, 2, 6, 5), (0, 4, 7, 3)):
                quad(*[c[i] for i in f])
    else:
        if isinstance(container, Cylinder):
            radii, half, n = [container.diameter_m / 2], container.length_m / 2, 1
            t0s = [0.0]
            span = 2 * math.pi
        else:
            radii = [container.outer_diameter_m / 2, container.inner_diameter_m / 2]
            half, n = container.length_m / 2, container.n_cavities
            span = 2 * math.pi / n
            t0s = [math.radians(container.first_angle_deg) + k * span for k in range(n)]
        m = max(4, int(segments / n))

        def at(x, r, a):
            return (x, r * math.cos(a), r * math.sin(a))

        r_in = radii[1] if len(radii) > 1 else 0.0
        r_out = radii[0]
        for t0 in t0s:
            ang = np.linspace(t0, t0 + span, m + 1)
            for r in radii:
                for a0, a1 in zip(ang[:-1], ang[1:]):
                    quad(at(-half, r, a0), at(half, r, a0), at(half, r, a1), at(-half, r, a1))
            for x in (-half, half):
                for a0, a1 in zip(ang[:-1], ang[1:]):
                    quad(at(x, r_in, a0), at(x, r_out, a0), at(x, r_out, a1), at(x, r_in, a1))
            if n > 1:
                for a in (t0, t0 + span):
                    quad(at(-half, r_in, a), at(half, r_in, a), at(half, r_out, a), at(-half, r_out, a))
    return np.asarray(verts, float).reshape(-1, 3), np.asarray(tris, np.int64).reshape(-1, 3)
