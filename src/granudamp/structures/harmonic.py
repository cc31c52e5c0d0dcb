"""Steady harmonic response of a linear structure carrying a damper known by its apparent mass.

The damper is the complex ratio of the force the particles exert on the
container to the container's acceleration at the drive frequency,
``M*(ω, X) = m_eq - i c_eq / ω`` ([Masmoudi2016]): the first-harmonic
equivalent mass and viscous damping of
:func:`granudamp.analysis.metrics.equivalent_mass_damping`, so that the
particles' force is ``-m_eq x'' - c_eq x'``.  It depends on the frequency ω
and on the amplitude X of the attachment degree of freedom a.

With the dynamic stiffness ``D(ω) = K - ω² M + i ω C`` of the structure
(the container's mass added at a), the bare response ``x0 = D⁻¹ f`` and the
receptance column ``h = D⁻¹ e_a``, the damper's force ``ω² M* x_a`` at a gives

    x_a = x0_a / (1 - ω² M*(ω, |x_a|) h_a),        x = x0 + ω² M* x_a h,

a scalar balance in the amplitude X = |x_a| that :func:`attachment_amplitudes`
solves for every root (several where the damper's M* makes the response
multi-valued, as a hardening spring does).  :func:`frequency_sweep` follows
the roots up and down a band of frequencies, and so finds the jumps between
branches.  A constant M* (a point mass, a dashpot) gives the exact linear
response of the combined system.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import linalg, optimize

from .base import Structure, StructureError

#: M*(ω rad/s, X m) -> complex kg: the damper's apparent mass at the drive frequency and amplitude.  One with a
#: true ``vectorized`` attribute also takes an array of amplitudes and gives the array of M* (the scan's fast path).
ApparentMass = Callable[[float, float], complex]


def damping_matrix(s: Structure, container_mass_kg: float = 0.0) -> np.ndarray:
    """The structure's viscous damping C (N s/m): its own matrix, Rayleigh ``a M + b K``, or modal.

    Modal damping (``damping_ratio`` on every mode) is built from the mass-normalised
    modes of the structure carrying the container, as the coupled runs use it
    (:func:`granudamp.structures.base.modal_model`): ``C = M Φ diag(2 ζ ω) Φᵀ M``.
    """
    m = s.mass.copy()
    m[s.attach_dof, s.attach_dof] += container_mass_kg
    if s.damping is not None:
        return np.asarray(s.damping, float)
    if s.rayleigh is not None:
        a, b = s.rayleigh
        return a * m + b * s.stiffness
    w2, phi = linalg.eigh(s.stiffness, m)
    w = np.sqrt(np.maximum(w2, 0.0))
    return m @ phi @ np.diag(2.0 * s.damping_ratio * w) @ phi.T @ m


@dataclass(frozen=True)
class Bare:
    """The structure with the container but without the particles, at one frequency.

    Attributes
    ----------
    omega_rad_s : float
    x0 : ndarray (n,) complex
        Response to the load, m (per DOF): absolute, the base's motion included.
    h : ndarray (n,) complex
        Receptance column of the attachment DOF: response to a unit force there, m/N.
    attach_dof : int
    """

    omega_rad_s: float
    x0: np.ndarray
    h: np.ndarray
    attach_dof: int


def bare_response(s: Structure, omega_rad_s: float, force_n: np.ndarray, container_mass_kg: float = 0.0,
                  c: np.ndarray | None = None, base_acceleration_m_s2: complex = 0.0) -> Bare:
    """Solve ``D(ω) y0 = f - M r a_b`` and ``D(ω) h = e_a``; ``x0 = y0 + r u_b``.

    Parameters
    ----------
    s : Structure
    omega_rad_s : float
    force_n : ndarray (n,)
        Complex force amplitudes, N.
    container_mass_kg : float
        The container's mass, added at the attachment, kg.
    c : ndarray (n, n), optional
        The damping matrix (default :func:`damping_matrix`).
    base_acceleration_m_s2 : complex
        Amplitude of the supports' acceleration ``a_b`` along the structure's direction, m/s².  The
        structure is solved in coordinates relative to the base (as the coupled runs are,
        :func:`granudamp.structures.base.modal_model`), and ``x0`` is made absolute with the base
        displacement ``u_b = -a_b / ω²`` times the base influence ``r``: the particles feel the
        container's absolute acceleration.
    """
    m = s.mass.copy()
    m[s.attach_dof, s.attach_dof] += container_mass_kg
    c = damping_matrix(s, container_mass_kg) if c is None else c
    d = s.stiffness - omega_rad_s ** 2 * m + 1j * omega_rad_s * c
    e = np.zeros(s.n_dof, complex)
    e[s.attach_dof] = 1.0
    rhs = np.asarray(force_n, complex) - (m @ s.base_influence) * base_acceleration_m_s2
    sol = linalg.solve(d, np.column_stack([rhs, e]))
    x0 = sol[:, 0] - s.base_influence * (base_acceleration_m_s2 / omega_rad_s ** 2)
    return Bare(omega_rad_s, x0, sol[:, 1], s.attach_dof)


def _balance(b: Bare, mstar: ApparentMass, x_m: float) -> float:
    """``X |1 - ω² M*(ω, X) h_a| - |x0_a|``: zero where X is a steady amplitude of the attachment."""
    w = b.omega_rad_s
    return x_m * abs(1.0 - w * w * mstar(w, x_m) * b.h[b.attach_dof]) - abs(b.x0[b.attach_dof])


def attachment_amplitudes(b: Bare, mstar: ApparentMass, x_lo_m: float, x_hi_m: float,
                          n_grid: int = 400) -> list[float]:
    """Every steady amplitude X (m) of the attachment DOF in ``[x_lo_m, x_hi_m]``, increasing.

    The balance is scanned on ``n_grid`` points spaced evenly in log X and each change of sign
    is refined with Brent's method (to 1e-14 relative).  Roots closer than the grid's spacing to
    each other are not told apart.

    Raises
    ------
    StructureError
        A range that is not 0 < x_lo_m < x_hi_m.
    """
    if not (0.0 < x_lo_m < x_hi_m):
        raise StructureError(f"amplitude range: need 0 < low < high, got [{x_lo_m}, {x_hi_m}] m")
    xs = np.geomspace(x_lo_m, x_hi_m, n_grid)
    if getattr(mstar, "vectorized", False):      # M* of a whole array of amplitudes at once (a map)
        w = b.omega_rad_s
        g = xs * np.abs(1.0 - w * w * mstar(w, xs) * b.h[b.attach_dof]) - abs(b.x0[b.attach_dof])
    else:
        g = np.array([_balance(b, mstar, x) for x in xs])
    roots = [float(xs[k]) for k in np.flatnonzero(g == 0.0)]
    for k in np.flatnonzero(g[:-1] * g[1:] < 0.0):
        roots.append(optimize.brentq(lambda x: _balance(b, mstar, x), xs[k], xs[k + 1], xtol=1e-300, rtol=1e-14))
    return sorted(roots)


def response(b: Bare, mstar: ApparentMass, x_a_m: float) -> np.ndarray:
    """The structure's complex response (n,) at a steady attachment amplitude ``x_a_m`` (one of the roots)."""
    w = b.omega_rad_s
    ms = mstar(w, x_a_m)
    xa = b.x0[b.attach_dof] / (1.0 - w * w * ms * b.h[b.attach_dof])
    return b.x0 + w * w * ms * xa * b.h


