"""``harmonic_force``: ``F = amplitude sin(2 pi f t)`` at a node (N)."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field

from ...core.fpmath import setup_sin_array
from .base import ForceAt, LoadResponse, force_rows, steady_metrics, time_grid


class HarmonicForce(ForceAt):
    """``load`` with ``type = "harmonic_force"``: ``amplitude`` (N) and ``frequency_hz``."""

    type: Literal["harmonic_force"]
    amplitude: float
    frequency_hz: float = Field(gt=0)

    def table(self, duration_s, base_dir="."):
        t = time_grid(duration_s, self.frequency_hz)
        return force_rows(t, self.amplitude * setup_sin_array(2 * math.pi * self.frequency_hz * t))

    def load_metrics(self, t, response: LoadResponse, duration_s: float) -> dict:
        """The steady attachment amplitude (:func:`granudamp.structures.loads.base.steady_metrics`)."""
        return {**super().load_metrics(t, response, duration_s),
                **steady_metrics(t, response, self.frequency_hz, duration_s)}
