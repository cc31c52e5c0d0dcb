"""Response metrics of a structure with and without the damper.

* ``normalized_response`` - ``a_RMS(with damper) / a_RMS(reference)`` at the
  response node ([thesis] eq. 2.7, [seed001] eqs. 13-14);
* ``windowed_normalized_response`` - the same over consecutive windows
  (0.8 s, [thesis] Fig. 2.23b), as (window centre s, value) pairs;
* ``displacement_normalized_response`` - ``u_RMS(with damper) / u_RMS(reference)``
  of the displacement at the response node (insensitive to the impact spikes);
* ``lowpass_normalized_response`` - the acceleration ratio after a zero-phase
  4th-order Butterworth low-pass at ``LOWPASS_FACTOR`` times the reference's
  dominant frequency ([seed001] remarks on the high-frequency vibration the
  particles add: it dominates a_RMS but not the structure's motion);
* ``vibration_reduction_ratio`` - ``(a - a_k) / a`` of the spectral amplitude
  at the dominant frequency of the reference response ([seed004] eq. 5);
* ``added_damping_ratio`` - free decay only: damping ratio of the attachment
  displacement from the logarithmic decrement of its peaks, less the reference's;
* ``frequency_response`` - sine sweeps: amplitude per newton in windows;
* ``steady_amplitude_m`` - harmonic loads only: the first-harmonic amplitude of
  the attachment's displacement over the last quarter of the run, with its
  drift from the quarter before (``steady_amplitude_drift``) and the
  reference's (``steady_amplitude_bare_m``): what the harmonic balance of
  :mod:`granudamp.structures.harmonic` predicts.
"""

from __future__ import annotations

import math

import numpy as np


def rms(a: np.ndarray) -> float:
    """Root mean square of a signal (nan for an empty one)."""
    return float(np.sqrt(np.mean(a ** 2))) if a.size else float("nan")


def log_decrement_damping(t: np.ndarray, u: np.ndarray) -> float:
    """Damping ratio from the positive peaks of a free decay (least squares on ln peaks)."""
    i = np.flatnonzero((u[1:-1] > u[:-2]) & (u[1:-1] >= u[2:]) & (u[1:-1] > 0)) + 1
    if i.size < 3:
        return float("nan")
    tp, up = t[i], np.log(u[i])
    slope = np.polyfit(tp, up, 1)[0]            # -zeta w
    wd = 2 * math.pi / np.mean(np.diff(tp))
    zw = -slope
    return float(zw / math.sqrt(wd * wd + zw * zw))


def dominant_amplitude(t: np.ndarray, a: np.ndarray, f_hz: float | None = None):
    """Frequency (Hz) of the largest spectral line of ``a`` and the amplitude there."""
    n = a.size
    spec = np.abs(np.fft.rfft(a * np.hanning(n))) * 2 / np.sum(np.hanning(n))
    freqs = np.fft.rfftfreq(n, t[1] - t[0])
    k = int(np.argmax(spec[1:]) + 1) if f_hz is None else int(np.argmin(np.abs(freqs - f_hz)))
    return float(freqs[k]), float(spec[k])


def steady_amplitude(t: np.ndarray, u: np.ndarray, frequency_hz: float, duration_s: float,
                     fraction: float = 0.25) -> tuple[float, float]:
    """First-harmonic amplitude of ``u`` over the run's last whole cycles, and its drift.

    A least-squares fit of ``c + a sin(ω t) + b cos(ω t)`` over the whole cycles of the last
    ``fraction`` of the run gives the amplitude ``sqrt(a² + b²)``; the same fit over the window
    before gives the drift, ``(last - before) / last``: near zero once the response is steady.

    Parameters
    ----------
    t : ndarray (m,)
        Sample times, s.
    u : ndarray (m,)
        Displacement, m.
    frequency_hz : float
        The load's frequency, Hz.
    duration_s : float
        The run's length, s.

    Returns
    -------
    amplitude_m, drift : float
        nan where a window holds less than one cycle.
    """
    period = 1.0 / frequency_hz
    n_cyc = math.floor(fraction * duration_s / period)
    if n_cyc < 1:
        return float("nan"), float("nan")
    win = n_cyc * period
    w = 2 * math.pi * frequency_hz

    def fit(t0: float) -> float:
        sel = (t > t0) & (t <= t0 + win)
        if sel.sum() < 8:
            return float("nan")
        ts = t[sel]
        a = np.column_stack([np.ones(ts.size), np.sin(w * ts), np.cos(w * ts)])
        c = np.linalg.lstsq(a, u[sel], rcond=None)[0]
        return float(math.hypot(c[1], c[2]))

    end = float(t[-1])
    last, before = fit(end - win), fit(end - 2 * win)
    return last, (last - before) / last if last > 0 else float("nan")