@dataclass(frozen=True)
class Sweep:
    """A stepped sine through a band, each way.

    Attributes
    ----------
    frequency_hz : ndarray (k,)
    up_m, down_m : ndarray (k,)
        Attachment amplitude followed on the way up and on the way down, m.
    bare_m : ndarray (k,)
        The same without the particles (the container's mass only), m.
    jumps_up_hz, jumps_down_hz : list of float
        Where the followed branch ends and the response jumps to another (the mean of the two
        frequencies between which it happens), on each way.
    """

    frequency_hz: np.ndarray
    up_m: np.ndarray
    down_m: np.ndarray
    bare_m: np.ndarray
    jumps_up_hz: list
    jumps_down_hz: list


def frequency_sweep(s: Structure, frequency_hz, force_n, mstar: ApparentMass, x_lo_m: float, x_hi_m: float,
                    container_mass_kg: float = 0.0, n_grid: int = 400, base_acceleration_m_s2: float = 0.0) -> Sweep:
    """Steady attachment amplitude along a stepped sine up and down ``frequency_hz`` (increasing).

    Each way starts from rest on the smallest root and follows its branch (:func:`_follow`); where
    the branch ends at a fold, the response jumps to the branch that remains.

    Parameters
    ----------
    s : Structure
    frequency_hz : array_like (k,), increasing, Hz
    force_n : array_like (n,)
        Load amplitude per DOF, N.
    mstar : callable
        The damper's apparent mass ``M*(ω, X)``, kg.
    x_lo_m, x_hi_m : float
        The amplitudes searched, m (the apparent-mass map's range).
    base_acceleration_m_s2 : float
        Amplitude of the supports' acceleration, m/s² (:func:`bare_response`); the amplitudes
        are then the attachment's absolute ones.
    """
    f = np.asarray(frequency_hz, float)
    if f.ndim != 1 or f.size < 2 or np.any(np.diff(f) <= 0):
        raise StructureError("frequency_hz: an increasing list of at least 2 frequencies")
    c = damping_matrix(s, container_mass_kg)
    bares = [bare_response(s, 2 * math.pi * fk, force_n, container_mass_kg, c, base_acceleration_m_s2) for fk in f]
    bare_m = np.array([abs(b.x0[s.attach_dof]) for b in bares])
    all_roots = []
    for b in bares:
        roots = attachment_amplitudes(b, mstar, x_lo_m, x_hi_m, n_grid)
        if not roots:
            raise StructureError(f"no steady amplitude in [{x_lo_m:.3g}, {x_hi_m:.3g}] m at "
                                 f"{b.omega_rad_s / 2 / math.pi:.6g} Hz: widen the amplitude range")
        all_roots.append(roots)
    up, jumps_up = _follow(bares, all_roots, list(range(f.size)))
    down, jumps_down = _follow(bares, all_roots, list(range(f.size - 1, -1, -1)))
    return Sweep(f, up, down, bare_m, jumps_up, jumps_down)


