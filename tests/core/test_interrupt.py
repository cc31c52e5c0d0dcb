"""Signals and process lifetimes: workers end with their parent, however the parent ends."""

import os
import signal
import subprocess
import sys
import time

import pytest

PARENT = """
import concurrent.futures as cf, multiprocessing, os, sys, time
from granudamp.core.interrupt import die_with_parent

def pid_then_sleep(_):
    return os.getpid()

def sleep(_):
    time.sleep(120)

if __name__ == "__main__":
    pool = cf.ProcessPoolExecutor(max_workers=2, mp_context=multiprocessing.get_context("spawn"),
                                  initializer={init})
    pids = set(pool.map(pid_then_sleep, range(8)))
    for _ in range(2):
        pool.submit(sleep, 0)
    pids |= {p.pid for p in multiprocessing.active_children()}   # a worker still starting too
    print(" ".join(map(str, sorted(pids))), flush=True)
    time.sleep(120)
"""


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as fh:   # a zombie (dead, not yet reaped by init) counts as gone
        return fh.read().split(")")[-1].split()[0] != "Z"


def test_a_worker_whose_parent_died_while_it_started_ends_at_once(tmp_path):
    # the parent killed while a worker imports: its initializer finds itself re-parented and ends
    code = ("import multiprocessing, os\n"
            "from granudamp.core import interrupt\n"
            "class Gone:\n"
            "    pid = 999999999\n"
            "multiprocessing.parent_process = lambda: Gone()\n"
            "interrupt.die_with_parent()\n"
            "print('still here')\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert res.returncode == 1 and "still here" not in res.stdout, res


def test_workers_die_with_a_parent_killed_by_sigkill(tmp_path):
    # formerly kill -9 of a sweep or optimize left its workers running (here: a 120 s task each)
    script = tmp_path / "parent.py"
    script.write_text(PARENT.replace("{init}", "die_with_parent"))
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        pids = [int(x) for x in parent.stdout.readline().split()]
        assert pids and all(_alive(p) for p in pids)
    finally:
        os.kill(parent.pid, signal.SIGKILL)
        parent.wait()
    t0 = time.time()
    while any(_alive(p) for p in pids) and time.time() - t0 < 10:
        time.sleep(0.1)
    assert not [p for p in pids if _alive(p)], "a worker outlived its parent"


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")     # ctypes' report of the drop
def test_a_signal_dropped_inside_a_c_callback_still_stops_the_block():
    """ctypes drops an exception raised in a callback (Numba's cache hook does this when a signal arrives
    while compiling): the block must still end in Interrupted, whatever the work does next, and the user
    sees no traceback of the dropped one."""
    import ctypes

    from granudamp.core.interrupt import Interrupted, immediate

    callback = ctypes.CFUNCTYPE(None)(lambda: os.kill(os.getpid(), signal.SIGINT) or time.sleep(0.05))

    def work_that_fails_after():
        callback()                    # the signal's exception is raised and dropped in here
        raise RuntimeError("no compiled object yet")

    with pytest.raises(Interrupted) as info, immediate("while compiling the kernels"):
        work_that_fails_after()
    assert info.value.signal_name == "SIGINT" and isinstance(info.value.__cause__, RuntimeError)
    with pytest.raises(Interrupted), immediate("while compiling the kernels"):
        callback()                    # dropped, and the work goes on to its end
    # ctypes prints what it drops through sys.unraisablehook, which pytest replaces: look from a plain process
    code = ("import ctypes, os, signal, time\n"
            "from granudamp.core.interrupt import Interrupted, immediate\n"
            "cb = ctypes.CFUNCTYPE(None)(lambda: os.kill(os.getpid(), signal.SIGINT) or time.sleep(0.05))\n"
            "try:\n    with immediate('while compiling the kernels'):\n        cb()\n"
            "except Interrupted:\n    print('stopped')\n")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert res.stdout.strip() == "stopped" and "Traceback" not in res.stderr, res.stderr
    # without a signal the block leaves the work's own errors alone
    with pytest.raises(RuntimeError), immediate("while compiling the kernels"):
        raise RuntimeError("a real failure")