def sweep_response(t, a, a_bare, load, duration_s, n_windows: int = 40):
    """Acceleration amplitude per newton over a linear sine sweep, with and without the damper.

    The record is cut into windows; in each the sweep's mean frequency and the
    peak-to-peak amplitude over two give one point of the frequency response.

    Returns
    -------
    list of (frequency Hz, with damper m/s^2/N, bare m/s^2/N)
    """
    edges = np.linspace(0.0, duration_s, n_windows + 1)
    rate = (load.end_hz - load.start_hz) / duration_s
    out = []
    for t0, t1 in zip(edges[:-1], edges[1:]):
        sel = (t >= t0) & (t < t1)
        if sel.sum() < 4:
            continue
        f = load.start_hz + rate * 0.5 * (t0 + t1)
        out.append((float(f), float(np.ptp(a[sel]) / 2 / abs(load.amplitude)),
                    float(np.ptp(a_bare[sel]) / 2 / abs(load.amplitude))))
    return out


#: Cut-off of the low-passed normalized response over the reference's dominant frequency.
LOWPASS_FACTOR = 2.0


def lowpass(a: np.ndarray, sample_s: float, cutoff_hz: float) -> np.ndarray:
    """Zero-phase 4th-order Butterworth low-pass of ``a`` (sampled every ``sample_s`` s) at ``cutoff_hz``."""
    from scipy.signal import butter, sosfiltfilt

    nyquist = 0.5 / sample_s
    if not 0 < cutoff_hz < nyquist or a.size < 30:
        return a
    return sosfiltfilt(butter(4, cutoff_hz / nyquist, output="sos"), a)


def response_metrics(t: np.ndarray, a_resp: np.ndarray, a_bare: np.ndarray, window_s: float,
                     sample_s: float, u_resp: np.ndarray | None = None, u_bare: np.ndarray | None = None) -> dict:
    """Normalized response (whole run and windowed) and vibration reduction ratio.

    Parameters
    ----------
    t : ndarray (m,)
        Sample times, s.
    a_resp, a_bare : ndarray (m,)
        Acceleration at the response DOF with the damper and of the reference, m/s^2.
    window_s, sample_s : float
        Window of the windowed response and the sample interval, s.
    u_resp, u_bare : ndarray (m,), optional
        Displacement at the response DOF with the damper and of the reference, m.
    """
    eta = rms(a_resp) / rms(a_bare) if rms(a_bare) > 0 else float("nan")
    win = max(1, int(round(window_s / sample_s)))
    windowed = [(float(t[i:i + win].mean()), rms(a_resp[i:i + win]) / rms(a_bare[i:i + win]))
                for i in range(0, t.size - win + 1, win) if rms(a_bare[i:i + win]) > 0]
    f_dom, amp_bare = dominant_amplitude(t, a_bare)
    _, amp_damp = dominant_amplitude(t, a_resp, f_dom)
    vrr = (amp_bare - amp_damp) / amp_bare if amp_bare > 0 else float("nan")
    lp_b = lowpass(a_bare, sample_s, LOWPASS_FACTOR * f_dom)
    lp = lowpass(a_resp, sample_s, LOWPASS_FACTOR * f_dom)
    out = {"rms_acceleration_m_s2": rms(a_resp), "rms_acceleration_bare_m_s2": rms(a_bare),
           "normalized_response": eta, "windowed_normalized_response": windowed,
           "dominant_frequency_hz": f_dom, "vibration_reduction_ratio": vrr,
           "lowpass_normalized_response": rms(lp) / rms(lp_b) if rms(lp_b) > 0 else float("nan"),
           "lowpass_cutoff_hz": LOWPASS_FACTOR * f_dom}
    if u_resp is not None and u_bare is not None:
        out["displacement_normalized_response"] = rms(u_resp) / rms(u_bare) if rms(u_bare) > 0 else float("nan")
    return out
