"""How many threads the compiled loop uses.

The sweeps over the spheres run on Numba's threads when more than one
thread is allowed (:func:`set_threads`; ``granudamp run`` allows every core
unless ``--threads`` says otherwise) and the bed has enough spheres for the
threads to pay (``PARALLEL_MIN_SPHERES``, measured in docs/performance.md);
the results are bitwise the same for any thread count
(:mod:`granudamp.sim.kernels`).  A process that does not call
:func:`set_threads` (the library, and the workers of ``sweep``, ``optimize``
and ``validate``, which already run one case per core) uses one thread.
"""

from __future__ import annotations

import os

import numba

# Numba's TBB layer (its first choice wherever a TBB library is installed: Debian's libtbb12
# comes with libvtk9.1, so with the peers' LIGGGHTS and YADE packages) builds and tears down a
# task arena in every parallel call: 0.16-0.96 ms a call (benchmarks/bench_threads.py measures
# it) against 2 us for OpenMP on the 2-core VM, and a step makes two or three of them, so
# threads would never pay.  OpenMP goes first unless the user picked a layer
# (NUMBA_THREADING_LAYER or NUMBA_THREADING_LAYER_PRIORITY); numba takes the next of the list
# where OpenMP is missing.  The layer a run used is in its summary (``threading_layer``).
if "NUMBA_THREADING_LAYER" not in os.environ and "NUMBA_THREADING_LAYER_PRIORITY" not in os.environ:
    numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]

#: Fewest spheres for which the threaded sweeps are used.  2 threads against 1, OpenMP, idle 2-core
#: VM (benchmarks/bench_threads.py, bed at rest and shaken): 0.65/0.48x at 108 spheres, 1.27/1.10x
#: at 324, 1.42/1.30x at 1014, 1.59/1.61x at 10206, 1.99/1.87x at 100949.
PARALLEL_MIN_SPHERES = 500

_asked = 1


def available() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def set_threads(threads: int | None) -> int:
    """Allow ``threads`` threads in this process (None or 0: every available core); returns the number set."""
    import numba

    global _asked
    k = available() if not threads else int(threads)
    k = max(1, min(k, numba.config.NUMBA_NUM_THREADS))
    numba.set_num_threads(k)
    _asked = k
    return k


def threads() -> int:
    """The threads the compiled loop may use now (1 unless :func:`set_threads` allowed more)."""
    return _asked


def use_threads(n_spheres: int) -> bool:
    """Whether a run of ``n_spheres`` takes the threaded sweeps."""
    return _asked > 1 and n_spheres >= PARALLEL_MIN_SPHERES


def layer(n_spheres: int) -> str:
    """The threading layer a run of ``n_spheres`` used: ``"serial"``, or Numba's layer (``"omp"``, ...)."""
    if not use_threads(n_spheres):
        return "serial"
    try:
        return numba.threading_layer()
    except ValueError:          # no parallel kernel has run in this process yet
        return "not started"
