"""Harmonic balance with a damper's apparent mass: exact linear answers, and a Duffing's jump frequencies."""

import math

import numpy as np
import pytest
from scipy import optimize

from granudamp.structures import sdof
from granudamp.structures.base import StructureError
from granudamp.structures.harmonic import attachment_amplitudes, bare_response, frequency_sweep, response

M, K, ZETA, F = 2.0, 2.0 * (2 * math.pi * 10.0) ** 2, 0.02, 5.0     # a 10 Hz oscillator, 5 N
C = 2 * ZETA * math.sqrt(K * M)


def _sdof():
    return sdof(M, K, ZETA)


@pytest.mark.parametrize("mstar, exact", [
    # a point mass m: the combined oscillator of mass M + m
    (lambda w, x: 0.3 + 0j, lambda w: F / (K - w * w * (M + 0.3) + 1j * w * C)),
    # a linear dashpot c_d: M* = -i c_d / w adds it to the structure's own
    (lambda w, x: -1j * 7.0 / w, lambda w: F / (K - w * w * M + 1j * w * (C + 7.0))),
])
def test_a_fixed_apparent_mass_gives_the_combined_systems_exact_response(mstar, exact):
    s = _sdof()
    for f_hz in np.linspace(5.0, 15.0, 41):
        w = 2 * math.pi * f_hz
        b = bare_response(s, w, np.array([F]))
        roots = attachment_amplitudes(b, mstar, 1e-9, 1.0)
        assert len(roots) == 1
        assert roots[0] == pytest.approx(abs(exact(w)), rel=1e-9)
        assert response(b, mstar, roots[0])[0] == pytest.approx(exact(w), rel=1e-9)


def test_the_container_mass_rides_on_the_structure():
    s = _sdof()
    w = 2 * math.pi * 9.0
    b = bare_response(s, w, np.array([F]), container_mass_kg=0.5)
    c = 2 * ZETA * math.sqrt(K * (M + 0.5))        # modal damping of the structure carrying the container
    assert b.x0[0] == pytest.approx(F / (K - w * w * (M + 0.5) + 1j * w * c), rel=1e-12)


K3 = 1e7        # a hardening cubic spring at the attachment, N/m^3: M* = -(3/4) k3 X^2 / w^2 (first harmonic)


def duffing(w, x):
    return -0.75 * K3 * x * x / (w * w)


def _band():
    """The exact band of three steady amplitudes of M x'' + C x' + K x + k3 x^3 = F cos wt (first harmonic).

    In y = X^2: ((K - M w^2 + 3/4 k3 y)^2 + C^2 w^2) y = F^2, a cubic with three positive roots inside the
    band; its edges are where the discriminant of the cubic changes sign.
    """
    def disc(f_hz):
        w = 2 * math.pi * f_hz
        a, b = 0.75 * K3, K - M * w * w
        coeffs = [a * a, 2 * a * b, b * b + C * C * w * w, -F * F]   # a^2 y^3 + 2ab y^2 + (b^2 + C^2 w^2) y - F^2
        p, q, r, t = coeffs
        return 18 * p * q * r * t - 4 * q ** 3 * t + q * q * r * r - 4 * p * r ** 3 - 27 * p * p * t * t
    fs = np.linspace(10.0, 20.0, 2001)
    d = np.array([disc(f) for f in fs])
    edges = [optimize.brentq(disc, fs[k], fs[k + 1], xtol=1e-12) for k in np.flatnonzero(d[:-1] * d[1:] < 0)]
    assert len(edges) == 2
    return edges


def test_a_hardening_damper_jumps_at_the_textbook_frequencies():
    jump_up, jump_down = _band()       # the down-sweep jumps up at the lower edge, the up-sweep down at the upper
    f = np.arange(8.0, 20.0, 0.01)
    sw = frequency_sweep(_sdof(), f, np.array([F]), duffing, 1e-7, 0.1, n_grid=600)
    assert len(sw.jumps_up_hz) == 1 and len(sw.jumps_down_hz) == 1
    assert sw.jumps_up_hz[0] == pytest.approx(jump_down, abs=0.01)
    assert sw.jumps_down_hz[0] == pytest.approx(jump_up, abs=0.01)
    # inside the band the way up rides the upper branch, the way down the lower one
    mid = (f > jump_up + 0.05) & (f < jump_down - 0.05)
    assert np.all(sw.up_m[mid] > 2 * sw.down_m[mid])
    # outside it both ways agree
    out = (f < jump_up - 0.05) | (f > jump_down + 0.05)
    assert np.allclose(sw.up_m[out], sw.down_m[out], rtol=1e-9)


