"""Ctrl-C and SIGTERM as a flag checked between compiled windows.

The compiled loop cannot be interrupted in the middle of a call (a
``KeyboardInterrupt`` raised while Numba runs turns into a ``SystemError``
with a traceback).  :func:`handling` installs handlers for SIGINT and
SIGTERM that only set a flag; the drivers call :func:`check` between
compiled windows, which raises :class:`Interrupted` (a ``KeyboardInterrupt``,
so no ``except Exception`` swallows it) with the simulated time reached.
A second Ctrl-C while the first is pending raises at once.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time

_flag = {"signal": None}


class Interrupted(KeyboardInterrupt):
    """A run stopped by SIGINT or SIGTERM between two compiled windows.

    Attributes
    ----------
    time_s : float or None
        Simulated time reached, s.
    signal_name : str
    """

    def __init__(self, time_s: float | None = None, signal_name: str = "SIGINT", phase: str = ""):
        where = f" at t = {time_s:.6g} s" if time_s is not None else ""
        super().__init__(f"interrupted ({signal_name}){where}{' ' + phase if phase else ''}")
        self.time_s = time_s
        self.signal_name = signal_name
        self.phase = phase


def _handler(signum, frame):
    if _flag["signal"] is not None and signum == signal.SIGINT:
        raise KeyboardInterrupt  # a second Ctrl-C: stop now
    _flag["signal"] = signal.Signals(signum).name


@contextlib.contextmanager
def handling():
    """Within the block, SIGINT and SIGTERM set the flag that :func:`check` reads.

    Outside the main thread (where handlers cannot be installed) the block
    changes nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}
    _flag["signal"] = None
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        _flag["signal"] = None


@contextlib.contextmanager
def immediate(phase: str = ""):
    """Within the block, SIGINT and SIGTERM raise :class:`Interrupted` at once (Python-level work only).

    For work that may stop anywhere, such as compiling the kernels: the
    signal is answered as soon as the interpreter runs again (within a
    second), not after the work.  Where its exception is raised inside a C
    callback, which drops it, the block still ends in :class:`Interrupted`:
    whatever the work raised next, or at the block's end.  A flag set before
    the block raises at its start.  Outside the main thread the block changes
    nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    check(None, phase)
    fired: dict = {}
    done = threading.Event()

    def handler(signum, frame):
        fired["name"], fired["signum"] = signal.Signals(signum).name, signum
        raise Interrupted(None, fired["name"], phase)

    def again() -> None:
        if not done.is_set():
            os.kill(os.getpid(), fired["signum"])

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    old_hook = sys.unraisablehook

    def unraisable(info):
        # ctypes prints the signal's exception it drops with a traceback: the user asked to stop; the
        # signal is sent again shortly, to be raised where the interpreter runs outside the callback (the
        # work may otherwise go on to its end, a minute of compiling), and the block ends in Interrupted
        # below in any case; anything else is printed as before
        if not isinstance(info.exc_value, Interrupted):
            old_hook(info)
        elif not done.is_set():
            timer = threading.Timer(0.2, again)
            timer.daemon = True
            timer.start()

    sys.unraisablehook = unraisable
    try:
        yield
    except Interrupted:
        raise
    except BaseException as exc:
        # the signal's exception raised inside a C callback (Numba's cache hook, under ctypes) is
        # printed and dropped there, and the work then fails on its own: still the user's stop
        if fired:
            raise Interrupted(None, fired["name"], phase) from exc
        raise
    else:
        if fired:        # dropped in a callback and the work went on to its end: the stop still holds
            raise Interrupted(None, fired["name"], phase)
    finally:
        done.set()
        sys.unraisablehook = old_hook
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def sigterm_as_sigint():
    """Within the block, SIGTERM raises :class:`Interrupted` at once, as Ctrl-C raises ``KeyboardInterrupt``.

    The command line's default for every phase of every command: a ``kill``
    ends it like Ctrl-C (exit 130, one line, staging folders removed by the
    blocks that made them) instead of the silent exit 143 of Python's
    default.  :func:`handling` and :func:`immediate` replace it for their
    blocks and put it back.  Outside the main thread the block changes nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise Interrupted(None, signal.Signals(signum).name)

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def check(time_s: float | None = None, phase: str = "") -> None:
    """Raise :class:`Interrupted` if a signal arrived; ``time_s`` is the simulated time reached."""
    name = _flag["signal"]
    if name is not None:
        raise Interrupted(time_s, name, phase)


#: How often a worker looks whether its parent is still there, s (where the system cannot tell it).
PARENT_POLL_S = 1.0


def die_with_parent() -> None:
    """End this (worker) process when its parent ends, however the parent ends (``kill -9`` included).

    The initializer of the worker pools of ``sweep``, ``optimize`` and
    ``sensitivity``: on Linux the kernel sends the worker SIGKILL when its
    parent dies (``PR_SET_PDEATHSIG``); elsewhere a daemon thread polls the
    parent's process id every :data:`PARENT_POLL_S` and ends the worker once
    it has been re-parented.
    """
    import multiprocessing

    spawner = multiprocessing.parent_process()   # the pool's process, known even if it died while this one started
    parent = spawner.pid if spawner is not None and spawner.pid is not None else os.getppid()
    if os.getppid() != parent:
        os._exit(1)
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(1, signal.SIGKILL, 0, 0, 0) == 0:   # PR_SET_PDEATHSIG
            if os.getppid() != parent:                    # the parent died before the call
                os._exit(1)
            return
    except (OSError, AttributeError):
        pass

    def watch():
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="granudamp-parent-watch", daemon=True).start()