def _follow(bares: list[Bare], all_roots: list[list[float]], order: list[int]):
    """Follow one root step by step along ``order``; returns the amplitudes and the jump frequencies.

    Starting from rest, the first step takes the smallest root.  While the number of roots stays,
    the root of the same rank is followed; where it grows, the nearest root (in log X).  Where two
    roots merge and vanish (a fold), the survivor is the one nearest its own previous value; if the
    followed root was one of the pair that vanished, the response jumps to the survivor.
    """
    amps = np.full(len(bares), np.nan)
    jumps: list[float] = []
    prev: list[float] | None = None
    rank = 0
    for step, k in enumerate(order):
        roots = all_roots[k]
        if prev is None:
            rank = 0
        elif len(roots) == len(prev):
            pass
        elif len(roots) > len(prev):
            x = prev[rank]
            rank = min(range(len(roots)), key=lambda j: abs(math.log(roots[j] / x)))
        else:
            # which old roots survive: each new root is matched to the nearest old one
            kept = [min(range(len(prev)), key=lambda j: abs(math.log(r / prev[j]))) for r in roots]
            if rank in kept:
                rank = kept.index(rank)
            else:
                x = prev[rank]
                rank = min(range(len(roots)), key=lambda j: abs(math.log(roots[j] / x)))
                jumps.append(0.5 * (bares[k].omega_rad_s + bares[order[step - 1]].omega_rad_s) / (2 * math.pi))
        amps[k] = roots[rank]
        prev = roots
    return amps, jumps


@dataclass(frozen=True)
class Random:
    """The response to a stationary random load by equivalent linearisation.

    Attributes
    ----------
    frequency_hz : ndarray (k,)
    psd_m2_hz, bare_psd_m2_hz : ndarray (k,)
        One-sided PSD of the attachment displacement with and without the particles, m²/Hz.
    rms_m, bare_rms_m : float
        Their RMS (the integral over the band), m.
    amplitude_m : float
        The amplitude the damper's M* was read at: sqrt(2) times the RMS.
    iterations : int
    """

    frequency_hz: np.ndarray
    psd_m2_hz: np.ndarray
    bare_psd_m2_hz: np.ndarray
    rms_m: float
    bare_rms_m: float
    amplitude_m: float
    iterations: int


