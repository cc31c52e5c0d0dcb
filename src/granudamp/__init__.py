"""granudamp: particle-damper design with a compiled soft-sphere DEM.

>>> import granudamp
>>> case = granudamp.load_case("floor_tile")
>>> result = granudamp.simulate(case)          # doctest: +SKIP
>>> result.summary["energy_per_cycle_J"]       # doctest: +SKIP
"""

__version__ = "0.1.0"

__all__ = ["Case", "CaseError", "Result", "SimulationError", "load_case", "simulate", "__version__"]

# the public names are imported on first use, so that light commands (``granudamp spm``)
# do not pay for loading the compiled engine
_LAZY = {"Case": "case", "CaseError": "case", "load_case": "case", "simulate": "engine",
         "SimulationError": "model", "Result": "result"}


def __getattr__(name):
    if name in _LAZY:
        import importlib
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module 'granudamp' has no attribute {name!r}")
