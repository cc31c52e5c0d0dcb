"""The harmonic balance of ``granudamp predict`` against exact answers (:mod:`granudamp.structures.harmonic`).

A 10 Hz SDOF (2 kg, 2 % damping) carrying a damper of fixed apparent mass:

* a point mass and a dashpot under a force give the combined oscillator's
  receptance, at every frequency of a stepped sine;
* the same under a base acceleration give the absolute transmissibility
  ``(K + iωC) u_b / (K − ω²(M + M*) + iωC)``;
* the dashpot's added modal damping ratio is ``c / (2 √(K M))``;
* a hardening cubic spring, ``M* = −¾ k₃ X² / ω²`` (its first harmonic), jumps
  on the way up and down at the ends of the band where the first-harmonic
  cubic has three real roots (its discriminant), within the sweep's step.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..structures.harmonic import frequency_sweep, mode_damping
from ..structures.sdof import sdof
from .checks import Check, Problem

M, K, ZETA, F = 2.0, 2.0 * (2 * math.pi * 10.0) ** 2, 0.02, 5.0
C = 2 * ZETA * math.sqrt(K * M)
M_D, C_D = 0.3, 7.0
K3 = 1e7


def _cubic_band() -> tuple[float, float]:
    """Where M x'' + C x' + K x + k3 x^3 = F cos ωt has three first-harmonic amplitudes, Hz.

    With u = X², ``u ((K − ω²M + ¾ k₃ u)² + (ωC)²) = F²``; three positive roots where the cubic's
    discriminant is positive.
    """
    def disc(w):
        a3 = (0.75 * K3) ** 2
        a2 = 2 * (K - w * w * M) * 0.75 * K3
        a1 = (K - w * w * M) ** 2 + (w * C) ** 2
        a0 = -F * F
        return 18 * a3 * a2 * a1 * a0 - 4 * a2 ** 3 * a0 + a2 ** 2 * a1 ** 2 - 4 * a3 * a1 ** 3 - 27 * a3 ** 2 * a0 ** 2

    from scipy import optimize

    w = 2 * math.pi * np.linspace(9.0, 20.0, 2201)
    d = np.array([disc(x) for x in w])
    k = np.flatnonzero(np.diff(np.sign(d)) != 0)
    edges = [optimize.brentq(disc, w[j], w[j + 1]) / (2 * math.pi) for j in k]
    return edges[0], edges[-1]


def harmonic_balance() -> Problem:
    """The stepped sine, the base transmissibility, the added damping and the jumps against exact answers."""
    t0 = time.perf_counter()
    s = sdof(M, K, ZETA)
    f = np.linspace(5.0, 15.0, 201)
    w = 2 * math.pi * f
    mstar = lambda w_, x: M_D - 1j * C_D / w_
    sw = frequency_sweep(s, f, np.array([F]), mstar, 1e-9, 1.0)
    exact = np.abs(F / (K - w * w * (M + M_D) + 1j * w * (C + C_D)))
    force_err = float(np.max(np.abs(np.fmax(sw.up_m, sw.down_m) / exact - 1)))
    a_b = 3.0
    sb = frequency_sweep(s, f, np.zeros(1), mstar, 1e-9, 1.0, base_acceleration_m_s2=a_b)
    exact_b = np.abs((K + 1j * w * C) * (-a_b / w ** 2) / (K - w * w * (M + M_D) + 1j * w * (C + C_D)))
    base_err = float(np.max(np.abs(sb.up_m / exact_b - 1)))
    dash = lambda w_, x: -1j * C_D / w_
    (mode,) = mode_damping(s, frequency_sweep(s, f, np.array([F]), dash, 1e-9, 1.0), dash)
    lo, hi = _cubic_band()
    step = 0.01
    fd = np.arange(9.0, 16.0 + step / 2, step)
    duff = frequency_sweep(s, fd, np.array([F]), lambda w_, x: -0.75 * K3 * x * x / (w_ * w_), 1e-7, 0.1, n_grid=600)
    up, down = duff.jumps_up_hz, duff.jumps_down_hz
    p = Problem("harmonic_balance", "Harmonic balance on an apparent mass (granudamp predict)",
                xlabel="frequency (Hz)", ylabel="attachment amplitude (m)",
                note="A 10 Hz SDOF (2 kg, 2 % damping) with a damper of fixed M* = 0.3 kg − i 7 N s/m / ω, and a "
                     "hardening cubic spring k₃ = 1e7 N/m³ (first harmonic, M* = −¾ k₃ X²/ω²).")
    p.checks = [
        Check(p.name, "stepped sine under a force: largest relative error against the exact receptance", 0.0,
              force_err, 1e-9, absolute=True),
        Check(p.name, "stepped sine under a base acceleration: largest relative error against the exact "
                      "absolute transmissibility", 0.0, base_err, 1e-9, absolute=True),
        Check(p.name, "a dashpot's added damping ratio c / (2 √(K M))", C_D / (2 * math.sqrt(K * M)),
              mode.added_damping_ratio, 1e-9),
        Check(p.name, "cubic spring: the jump on the way up (Hz), the band's upper edge", hi,
              up[0] if len(up) == 1 else math.nan, step, absolute=True),
        Check(p.name, "cubic spring: the jump on the way down (Hz), the band's lower edge", lo,
              down[0] if len(down) == 1 else math.nan, step, absolute=True),
    ]
    p.curves = [("exact, with the damper", f, exact, "k-"), ("stepped sine", f, sw.up_m, "C0--"),
                ("base: exact", f, exact_b, "k:"), ("base: stepped sine", f, sb.up_m, "C1--")]
    p.seconds = time.perf_counter() - t0
    return p
