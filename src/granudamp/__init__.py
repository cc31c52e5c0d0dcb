"""granudamp: particle-damper design with a compiled soft-sphere DEM.

>>> import granudamp
>>> case = granudamp.load_case("floor_tile")
>>> result = granudamp.simulate(case)          # doctest: +SKIP
>>> result.summary["energy_per_cycle_J"]       # doctest: +SKIP
"""

__version__ = "0.1.0"

from .case import Case, CaseError, load_case  # noqa: E402
from .engine import simulate  # noqa: E402
from .model import SimulationError  # noqa: E402
from .result import Result  # noqa: E402

__all__ = ["Case", "CaseError", "Result", "SimulationError", "load_case", "simulate", "__version__"]
