"""``base_harmonic``: the supports accelerate as ``a0 sin(2 pi f t)`` (m/s^2).

The base displacement is ``-a0/w^2 sin(w t)``, which starts with its full
velocity, as a prescribed harmonic motion does.  ``base_displacement_m``
gives the displacement amplitude instead (``a0 = X w^2``).
"""

from __future__ import annotations

import math
from typing import ClassVar, Literal

import numpy as np
from pydantic import Field, model_validator

from ...core.fpmath import portable_active, setup_cos_array, setup_sin_array
from .base import LoadResponse, LoadSpec, steady_metrics, time_grid


class BaseHarmonic(LoadSpec):
    """``load`` with ``type = "base_harmonic"``: ``amplitude`` (m/s^2) or ``base_displacement_m``; ``frequency_hz``."""

    type: Literal["base_harmonic"]
    amplitude: float | None = None
    base_displacement_m: float | None = Field(default=None, gt=0)
    frequency_hz: float = Field(gt=0)

    base_excitation: ClassVar[bool] = True

    @model_validator(mode="after")
    def _one_amplitude(self):
        if (self.amplitude is None) == (self.base_displacement_m is None):
            raise ValueError("give amplitude (base acceleration) or base_displacement_m, not both")
        return self

    @property
    def acceleration_m_s2(self) -> float:
        """The base acceleration amplitude a0, m/s^2."""
        if self.amplitude is not None:
            return self.amplitude
        return self.base_displacement_m * (2 * math.pi * self.frequency_hz) ** 2

    def table(self, duration_s, base_dir="."):
        a0 = self.acceleration_m_s2
        t = time_grid(duration_s, self.frequency_hz)
        g = a0 * setup_sin_array(2 * math.pi * self.frequency_hz * t)
        om = 2 * math.pi * self.frequency_hz
        om2 = om * om if portable_active() else om ** 2
        ub = -a0 / om2 * setup_sin_array(om * t)
        vb = -a0 / om * setup_cos_array(om * t)
        return np.vstack([t, g, ub, vb])

    def load_metrics(self, t, response: LoadResponse, duration_s: float) -> dict:
        """The steady amplitude of the attachment's absolute displacement (base motion included)."""
        return {**super().load_metrics(t, response, duration_s),
                **steady_metrics(t, response, self.frequency_hz, duration_s)}
