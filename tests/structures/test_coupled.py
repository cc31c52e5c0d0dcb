"""Coupled runs: added mass, closed-form SDOF response, energy balance, bad input."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import granudamp
from granudamp import CaseError

LOCKED = Path(__file__).parent / "data" / "sdof_locked.toml"


def _zero_crossing_frequency(t, u):
    z = np.flatnonzero((u[:-1] < 0) & (u[1:] >= 0))
    tz = t[z] - u[z] * (t[z + 1] - t[z]) / (u[z + 1] - u[z])
    return 1.0 / np.mean(np.diff(tz))


@pytest.fixture(scope="module")
def locked():
    return granudamp.simulate(granudamp.load_case(LOCKED))


def test_locked_particles_act_as_added_mass(locked):
    # Given a sphere that fits its box exactly, on a 4 kg / 5 kN/m oscillator with a 1 kg container
    d = locked.structure
    mp = 7850 * 4 / 3 * math.pi * 0.01 ** 3
    # Then the free decay oscillates at sqrt(k / (m + m_container + m_particles))
    f = _zero_crossing_frequency(d["time_s"], d["displacement_m"][:, 0])
    assert f == pytest.approx(math.sqrt(5000 / (5.0 + mp)) / (2 * math.pi), rel=2e-4)
    # the bare structure (no damper at all) at sqrt(k / m)
    fb = _zero_crossing_frequency(d["time_s"], d["bare_displacement_m"][:, 0])
    assert fb == pytest.approx(math.sqrt(5000 / 4.0) / (2 * math.pi), rel=2e-4)
    s = locked.summary
    assert s["structure_modes_hz"][0] == pytest.approx(math.sqrt(5000 / 5.0) / (2 * math.pi))
    # nothing slips, so nothing is added to the damping; the coupled books close
    assert abs(s["added_damping_ratio"]) < 1e-4
    assert s["coupled_energy_balance_residual"] < 1e-6


def test_sdof_forced_response_matches_closed_form():
    # Given an SDOF with 2 % damping driven from rest at 0.8 of its natural frequency, no particles
    # (one sphere locked in the container adds a known mass)
    case = granudamp.load_case(LOCKED, ["load.type='harmonic_force'", "load.amplitude=10.0",
                                        "load.frequency_hz=4.0", "load.initial_displacement_m=",
                                        "structure.damping_ratio=0.02", "structure.duration_s=3.0"])
    r = granudamp.simulate(case)
    d = r.structure
    t = d["time_s"]
    m, k, zeta, f0, om = 4.0, 5000.0, 0.02, 10.0, 2 * math.pi * 4.0
    # bare structure: exact response from rest (steady state + free transient)
    wn = math.sqrt(k / m)
    wd = wn * math.sqrt(1 - zeta ** 2)
    r_ = om / wn
    amp = f0 / k / math.hypot(1 - r_ ** 2, 2 * zeta * r_)
    ph = math.atan2(2 * zeta * r_, 1 - r_ ** 2)
    xp = amp * np.sin(om * t - ph)
    vp0 = amp * om * math.cos(-ph)
    x0p = amp * math.sin(-ph)
    a_ = -x0p
    b_ = (-vp0 + zeta * wn * a_) / wd
    exact = xp + np.exp(-zeta * wn * t) * (a_ * np.cos(wd * t) + b_ * np.sin(wd * t))
    assert np.max(np.abs(d["bare_displacement_m"][:, 0] - exact)) < 1e-3 * np.max(np.abs(exact))


def test_the_steady_amplitude_of_a_harmonic_force_is_the_combined_systems_exact_one():
    # The locked sphere rides as a rigid mass: at steady state, x = F / |k - w^2 (m + m_c + m_p) + i w c|, with
    # the modal damping of the structure carrying the container; the reference (the bare structure) the same
    # without the container and sphere
    case = granudamp.load_case(LOCKED, ["load.type='harmonic_force'", "load.amplitude=10.0",
                                        "load.frequency_hz=4.0", "load.initial_displacement_m=",
                                        "structure.damping_ratio=0.05", "structure.duration_s=4.0"])
    s = granudamp.simulate(case).summary
    k, om = 5000.0, 2 * math.pi * 4.0
    m_p = 7850 * 4 / 3 * math.pi * 0.01 ** 3
    c = 2 * 0.05 * math.sqrt(k * 5.0)
    assert s["steady_amplitude_m"] == pytest.approx(10.0 / abs(k - om ** 2 * (5.0 + m_p) + 1j * om * c), rel=2e-3)
    assert s["steady_amplitude_bare_m"] == pytest.approx(10.0 / abs(k - om ** 2 * 4.0 + 1j * om * 2 * 0.05 *
                                                                    math.sqrt(k * 4.0)), rel=2e-3)
    assert abs(s["steady_amplitude_drift"]) < 2e-3


def test_response_metrics_of_a_scaled_signal_are_exact():
    # Given a reference acceleration and a response exactly 0.4 of it
    from granudamp.structures.response import response_metrics, rms

    t = np.arange(0.0, 2.0, 1e-3)
    a_bare = np.sin(2 * math.pi * 5.0 * t) + 0.3 * np.sin(2 * math.pi * 11.0 * t)
    m = response_metrics(t, 0.4 * a_bare, a_bare, window_s=0.5, sample_s=1e-3)
    # Then the normalized response, every window and the reduction at the dominant line follow
    assert m["normalized_response"] == pytest.approx(0.4, rel=1e-12)
    assert [w for _, w in m["windowed_normalized_response"]] == pytest.approx([0.4] * 4, rel=1e-12)
    assert m["dominant_frequency_hz"] == pytest.approx(5.0, abs=0.5)
    assert m["vibration_reduction_ratio"] == pytest.approx(0.6, rel=1e-9)
    assert m["rms_acceleration_bare_m_s2"] == pytest.approx(rms(a_bare), rel=1e-15)


def test_locked_sphere_free_decay_scales_the_acceleration_by_the_mass_ratio(locked):
    # A free decay from the same attachment displacement: a = w^2 u0 cos(w t), w^2 = k / m, so the
    # RMS acceleration with the locked sphere and its 1 kg container (4 + 1 + 0.0329 kg) over the
    # bare 4 kg structure is 4 / 5.0329 (to the partial last period over 2 s, ~0.5 %)
    m_sphere = 7850.0 * 4.0 / 3.0 * math.pi * 0.01 ** 3
    s = locked.summary
    assert s["normalized_response"] == pytest.approx(4.0 / (5.0 + m_sphere), rel=0.01)


def test_cable_case_runs_a_little_and_its_modes_follow_string_theory():
    r = granudamp.simulate(granudamp.load_case("CABLE", ["structure.duration_s=0.05", "filling.settle_max_s=0.02",
                                                         "filling.settle_min_s=0.02"]))
    s = r.summary
    assert s["structure_modes_bare_hz"][:3] == pytest.approx([1.747, 3.494, 5.241], rel=0.005)
    assert s["structure_modes_hz"][0] < s["structure_modes_bare_hz"][0]   # the container's mass
    assert s["coupled_energy_balance_residual"] < 0.01
    assert r.structure["acceleration_m_s2"].shape == (50, 2)


@pytest.mark.parametrize("overrides,message", [
    (["structure.attach_dof=7", "structure.type='matrices'", "structure.matrices='none.npz'",
      "structure.mass_kg=", "structure.stiffness_n_m="], "structure.matrices: file"),
    (["structure.attach_dof=7"], "structure.attach_dof: unknown key"),
    (["load.type='harmonic_force'", "load.amplitude=1.0", "load.frequency_hz=1.0", "load.dof=3",
      "load.initial_displacement_m="], "load.at_x_m: DOF 3 does not exist"),
    (["structure.stiffness_n_m=1e14"], "structure: its lowest mode"),
    (["load.type='sine_sweep'"], "load.initial_displacement_m: unknown key for type = 'sine_sweep'"),
    (["load.type='sine_sweep'", "load.initial_displacement_m="], "load.amplitude: missing required value"),
])
def test_bad_coupled_input(overrides, message):
    with pytest.raises(CaseError) as info:
        granudamp.simulate(granudamp.load_case(LOCKED, overrides))
    assert str(info.value).startswith(message), str(info.value)


def test_cli_writes_response_plots(tmp_path):
    out = tmp_path / "o"
    res = subprocess.run([sys.executable, "-m", "granudamp", "run", str(LOCKED), "--out", str(out), "--quiet",
                          "--set", "structure.duration_s=1.0"], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    s = json.loads((out / "summary.json").read_text())
    assert {"structure_modes_hz", "normalized_response", "windowed_normalized_response",
            "added_damping_ratio"} <= set(s)
    assert (out / "response.png").read_bytes()[:4] == b"\x89PNG"


def test_sine_sweep_frequency_response_peaks_at_the_modes():
    case = granudamp.load_case(LOCKED, ["load.type='sine_sweep'", "load.amplitude=5.0", "load.start_hz=4.5",
                                        "load.end_hz=7.0", "load.initial_displacement_m=",
                                        "structure.damping_ratio=0.05", "structure.duration_s=10.0"])
    s = granudamp.simulate(case).summary
    frf = np.asarray(s["frequency_response"])
    f_bare = frf[np.argmax(frf[:, 2]), 0]
    f_damper = frf[np.argmax(frf[:, 1]), 0]
    # the sweep passes the resonance a little late; the peaks sit near sqrt(k/m) and its loaded value
    assert f_bare == pytest.approx(math.sqrt(5000 / 4.0) / (2 * math.pi), abs=0.35)
    assert f_damper == pytest.approx(math.sqrt(5000 / 5.033) / (2 * math.pi), abs=0.35)
    assert f_damper < f_bare


def test_base_displacement_amplitude_sets_the_acceleration():
    c = granudamp.load_case(LOCKED, ["load.type='base_harmonic'", "load.base_displacement_m=0.002",
                                     "load.frequency_hz=3.0", "load.initial_displacement_m="])
    assert c.load.acceleration_m_s2 == pytest.approx(0.002 * (2 * math.pi * 3.0) ** 2)


def test_empty_container_reference():
    r = granudamp.simulate(granudamp.load_case(LOCKED, ["structure.reference='empty_container'",
                                                        "structure.duration_s=1.0"]))
    d = r.structure
    fb = _zero_crossing_frequency(d["time_s"], d["bare_displacement_m"][:, 0])
    assert fb == pytest.approx(math.sqrt(5000 / 5.0) / (2 * math.pi), rel=1e-3)
    assert r.summary["reference"] == "empty_container"
