"""``granudamp report DIR [--out FILE]``: the self-contained HTML page of a folder granudamp wrote.

A run, study, validate, optimize, sensitivity or predict folder.

The folder's kind is told by the file that names it (``summary.json``,
``study.json``, ``validation.json``, ``optimize.json``, ``sensitivity.json``);
the page goes to ``DIR/report.html``.
"""

from __future__ import annotations

from pathlib import Path

NAME = "report"


def add_parser(sub) -> None:
    p = sub.add_parser(NAME, help="write the HTML report of a run, study, validate, optimize, sensitivity or "
                                  "predict folder")
    p.add_argument("dir", type=Path, help="a folder written by granudamp run, sweep, validate, optimize, sensitivity "
                                          "or predict")
    p.add_argument("--out", type=Path, default=None,
                   help="the page to write (default DIR/report.html); an existing file is replaced only if "
                        "granudamp wrote it")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the page even if granudamp did not write it")


def run(args) -> int:
    from ..report import write_report

    print(write_report(args.dir, args.out, args.overwrite))
    return 0
