"""Structures a damper is attached to: SDOF rig, taut string, beam, user matrices.

Every structure is a linear system ``M u'' + C u' + K u = f(t)`` (SI units,
one transverse displacement per node; beams add one rotation per node) with
a named attachment DOF that the damper's container follows, along the
damper's excitation axis.  The coupled loop integrates the structure in modal
coordinates (:func:`modal_model`): the container's own mass is added to M at
the attachment DOF, ``K phi = w^2 M phi`` is solved once (mass-normalised
modes), and each retained mode obeys ``q'' + 2 zeta w q' + w^2 q = phi^T f``,
stepped by the same velocity-Verlet scheme and time step as the spheres.
Modes with ``w dt > 0.5`` (far above anything a damper excites) are dropped,
so the explicit step stays stable and accurate; the summary reports how many
were kept.

Builders:

* :func:`sdof` - mass, spring, viscous damping (the seed 004 rig: 5 N/mm).
* :func:`taut_string` - pinned taut cable of linear elements with consistent
  mass: ``f_i = (i / 2L) sqrt(T / mu)`` (seed 001 eq. 12); optional bending
  stiffness (Hermite beam elements plus the tension's geometric stiffness).
* :func:`beam` - Euler-Bernoulli Hermite elements, tube section from outer
  diameter and wall thickness, cantilever or pinned (the seed 003 pipe).
* :func:`from_matrices` - M, K (and C, or Rayleigh coefficients) from ``.npz``
  or MatrixMarket files; C enters as modal damping ``phi_k^T C phi_k / (2 w_k)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import linalg


class StructureError(ValueError):
    """A structure that cannot be built or coupled (one-line message naming the key)."""


@dataclass
class Structure:
    """A linear structure.

    Attributes
    ----------
    name : str
    mass : ndarray (n, n), kg (or kg m^2 for rotations)
    stiffness : ndarray (n, n), N/m
    damping_ratio : float
        Modal damping ratio applied to every mode (inherent damping).
    attach_dof : int
        DOF the damper is fixed to.
    node_x_m : ndarray (n_nodes,)
        Positions of the nodes along the structure, m (for output).
    node_dof : ndarray (n_nodes,) int
        Translational DOF of each node, -1 at a support.
    base_influence : ndarray (n,)
        Displacement of each DOF for a unit rigid motion of the supports.
    """

    name: str
    mass: np.ndarray
    stiffness: np.ndarray
    damping_ratio: float
    attach_dof: int
    node_x_m: np.ndarray
    node_dof: np.ndarray
    base_influence: np.ndarray
    rayleigh: tuple | None = None
    info: dict = field(default_factory=dict)
    damping: np.ndarray | None = None

    @property
    def n_dof(self) -> int:
        return self.mass.shape[0]

    def dof_at(self, x_m: float) -> int:
        """Translational DOF of the node nearest to ``x_m``."""
        live = np.flatnonzero(self.node_dof >= 0)
        k = live[np.argmin(np.abs(self.node_x_m[live] - x_m))]
        return int(self.node_dof[k])

    def natural_frequencies_hz(self, added_mass_kg: float = 0.0, count: int = 5) -> np.ndarray:
        """Lowest natural frequencies with an extra mass at the attachment DOF, Hz."""
        m = self.mass.copy()
        m[self.attach_dof, self.attach_dof] += added_mass_kg
        w2 = linalg.eigh(self.stiffness, m, eigvals_only=True)
        return np.sqrt(np.maximum(w2[:count], 0.0)) / (2 * math.pi)


def _check_pd(name, m, k):
    if m.ndim != 2 or m.shape[0] != m.shape[1] or k.shape != m.shape:
        raise StructureError(f"{name}: M and K must be square matrices of the same shape "
                             f"(got {m.shape} and {k.shape})")
    for label, a in (("M", m), ("K", k)):
        if not np.allclose(a, a.T, rtol=1e-10, atol=1e-12 * np.abs(a).max()):
            raise StructureError(f"{name}: {label} is not symmetric")
    if np.linalg.eigvalsh(m).min() <= 0:
        raise StructureError(f"{name}: M is not positive definite")
    if np.linalg.eigvalsh(k).min() <= -1e-9 * np.abs(k).max():
        raise StructureError(f"{name}: K is not positive (semi-)definite")


def sdof(mass_kg: float, stiffness_n_m: float, damping_ratio: float = 0.0) -> Structure:
    """Single-degree-of-freedom oscillator; the damper sits on the mass."""
    return Structure("sdof", np.array([[mass_kg]]), np.array([[stiffness_n_m]]), damping_ratio, 0,
                     np.array([0.0]), np.array([0]), np.ones(1))


def _assemble(n_nodes, dof_per_node, elements, fixed):
    nd = n_nodes * dof_per_node
    big_m = np.zeros((nd, nd))
    big_k = np.zeros((nd, nd))
    for dofs, me, ke in elements:
        big_m[np.ix_(dofs, dofs)] += me
        big_k[np.ix_(dofs, dofs)] += ke
    keep = np.setdiff1d(np.arange(nd), fixed)
    return big_m[np.ix_(keep, keep)], big_k[np.ix_(keep, keep)], keep


def _hermite(h, ei, rho_a, tension=0.0):
    """Euler-Bernoulli element (w1, th1, w2, th2): stiffness, geometric stiffness, consistent mass."""
    k = ei / h ** 3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                                [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])
    kg = tension / (30 * h) * np.array([[36, 3 * h, -36, 3 * h], [3 * h, 4 * h * h, -3 * h, -h * h],
                                        [-36, -3 * h, 36, -3 * h], [3 * h, -h * h, -3 * h, 4 * h * h]])
    m = rho_a * h / 420 * np.array([[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                                    [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
    return k + kg, m


def taut_string(length_m: float, tension_n: float, mass_per_length_kg_m: float, n_elements: int = 100,
                attach_x_m: float | None = None, bending_stiffness_n_m2: float = 0.0,
                damping_ratio: float = 0.0) -> Structure:
    """Taut string (stay cable) pinned at both ends, transverse motion."""
    if n_elements < 2:
        raise StructureError("structure.n_elements: need at least 2 elements")
    h = length_m / n_elements
    x = np.linspace(0.0, length_m, n_elements + 1)
    if bending_stiffness_n_m2 > 0:
        els = []
        for e in range(n_elements):
            k, m = _hermite(h, bending_stiffness_n_m2, mass_per_length_kg_m, tension_n)
            els.append((np.arange(2 * e, 2 * e + 4), m, k))
        fixed = np.array([0, 2 * n_elements])
        big_m, big_k, keep = _assemble(n_elements + 1, 2, els, fixed)
        node_dof = np.array([int(np.flatnonzero(keep == 2 * i)[0]) if 2 * i in keep else -1
                             for i in range(n_elements + 1)])
        infl = np.array([1.0 if (d % 2 == 0) else 0.0 for d in keep])
    else:
        ke = tension_n / h * np.array([[1.0, -1.0], [-1.0, 1.0]])
        me = mass_per_length_kg_m * h / 6 * np.array([[2.0, 1.0], [1.0, 2.0]])
        els = [(np.array([e, e + 1]), me, ke) for e in range(n_elements)]
        big_m, big_k, keep = _assemble(n_elements + 1, 1, els, np.array([0, n_elements]))
        node_dof = np.r_[-1, np.arange(n_elements - 1), -1]
        infl = np.ones(keep.size)
    s = Structure("taut_string", big_m, big_k, damping_ratio, 0, x, node_dof, infl,
                  info={"string_frequencies_hz": [(i / (2 * length_m)) * math.sqrt(tension_n / mass_per_length_kg_m)
                                                  for i in (1, 2, 3)]})
    s.attach_dof = s.dof_at(length_m / 2 if attach_x_m is None else attach_x_m)
    return s


def tube_section(outer_diameter_m: float, wall_m: float) -> tuple[float, float]:
    """Area (m^2) and second moment of area (m^4) of a tube."""
    ro, ri = outer_diameter_m / 2, outer_diameter_m / 2 - wall_m
    if ri < 0:
        raise StructureError("structure.wall_m: the wall is thicker than the radius")
    return math.pi * (ro ** 2 - ri ** 2), math.pi / 4 * (ro ** 4 - ri ** 4)


def beam(length_m: float, youngs_modulus_pa: float, density_kg_m3: float, outer_diameter_m: float,
         wall_m: float, n_elements: int = 20, support: str = "cantilever", attach_x_m: float | None = None,
         damping_ratio: float = 0.0) -> Structure:
    """Euler-Bernoulli beam of a tube section, cantilever (clamped at x = 0) or pinned-pinned."""
    area, inertia = tube_section(outer_diameter_m, wall_m)
    h = length_m / n_elements
    els = []
    for e in range(n_elements):
        k, m = _hermite(h, youngs_modulus_pa * inertia, density_kg_m3 * area)
        els.append((np.arange(2 * e, 2 * e + 4), m, k))
    if support == "cantilever":
        fixed = np.array([0, 1])
    elif support == "pinned":
        fixed = np.array([0, 2 * n_elements])
    else:
        raise StructureError(f"structure.support: {support!r} is not cantilever or pinned")
    big_m, big_k, keep = _assemble(n_elements + 1, 2, els, fixed)
    x = np.linspace(0.0, length_m, n_elements + 1)
    node_dof = np.array([int(np.flatnonzero(keep == 2 * i)[0]) if 2 * i in keep else -1
                         for i in range(n_elements + 1)])
    infl = np.array([1.0 if (d % 2 == 0) else 0.0 for d in keep])
    s = Structure(f"beam_{support}", big_m, big_k, damping_ratio, 0, x, node_dof, infl,
                  info={"area_m2": area, "second_moment_m4": inertia})
    s.attach_dof = s.dof_at(length_m if attach_x_m is None else attach_x_m)
    return s


def from_matrices(path: Path, attach_dof: int, damping_ratio: float = 0.0, rayleigh=None) -> Structure:
    """M, K (and optionally C) from a ``.npz`` (arrays ``M``, ``K``, ``C``) or a folder/prefix of
    MatrixMarket files ``<stem>_M.mtx``, ``<stem>_K.mtx``."""
    path = Path(path)
    if path.suffix == ".npz":
        if not path.exists():
            raise StructureError(f"structure.matrices: file {str(path)!r} not found")
        d = np.load(path)
        if "M" not in d or "K" not in d:
            raise StructureError("structure.matrices: the .npz needs arrays M and K")
        m, k = np.asarray(d["M"], float), np.asarray(d["K"], float)
        c = np.asarray(d["C"], float) if "C" in d else None
    else:
        from scipy.io import mmread
        pm, pk = path.with_name(path.stem + "_M.mtx"), path.with_name(path.stem + "_K.mtx")
        if not (pm.exists() and pk.exists()):
            raise StructureError(f"structure.matrices: {pm.name} and {pk.name} not found")
        def dense(a):
            return np.asarray(a.todense() if hasattr(a, "todense") else a, float)
        m, k = dense(mmread(pm)), dense(mmread(pk))
        pc = path.with_name(path.stem + "_C.mtx")
        c = dense(mmread(pc)) if pc.exists() else None
    _check_pd("structure.matrices", m, k)
    if not 0 <= attach_dof < m.shape[0]:
        raise StructureError(f"structure.attach_dof: DOF {attach_dof} does not exist "
                             f"(the matrices have {m.shape[0]})")
    if c is not None and c.shape != m.shape:
        raise StructureError(f"structure.matrices: C has shape {c.shape}, M has {m.shape}")
    n = m.shape[0]
    return Structure("matrices", m, k, damping_ratio, int(attach_dof), np.arange(n, dtype=float),
                     np.arange(n), np.ones(n), rayleigh, damping=c)


@dataclass
class ModalModel:
    """The structure in modal coordinates, as the compiled loop uses it.

    Attributes
    ----------
    omega_rad_s, zeta : ndarray (k,)
        Circular frequencies and damping ratios of the retained modes.
    phi_attach : ndarray (k,)
        Mode shapes at the attachment DOF (mass-normalised).
    phi_load : ndarray (k,)
        Modal participation of the load: ``phi^T f_unit`` (force at a DOF) or
        ``-phi^T M r`` (base acceleration).
    phi_out : ndarray (n_out, k)
        Mode shapes at the output DOFs.
    frequencies_hz : ndarray
        All natural frequencies of the structure with the container mass, Hz.
    dropped : int
        Modes dropped as too fast for the time step.
    """

    omega_rad_s: np.ndarray
    zeta: np.ndarray
    phi_attach: np.ndarray
    phi_load: np.ndarray
    phi_out: np.ndarray
    frequencies_hz: np.ndarray
    dropped: int
    shapes: np.ndarray


def modal_model(s: Structure, container_mass_kg: float, dt_s: float, load_dof: int | None,
                base_excitation: bool, out_dofs: list[int]) -> ModalModel:
    """Mass-normalised modes of the structure carrying the container, for time step ``dt_s``."""
    m = s.mass.copy()
    m[s.attach_dof, s.attach_dof] += container_mass_kg
    w2, phi = linalg.eigh(s.stiffness, m)
    w = np.sqrt(np.maximum(w2, 0.0))
    keep = w * dt_s <= 0.5
    if not keep[0]:
        raise StructureError(f"structure: its lowest mode ({w[0] / 2 / math.pi:.4g} Hz) is too fast for "
                             f"the DEM time step {dt_s:.3g} s (w dt > 0.5)")
    zeta = np.full(w.size, s.damping_ratio)
    if s.rayleigh is not None:
        a, b = s.rayleigh
        zeta = 0.5 * (a / np.maximum(w, 1e-300) + b * w)
    if s.damping is not None:
        # modal damping from C (its off-diagonal modal terms are neglected: exact for
        # proportional damping)
        zeta = np.einsum("ik,ij,jk->k", phi, s.damping, phi) / (2.0 * np.maximum(w, 1e-300))
    if base_excitation:
        load = -phi.T @ (m @ s.base_influence)
    elif load_dof is not None:
        load = phi[load_dof, :].copy()
    else:
        load = np.zeros(w.size)
    return ModalModel(w[keep], zeta[keep], phi[s.attach_dof, keep].copy(), load[keep],
                      phi[np.asarray(out_dofs, int)][:, keep].copy(), w / (2 * math.pi),
                      int((~keep).sum()), phi[:, keep])
