"""``sine_sweep``: a linear sweep ``F = A sin(2 pi (f0 t + (f1 - f0) t^2 / 2T))`` at a node (N), for an FRF."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from ...core.fpmath import setup_sin_array
from ..response import sweep_response
from .base import ForceAt, LoadResponse, force_rows, time_grid


class SineSweep(ForceAt):
    """``load`` with ``type = "sine_sweep"``: ``amplitude`` (N), ``start_hz``, ``end_hz`` over the run."""

    type: Literal["sine_sweep"]
    amplitude: float
    start_hz: float = Field(gt=0)
    end_hz: float = Field(gt=0)

    def table(self, duration_s, base_dir="."):
        t = time_grid(duration_s, max(self.start_hz, self.end_hz))
        rate = (self.end_hz - self.start_hz) / duration_s
        return force_rows(t, self.amplitude * setup_sin_array(2 * math.pi * (self.start_hz * t + 0.5 * rate * t * t)))

    def load_metrics(self, t, response: LoadResponse, duration_s: float) -> dict:
        """The frequency response of the sweep (:func:`granudamp.structures.response.sweep_response`)."""
        return {**super().load_metrics(t, response, duration_s),
                "frequency_response": sweep_response(t, response.acceleration_m_s2, response.bare_acceleration_m_s2,
                                                     self, duration_s)}