def random_response(s: Structure, frequency_hz, load_psd, force_shape_n, mstar: ApparentMass,
                    container_mass_kg: float = 0.0, rel_tol: float = 1e-10, max_iter: int = 200,
                    base: bool = False) -> Random:
    """Attachment response to a random load of one-sided PSD ``load_psd`` (per unit²/Hz) on the band.

    The load is ``force_shape_n * u(t)`` with u stationary of PSD ``load_psd``: a force; or, with
    ``base``, u is the supports' acceleration (``load_psd`` in (m/s²)²/Hz, ``force_shape_n``
    unused) and the response is the attachment's absolute displacement, as the particles feel
    it (:func:`bare_response`).  The damper is linearised at the amplitude of the
    harmonic of the same RMS, ``X = sqrt(2) σ``: the response PSD is ``|x_a(ω; M*(ω, X))|² S(f)``
    and σ² its integral (trapezoids over ``frequency_hz``), iterated to a fixed point (relative
    ``rel_tol``).  A damper whose M* does not depend on X is exact in one step.

    Raises
    ------
    StructureError
        Bad band or PSD, or no fixed point in ``max_iter`` steps.
    """
    f = np.asarray(frequency_hz, float)
    psd = np.asarray(load_psd, float)
    if f.ndim != 1 or f.size < 2 or np.any(np.diff(f) <= 0) or psd.shape != f.shape or np.any(psd < 0):
        raise StructureError("random load: an increasing band of at least 2 frequencies and a PSD >= 0 at each")
    c = damping_matrix(s, container_mass_kg)
    if base:
        force_shape_n, unit_base = np.zeros(s.n_dof), 1.0
    else:
        unit_base = 0.0
    bares = [bare_response(s, 2 * math.pi * fk, force_shape_n, container_mass_kg, c, unit_base) for fk in f]
    a = s.attach_dof

    def psd_at(x_m: float) -> np.ndarray:
        h = np.array([b.x0[a] / (1.0 - b.omega_rad_s ** 2 * mstar(b.omega_rad_s, x_m) * b.h[a]) for b in bares])
        return np.abs(h) ** 2 * psd

    bare = np.abs(np.array([b.x0[a] for b in bares])) ** 2 * psd
    bare_rms = math.sqrt(np.trapezoid(bare, f))
    x = math.sqrt(2.0) * bare_rms
    for it in range(1, max_iter + 1):
        out = psd_at(x)
        rms = math.sqrt(np.trapezoid(out, f))
        x_new = math.sqrt(2.0) * rms
        if abs(x_new - x) <= rel_tol * x_new:
            return Random(f, out, bare, rms, bare_rms, x_new, it)
        # undamped, and then halved if it overshoots: a map whose M* turns steeply with X alternates
        x = x_new if it < 20 else 0.5 * (x + x_new)
    raise StructureError(f"random load: the equivalent linearisation did not settle in {max_iter} steps")


@dataclass(frozen=True)
class ModeDamping:
    """What the damper does to one mode of the structure in a band.

    Attributes
    ----------
    mode : int
        The mode's number, from 1, of the structure carrying the container.
    frequency_hz : float
        Its natural frequency without the particles, Hz.
    structure_damping_ratio : float
        The structure's own damping ratio of the mode.
    peak_hz, peak_m, bare_peak_m : float
        Where the damped response peaks near the mode, its amplitude there, and the bare
        structure's peak, m.
    added_damping_ratio : float
        ``φ_a² c_eq / (2 ω_k)`` with the mass-normalised mode φ and the damper's equivalent
        damping ``c_eq = ω M″`` read at the damped peak: the modal damping the damper adds at
        that amplitude (exact for a dashpot).
    equivalent_damping_ratio : float
        ``ζ_k · bare_peak / peak``: the damping ratio a viscously damped mode would need for the
        same peak (a mode well apart from the others).
    """

    mode: int
    frequency_hz: float
    structure_damping_ratio: float
    peak_hz: float
    peak_m: float
    bare_peak_m: float
    added_damping_ratio: float
    equivalent_damping_ratio: float


def mode_damping(s: Structure, sweep: Sweep, mstar: ApparentMass, container_mass_kg: float = 0.0) -> list[ModeDamping]:
    """The damping the damper adds to each mode of the structure (with the container) inside the sweep's band.

    Each mode owns the frequencies nearer to it than to its neighbours; its damped peak is the
    largest amplitude of either way of the sweep there.  A mode whose peak lies at an end of the
    band is left out: the band does not hold its resonance.
    """
    m = s.mass.copy()
    m[s.attach_dof, s.attach_dof] += container_mass_kg
    w2, phi = linalg.eigh(s.stiffness, m)
    wk = np.sqrt(np.maximum(w2, 0.0))
    fk = wk / (2 * math.pi)
    c = damping_matrix(s, container_mass_kg)
    zeta = np.array([phi[:, k] @ c @ phi[:, k] / (2 * wk[k]) if wk[k] > 0 else 0.0 for k in range(wk.size)])
    f = sweep.frequency_hz
    damped = np.fmax(sweep.up_m, sweep.down_m)
    out = []
    for k in np.flatnonzero((fk > f[0]) & (fk < f[-1])):
        lo = 0.5 * (fk[k - 1] + fk[k]) if k > 0 else -math.inf
        hi = 0.5 * (fk[k] + fk[k + 1]) if k + 1 < fk.size else math.inf
        own = np.flatnonzero((f >= lo) & (f <= hi))
        j = own[np.nanargmax(damped[own])]
        jb = own[np.argmax(sweep.bare_m[own])]
        if j in (0, f.size - 1) or jb in (0, f.size - 1):
            continue
        w = 2 * math.pi * f[j]
        c_eq = -w * mstar(w, float(damped[j])).imag
        out.append(ModeDamping(int(k + 1), float(fk[k]), float(zeta[k]), float(f[j]), float(damped[j]),
                               float(sweep.bare_m[jb]), float(phi[s.attach_dof, k] ** 2 * c_eq / (2 * wk[k])),
                               float(zeta[k] * sweep.bare_m[jb] / damped[j])))
    return out