def test_bad_ranges_and_sweeps_are_refused():
    b = bare_response(_sdof(), 60.0, np.array([F]))
    with pytest.raises(StructureError, match="0 < low < high"):
        attachment_amplitudes(b, duffing, 0.0, 1.0)
    with pytest.raises(StructureError, match="increasing"):
        frequency_sweep(_sdof(), [10.0, 9.0], np.array([F]), duffing, 1e-7, 0.1)
    with pytest.raises(StructureError, match="widen the amplitude range"):
        frequency_sweep(_sdof(), [10.0, 11.0], np.array([F]), duffing, 1e-12, 1e-11)


def test_equivalent_linearisation_of_a_linear_damper_is_exact():
    from granudamp.structures.harmonic import random_response

    f = np.linspace(1.0, 40.0, 4001)
    s_a = np.full(f.size, 0.04)          # white base acceleration, (m/s^2)^2/Hz
    c_d = 7.0
    r = random_response(_sdof(), f, s_a, np.array([-M]), lambda w, x: 0.3 - 1j * c_d / w)
    w = 2 * math.pi * f
    exact = np.abs(-M / (K - w * w * (M + 0.3) + 1j * w * (C + c_d))) ** 2 * s_a
    assert r.iterations <= 2
    assert np.allclose(r.psd_m2_hz, exact, rtol=1e-9, atol=0)
    assert r.rms_m == pytest.approx(math.sqrt(np.trapezoid(exact, f)), rel=1e-9)
    assert r.rms_m < r.bare_rms_m


def test_equivalent_linearisation_settles_for_an_amplitude_dependent_damper():
    from granudamp.structures.harmonic import random_response

    f = np.linspace(1.0, 40.0, 2001)
    # a dashpot that grows with the amplitude (as a bed that lifts off harder): c = 2 + 4000 X N s/m
    r = random_response(_sdof(), f, np.full(f.size, 0.04), np.array([-M]), lambda w, x: -1j * (2.0 + 4000.0 * x) / w)
    # the fixed point: the linear response at the damping of its own amplitude
    c_fix = 2.0 + 4000.0 * r.amplitude_m
    w = 2 * math.pi * f
    lin = np.abs(-M / (K - w * w * M + 1j * w * (C + c_fix))) ** 2 * 0.04
    assert r.rms_m == pytest.approx(math.sqrt(np.trapezoid(lin, f)), rel=1e-8)


@pytest.mark.parametrize("m_d, c_d", [(0.3, 0.0), (0.0, 7.0), (0.3, 7.0)])
def test_a_base_acceleration_gives_the_exact_absolute_transmissibility(m_d, c_d):
    # relative coordinates, M y'' + C y' + K y = -M a_b + w^2 M* x, with x = y + u_b the absolute motion the
    # particles feel: x = (K + i w C) u_b / (K - w^2 (M + M*) + i w C), u_b = -a_b / w^2
    a_b = 3.0
    mstar = lambda w, x: m_d - 1j * c_d / w
    sw = frequency_sweep(_sdof(), np.linspace(5.0, 15.0, 41), np.zeros(1), mstar, 1e-9, 1.0,
                         base_acceleration_m_s2=a_b)
    w = 2 * math.pi * sw.frequency_hz
    u_b = -a_b / w ** 2
    exact = np.abs((K + 1j * w * C) * u_b / (K - w * w * (M + m_d) + 1j * w * (C + c_d)))
    assert np.allclose(sw.up_m, exact, rtol=1e-9) and np.allclose(sw.down_m, exact, rtol=1e-9)
    assert np.allclose(sw.bare_m, np.abs((K + 1j * w * C) * u_b / (K - w * w * M + 1j * w * C)), rtol=1e-9)


