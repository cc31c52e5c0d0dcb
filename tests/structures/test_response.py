"""Response metrics: the normalized responses of a structure with and without the damper."""

import numpy as np
import pytest


def test_lowpass_and_displacement_normalized_responses_ignore_impact_spikes():
    from granudamp.structures.response import response_metrics

    dt = 1e-3
    t = np.arange(0, 5, dt)
    w = 2 * np.pi * 20.0
    bare = np.sin(w * t)
    damped = 0.5 * np.sin(w * t)
    spikes = np.zeros_like(t)
    hits = np.random.default_rng(0).choice(t.size - 1, t.size // 37, replace=False)
    spikes[hits] += 5.0                      # impacts, at random, each a one-sample push and pull:
    spikes[hits + 1] -= 5.0                  # they dominate a_RMS, not the 20 Hz motion
    m = response_metrics(t, damped + spikes, bare, 0.8, dt, -0.5 * np.sin(w * t) / w ** 2, -np.sin(w * t) / w ** 2)
    assert m["normalized_response"] > 1.0                       # the spikes make it look worse than bare
    assert abs(m["lowpass_normalized_response"] - 0.5) < 0.03    # the low-passed motion is halved
    assert abs(m["displacement_normalized_response"] - 0.5) < 1e-9


def test_the_steady_amplitude_is_the_last_quarters_first_harmonic_and_its_drift_the_change_before():
    import math

    from granudamp.structures.response import steady_amplitude

    t = np.arange(0.0, 2.0 + 1e-9, 1e-4)
    f = 25.0
    steady = 3e-4 * np.sin(2 * math.pi * f * t + 0.3) + 1e-5          # a harmonic on an offset
    amp, drift = steady_amplitude(t, steady, f, 2.0)
    assert amp == pytest.approx(3e-4, rel=1e-6) and abs(drift) < 1e-6
    # a transient at another frequency decaying as exp(-t / 0.2): the drift says it is still there
    growing = steady + 2e-4 * np.exp(-t / 0.2) * np.sin(2 * math.pi * 23.0 * t)
    early = t <= 0.6
    amp, drift = steady_amplitude(t[early], growing[early], f, 0.6)
    assert abs(drift) > 1e-2
    assert abs(steady_amplitude(t, growing, f, 2.0)[1]) < 1e-3       # by 2 s it has all but died out
    assert steady_amplitude(t[:10], steady[:10], f, 1e-3) == (pytest.approx(float("nan"), nan_ok=True),
                                                             pytest.approx(float("nan"), nan_ok=True))
