"""HTML reports: one self-contained page for a run, study, ``validate``, ``optimize`` or ``sensitivity`` folder.

================  ==========================================================
module            holds
================  ==========================================================
:mod:`.html`      templates, embedded images, number formats, TOML, writing
:mod:`.run`       a run folder: case, summary with units, ledger, warnings, figures, particles
:mod:`.study`     a study folder: sortable table, figures with the optimum, failed points
:mod:`.validate`  a ``validate`` folder: every check and its figure
:mod:`.design`    an ``optimize`` folder (best design, trials) or a ``sensitivity`` folder (indices)
:mod:`.predict`   a ``predict`` folder: stepped sine, modes' added damping, random response
================  ==========================================================

:func:`write_report` tells the kind of a folder from the file that names it
(``summary.json``, ``study.json``, ``validation.json``, ``optimize.json``,
``sensitivity.json``, ``predict.json``) and writes
``report.html`` into it.
"""

from __future__ import annotations

from pathlib import Path

from ..core.errors import CaseError
from ..io.safety import check_output_file
from .html import REPORT, write_page

KINDS = {"summary.json": "run", "study.json": "study", "validation.json": "validate", "optimize.json": "optimize",
         "sensitivity.json": "sensitivity", "predict.json": "predict"}


def folder_kind(folder) -> str:
    """``run``, ``study``, ``validate``, ``optimize``, ``sensitivity`` or ``predict`` (:class:`CaseError` naming
    the folder otherwise)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise CaseError(f"dir: {folder} is not a folder")
    for name, kind in KINDS.items():
        if (folder / name).is_file():
            return kind
    raise CaseError(f"dir: {folder} is not a run, study, validate, optimize, sensitivity or predict folder of "
                    f"granudamp (no {', '.join(KINDS)})")


def report_page(folder) -> str:
    """The HTML of a folder's report."""
    kind = folder_kind(folder)
    if kind == "run":
        from .run import run_page
        return run_page(folder)
    if kind == "study":
        from .study import study_page
        return study_page(folder)
    if kind == "validate":
        from .validate import validate_page
        return validate_page(folder)
    if kind == "predict":
        from .predict import predict_page
        return predict_page(folder)
    from . import design
    return design.optimize_page(folder) if kind == "optimize" else design.sensitivity_page(folder)


def write_report(folder, out=None, overwrite: bool = False) -> Path:
    """Write the report of ``folder`` to ``out`` (default ``<folder>/report.html``); returns its path.

    Checked before the page is made (:class:`~granudamp.io.safety.OutputError`, one line): ``out`` must not
    be a folder, and an existing page is replaced only when granudamp wrote it (its folder's manifest lists
    it) or with ``overwrite``; a user's own ``report.html`` in a run made with ``--no-report`` stays.
    """
    kind = folder_kind(folder)
    if out is None:
        target = check_output_file(Path(folder) / REPORT, overwrite, key="dir")
    else:
        target = check_output_file(Path(out), overwrite, key="--out")
    html = report_page(folder)
    return write_page(html, target, kind if out is None else None)


__all__ = ["KINDS", "REPORT", "folder_kind", "report_page", "write_report"]
