"""Shared fixtures; the model-building helpers are in ``support.py``.

The suite leaves the checkout as it found it: :func:`checkout_unchanged`
records ``git status`` (untracked and ignored files included) before the
first test and fails the session if anything but caches changed by the end.
"""

import signal
import subprocess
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
