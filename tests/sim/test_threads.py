"""The threaded sweeps: bitwise the serial ones for any thread count; serial unless asked and large enough."""

import functools
import hashlib

import numpy as np
import pytest

import granudamp
from granudamp.case.build import build
from granudamp.sim import driver, threads
from granudamp.sim.state import State


@functools.cache
def _built(name: str):
    return build(granudamp.load_case(name))


def _state_hash(threaded_from: int, k: int, force: bool | None = None, name: str = "pipe_clamp",
                settle_s: float = 0.01) -> tuple[str, bool]:
    """Settle and shake a short bed of an embedded case with ``k`` threads.

    pipe_clamp: 1218 spheres, 4 cavities; ring_cable_mesh: 100 spheres in the
    peers' 576-triangle ring (mesh walls, candidate lists rebuilt per sphere).

    ``force``: take (True) or skip (False) the threaded sweeps whatever :func:`threads.use_threads` says.
    """
    threads.set_threads(k)
    used = []
    real = driver.use_threads

    def spy(n):
        used.append(real(n) if force is None else force)
        return used[-1]

    try:
        driver.use_threads = spy
        threads.PARALLEL_MIN_SPHERES, before = threaded_from, threads.PARALLEL_MIN_SPHERES
        b = _built(name)
        st = State.initial(b.model, b.positions_m)
        driver.settle(b.model, st, settle_s, settle_s, 1e-4)
        driver.advance(b.model, st, 2, b.steps_per_sample, moving=True)
    finally:
        driver.use_threads = real
        threads.PARALLEL_MIN_SPHERES = before
        threads.set_threads(1)
    h = hashlib.sha256()
    for a in (st.x_m, st.v_m_s, st.w_rad_s, st.ledger_J, st.wall_xi):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest(), all(used) and bool(used)


@pytest.fixture(scope="module")
def serial():
    h, threaded = _state_hash(10**9, 1)
    assert not threaded
    return h


@pytest.mark.parametrize("k, force", [(1, True), (2, None)])
def test_threaded_sweeps_are_bitwise_the_serial_ones(serial, k, force):
    """The threaded kernel on one thread (forced) and on two (from the lowered threshold)."""
    h, threaded = _state_hash(0, k, force)
    assert threaded
    assert h == serial
    if k == 2:
        _openmp_was_used()


def _openmp_was_used():
    """OpenMP goes before TBB (whose task arena per parallel call made threads never pay), where it is installed."""
    import importlib.util
    import os

    import numba

    if "NUMBA_THREADING_LAYER" in os.environ or "NUMBA_THREADING_LAYER_PRIORITY" in os.environ:
        return
    assert numba.config.THREADING_LAYER_PRIORITY[0] == "omp"
    if importlib.util.find_spec("numba.np.ufunc.omppool") is not None:
        assert numba.threading_layer() == "omp"
        threads.set_threads(2)
        try:
            assert threads.layer(threads.PARALLEL_MIN_SPHERES) == "omp"
            assert threads.layer(threads.PARALLEL_MIN_SPHERES - 1) == "serial"
        finally:
            threads.set_threads(1)


def test_threaded_sweeps_on_a_mesh_are_bitwise_the_serial_ones():
    """Mesh walls (per-sphere candidate lists rebuilt inside the threaded sweep) on one and two threads."""
    serial_h, threaded = _state_hash(10**9, 1, name="ring_cable_mesh", settle_s=0.01)
    assert not threaded
    for k, force in [(1, True), (2, None)]:
        h, threaded = _state_hash(0, k, force, name="ring_cable_mesh", settle_s=0.01)
        assert threaded
        assert h == serial_h


def test_threads_are_used_only_when_asked_and_from_the_threshold():
    threads.set_threads(2)
    try:
        assert threads.threads() == 2
        assert threads.use_threads(threads.PARALLEL_MIN_SPHERES)
        assert not threads.use_threads(threads.PARALLEL_MIN_SPHERES - 1)
    finally:
        threads.set_threads(1)
    assert threads.threads() == 1 and not threads.use_threads(10**7)
    assert threads.set_threads(0) == min(threads.available(), __import__("numba").config.NUMBA_NUM_THREADS)
    threads.set_threads(1)
