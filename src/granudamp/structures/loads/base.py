"""What every load shares: the ``load`` table's interface and the sampled load table."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from pydantic import Field

from ...core.spec import Strict
from ..base import dof_of
from ..response import steady_amplitude


class LoadSpec(Strict):
    """The ``load`` table: what drives the structure.  Each type's spec adds its keys.

    A load gives the coupled loop a table of rows t (s), g(t) (N for a force,
    m/s^2 for a base acceleration), base displacement (m) and base velocity
    (m/s), linearly interpolated in the kernel.
    """

    type: str

    #: True for a base excitation (the supports move; g is their acceleration)
    base_excitation: ClassVar[bool] = False

    def table(self, duration_s: float, base_dir: str = ".") -> np.ndarray:
        """The load table (4, m) over ``duration_s``."""
        raise NotImplementedError

    def force_dof(self, structure) -> int | None:
        """The DOF a force load acts on (None: a base excitation or no force)."""
        return None

    def initial_modal_displacement(self, modal) -> np.ndarray:
        """Initial modal coordinates q (k,) of the retained modes (zero but for a free decay)."""
        return np.zeros(modal.omega_rad_s.size)

    def load_metrics(self, t: np.ndarray, response: LoadResponse, duration_s: float) -> dict:
        """The summary entries this load type measures on the coupled response (beside the common ones).

        Every load writes the keys ``added_damping_ratio``,
        ``frequency_response`` and the ``steady_amplitude`` ones (None where it
        does not measure them): a sweep measures the frequency response, a free
        decay the added damping, a harmonic load the steady amplitude.

        Parameters
        ----------
        t : ndarray (m,)
            Sample times, s.
        response : LoadResponse
            The structure's response with the damper and of the reference.
        duration_s : float
            The run's duration, s.
        """
        return {"added_damping_ratio": None, "frequency_response": None, "steady_amplitude_m": None,
                "steady_amplitude_bare_m": None, "steady_amplitude_drift": None}


def steady_metrics(t: np.ndarray, response: LoadResponse, frequency_hz: float, duration_s: float) -> dict:
    """A harmonic load's steady attachment amplitude, with the damper and of the reference, and its drift.

    See :func:`granudamp.structures.response.steady_amplitude`.
    """
    amp, drift = steady_amplitude(t, response.attach_displacement_m, frequency_hz, duration_s)
    bare, _ = steady_amplitude(t, response.bare_attach_displacement_m, frequency_hz, duration_s)
    return {"steady_amplitude_m": amp, "steady_amplitude_bare_m": bare, "steady_amplitude_drift": drift}


@dataclass
class LoadResponse:
    """A coupled run's response, with the damper and of the reference (``bare``), sampled at ``t``.

    Attributes
    ----------
    acceleration_m_s2, bare_acceleration_m_s2 : ndarray (m,)
        Acceleration at the response DOF, m/s^2.
    attach_displacement_m, bare_attach_displacement_m : ndarray (m,)
        Displacement at the attachment DOF, m.
    """

    acceleration_m_s2: np.ndarray
    bare_acceleration_m_s2: np.ndarray
    attach_displacement_m: np.ndarray
    bare_attach_displacement_m: np.ndarray


def time_grid(duration_s: float, frequency_hz: float) -> np.ndarray:
    """Sample times for a load of frequency up to ``frequency_hz``: 400 per period, a little past the end."""
    n = int(math.ceil(duration_s * frequency_hz * 400)) + 2
    return np.linspace(0.0, duration_s * 1.001, n)


def force_rows(t: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The table of a force load (the supports at rest)."""
    return np.vstack([t, g, np.zeros_like(t), np.zeros_like(t)])


class ForceAt(LoadSpec):
    """A force at a node: ``at_x_m`` (m along the structure) or ``dof`` (default: the attachment)."""

    at_x_m: float | None = Field(default=None, ge=0)
    dof: int | None = Field(default=None, ge=0)

    def force_dof(self, structure) -> int | None:
        return dof_of(structure, self.at_x_m, self.dof, "load.at_x_m", structure.attach_dof)
