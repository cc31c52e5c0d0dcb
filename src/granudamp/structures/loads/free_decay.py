"""``free_decay``: no load; the structure starts displaced in one mode (for the added damping ratio)."""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import Field

from ...core.errors import CaseError
from ..response import log_decrement_damping
from .base import LoadResponse, LoadSpec, force_rows, time_grid


class FreeDecay(LoadSpec):
    """``load`` with ``type = "free_decay"``: ``initial_displacement_m`` at the attachment, in mode ``initial_mode``."""

    type: Literal["free_decay"]
    initial_displacement_m: float
    initial_mode: int = Field(default=1, ge=1)

    def table(self, duration_s, base_dir="."):
        t = time_grid(duration_s, 1.0)
        return force_rows(t, np.zeros_like(t))

    def initial_modal_displacement(self, modal) -> np.ndarray:
        q = np.zeros(modal.omega_rad_s.size)
        k = self.initial_mode - 1
        if k >= modal.omega_rad_s.size:
            raise CaseError(f"load.initial_mode: mode {self.initial_mode} is not among the retained modes")
        pa = modal.phi_attach[k]
        if abs(pa) < 1e-12:
            raise CaseError(f"load.initial_mode: mode {self.initial_mode} does not move the attachment")
        q[k] = self.initial_displacement_m / pa
        return q

    def load_metrics(self, t, response: LoadResponse, duration_s: float) -> dict:
        """The damping ratio the damper adds: the log decrement at the attachment, less the reference's."""
        return {**super().load_metrics(t, response, duration_s),
                "added_damping_ratio": (log_decrement_damping(t, response.attach_displacement_m)
                                        - log_decrement_damping(t, response.bare_attach_displacement_m))}
