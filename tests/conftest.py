"""Shared fixtures; the model-building helpers are in ``support.py``.

The suite leaves the checkout as it found it: :func:`checkout_unchanged`
records ``git status`` (untracked and ignored files included) before the
first test and fails the session if anything but caches changed by the end.
"""

import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

from support import STEEL

# A job started in the background of a non-interactive shell (``pytest ... &``, nohup, some CI runners)
# inherits SIGINT ignored, and so would every granudamp the tests start: Ctrl-C is then ignored, as
# Unix means it to be, and the tests that send it see exit 0.  The suite's own handler is reset to
# SIG_DFL in each child at exec, so the children answer SIGINT as a terminal's foreground job does.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

ROOT = Path(__file__).resolve().parents[1]
#: What the tools leave in a checkout, all git-ignored: Python's and Numba's caches, pytest's, hypothesis's
#: (``.hypothesis/`` ignores itself), ruff's and import-linter's.
CACHES = ("__pycache__/", ".pytest_cache/", ".hypothesis/", ".ruff_cache/", ".import_linter_cache/")
CACHE_SUFFIXES = (".pyc", ".nbi", ".nbc")

def checkout_status(root: Path = ROOT) -> list[str] | None:
    """``git status --porcelain`` of ``root`` with untracked and ignored files, caches left out (None: not a
    git checkout, or no git)."""
    try:
        top = subprocess.run(["git", "-C", str(root), "rev-parse", "--show-toplevel"], capture_output=True,
                             text=True, timeout=60)
        if top.returncode != 0 or Path(top.stdout.strip()).resolve() != root.resolve():
            return None
        res = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=all", "--ignored",
                              "--", ".", ":(exclude).venv", ":(exclude)venv"], capture_output=True, text=True,
                             timeout=300)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if res.returncode != 0:
        return None
    return sorted(line for line in res.stdout.splitlines()
                  if not any(c in line for c in CACHES) and not line.endswith(CACHE_SUFFIXES)
                  and ".egg-info/" not in line)


def pytest_xdist_auto_num_workers(config):
    """``-n auto``: one worker more than the cores, at most 4.

    Many tests wait on processes of their own (a signal sent mid-run, a killed runner, a browser),
    so one more worker than the cores (CI has 2) keeps both busy.
    """
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return max(2, min(4, cores + 1))


def pytest_configure(config):
    """With workers, compile the kernels once here, before they start, where this source has no cache yet.

    Otherwise every worker compiles the same kernels at once at the start (a fresh CI machine),
    each slower for the others.  One short coupled run of the cable compiles both loops, the
    coupled one and the prescribed-motion one its settling uses; the workers load them from the
    cache (:mod:`granudamp.core.cache`).
    """
    if hasattr(config, "workerinput") or config.getoption("numprocesses", None) in (None, 0, "0"):
        return
    from granudamp.core import cache

    if cache.is_compiled():
        return
    with tempfile.TemporaryDirectory(prefix="granudamp-compile-") as tmp:
        res = subprocess.run([sys.executable, "-m", "granudamp", "run", "cable_ring_damper", "--out",
                              str(Path(tmp) / "c"), "--quiet", "--no-report", "--set", "structure.duration_s=0.02",
                              "--set", "structure.window_s=0.01", "--set", "filling.settle_max_s=0.02", "--set",
                              "filling.settle_min_s=0"], capture_output=True, text=True, timeout=1800)
    if res.returncode != 0:     # the workers compile for themselves; the tests that run it will fail and say why
        last = (res.stderr.strip().splitlines() or ["no output"])[-1]
        config.issue_config_time_warning(pytest.PytestConfigWarning(
            f"compiling the kernels before the workers failed (exit {res.returncode}): {last}"), stacklevel=2)


#: the files that take longest (seconds on CI's 2 cores, measured): the workers take them first, so that
#: none is left running one of them alone at the end
LONGEST = {"verify/test_validate.py": 110, "cli/test_run.py": 80, "studies/test_studies.py": 70,
           "structures/test_coupled.py": 70, "test_docs_commands.py": 70, "cli/test_interrupt.py": 65,
           "sim/test_threads.py": 55, "cli/test_render.py": 55, "report/test_browser.py": 50,
           "design/test_search.py": 40, "test_docs.py": 25, "sim/test_reproducibility.py": 25,
           "cli/test_mesh_check.py": 25, "test_engine.py": 25, "test_notebooks.py": 20}


def pytest_collection_modifyitems(config, items):
    """The longest files first (a stable sort: each file's tests keep their order)."""
    def weight(item) -> int:
        rel = Path(str(item.fspath)).resolve().relative_to(ROOT / "tests").as_posix()
        return -LONGEST.get(rel, 0)

    items.sort(key=weight)


@pytest.fixture(scope="session", autouse=True)
def checkout_unchanged():
    """Fail the session if a test wrote into (or removed from) the checkout."""
    before = checkout_status()
    if before is None:
        yield
        return
    yield
    after = checkout_status()
    changed = sorted(set(after or []) ^ set(before))
    assert not changed, ("the tests changed the checkout (write into tmp_path, never the working folder): "
                         + ", ".join(changed[:20]))


@pytest.fixture
def steel():
    return STEEL