def test_random_base_acceleration_is_linearised_on_the_absolute_motion():
    from granudamp.structures.harmonic import random_response

    f = np.linspace(1.0, 40.0, 4001)
    c_d = 7.0
    r = random_response(_sdof(), f, np.full(f.size, 0.04), np.zeros(1), lambda w, x: 0.3 - 1j * c_d / w,
                        base=True)
    w = 2 * math.pi * f
    exact = np.abs((K + 1j * w * C) / w ** 2 / (K - w * w * (M + 0.3) + 1j * w * (C + c_d))) ** 2 * 0.04
    assert np.allclose(r.psd_m2_hz, exact, rtol=1e-9, atol=0)


def test_a_dashpot_adds_its_exact_modal_damping_ratio():
    from granudamp.structures.harmonic import mode_damping

    c_d, m_c = 7.0, 0.5
    mstar = lambda w, x: -1j * c_d / w
    sw = frequency_sweep(_sdof(), np.linspace(5.0, 15.0, 401), np.array([F]), mstar, 1e-9, 1.0,
                         container_mass_kg=m_c)
    (mode,) = mode_damping(_sdof(), sw, mstar, m_c)
    assert mode.mode == 1 and mode.frequency_hz == pytest.approx(math.sqrt(K / (M + m_c)) / 2 / math.pi, rel=1e-12)
    assert mode.structure_damping_ratio == pytest.approx(ZETA, rel=1e-12)
    assert mode.added_damping_ratio == pytest.approx(c_d / (2 * math.sqrt(K * (M + m_c))), rel=1e-12)
    # the peak's equivalent: the total damping ratio of the combined oscillator, to the sweep's step
    assert mode.equivalent_damping_ratio == pytest.approx(ZETA + c_d / (2 * math.sqrt(K * (M + m_c))), rel=5e-3)
    # a point mass adds none; a mode outside the band is not reported
    assert mode_damping(_sdof(), frequency_sweep(_sdof(), np.linspace(5.0, 15.0, 101), np.array([F]),
                                                 lambda w, x: 0.3 + 0j, 1e-9, 1.0), lambda w, x: 0.3 + 0j)[0] \
        .added_damping_ratio == 0.0
    assert mode_damping(_sdof(), frequency_sweep(_sdof(), np.linspace(11.0, 15.0, 51), np.array([F]), mstar,
                                                 1e-9, 1.0), mstar) == []


def test_an_fe_export_of_a_structure_gives_its_own_response(tmp_path):
    """``matrices`` (M, K from an FE code): pipe_cantilever's beam written to .npz and read back answers as the beam."""
    from granudamp.case.load import load_case
    from granudamp.structures.matrices import from_matrices

    case = load_case("pipe_cantilever", ["structure.damping_ratio=0.02"])
    beam = case.structure.structure(case.base_dir)
    np.savez(tmp_path / "pipe.npz", M=beam.mass, K=beam.stiffness)
    fe = from_matrices(tmp_path / "pipe.npz", beam.attach_dof, damping_ratio=0.02)
    force = np.zeros(beam.n_dof)
    force[beam.attach_dof] = 2.0
    f1 = beam.natural_frequencies_hz(0.1, 1)[0]
    freqs = np.linspace(0.8 * f1, 1.2 * f1, 60)

    def mstar(w, x):          # a point mass and a dashpot: a linear damper of 40 g
        return 0.04 - 1j * 0.5 / w
    a, b = (frequency_sweep(s, freqs, force, mstar, 1e-9, 0.1, container_mass_kg=0.1) for s in (beam, fe))
    assert np.allclose(a.up_m, b.up_m, rtol=1e-9, atol=0.0) and np.allclose(a.down_m, b.down_m, rtol=1e-9, atol=0.0)
    assert fe.natural_frequencies_hz(0.1, 3) == pytest.approx(beam.natural_frequencies_hz(0.1, 3), rel=1e-12)
