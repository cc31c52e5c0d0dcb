"""``granudamp soften CASE``: the check a user runs before trusting softened contacts.

The case runs at each stiffness scale (``--scales``, default 1, 0.1, 0.01,
0.001) over ``--seeds`` filling seeds (or once, from a start no seed
changes, counting at least 3 cycles), as a resumable study (``--out``,
default ``soften/<case>``; ``--workers``, ``--scheduler``).  It prints and
writes (``soften.json``, ``soften.png``, the rows in ``results.parquet``)
the energy per cycle and the collision share with their standard errors,
the largest overlap δ/R and the speed-up (CPU time) at each scale, and
recommends the smallest scale within ``--tol`` (default 3 %) of full
stiffness allowing 2 standard errors, or says why none qualifies
(:func:`granudamp.analysis.softening.recommend`).
"""

from __future__ import annotations

from pathlib import Path

from ..analysis.softening import DEFAULT_SCALES, DEFAULT_TOL
from .common import add_set_option, fail, numbers, whole
from .sweep import generated_study_command, run_with_lines

NAME = "soften"
_SCALES = numbers(lambda v: 0.0 < v <= 1.0, "every scale must be in (0, 1]")


def _fraction(text: str) -> float:
    import argparse

    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (0.0 < v < 1.0):
        raise argparse.ArgumentTypeError(f"{text!r}: a relative tolerance in (0, 1), e.g. 0.03")
    return v


def add_parser(sub) -> None:
    s = sub.add_parser(NAME, help="measure what softened contacts change on a case, and recommend a scale")
    s.add_argument("case", help="case TOML file or embedded case name")
    s.add_argument("--scales", type=_SCALES, default=list(DEFAULT_SCALES), metavar="S1,S2,...",
                   help="stiffness scales to measure, in (0, 1] (default 1,0.1,0.01,0.001; 1 is always run)")
    s.add_argument("--seeds", type=whole(2, 1000), default=3,
                   help="filling seeds per scale (default 3; their spread is the standard error)")
    s.add_argument("--cycles", type=whole(1, 10000), default=None,
                   help="counted cycles of every run (default the case's own)")
    s.add_argument("--tol", type=_fraction, default=DEFAULT_TOL,
                   help=f"relative change allowed beyond 2 standard errors (default {DEFAULT_TOL:g})")
    s.add_argument("--out", type=Path, default=None, help="results folder (default soften/<case name>)")
    s.add_argument("--workers", type=whole(0, 4096), default=None,
                   help="local worker processes (default: CPUs; 0: in this process)")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS", help="an existing Dask scheduler")
    s.add_argument("--no-plots", action="store_true", help="skip soften.png")
    s.add_argument("--quiet", action="store_true", help="no progress lines")
    s.add_argument("--dry-run", action="store_true",
                   help="only estimate: the runs still to do and their CPU time (the planner's, an upper bound)")
    add_set_option(s)


def run(args) -> int:
    """Run the check (resumable: finished runs are kept), judge it, print and write the table."""
    from ..studies import StudyError
    from ..studies.soften import soften_study

    try:
        study = soften_study(args.case, args.scales, args.seeds, args.overrides, args.cycles)
    except StudyError as exc:
        return fail(str(exc))
    return generated_study_command(args, study, "soften", "soften_",
                                   lambda study, out, log: _run(args, study, out, log))


def _run(args, study, out: Path, log) -> int:
    from ..core import cache
    from ..studies import StudyError
    from ..studies.soften import write_check

    if not cache.is_compiled():    # compile here, once, so that no run's time (the speed-up) includes it
        from ..case.load import validate_case
        from ..engine import build_compiled

        first = study.points()[0]["case"]
        data = {k: v for k, v in first.items() if k != "base_dir"}
        build_compiled(validate_case(data, first.get("base_dir", ".")), announce=lambda m: log(f"granudamp: {m}"))
    per = "one matched start" if len(study.spec.axes) == 1 else f"{args.seeds} seeds"
    try:
        df = run_with_lines(study, out, args, f"soften {args.case} (each scale x {per})", log)
    except StudyError as exc:
        return fail(str(exc))
    try:
        data = write_check(out, df, args.tol, plots=not args.no_plots)
    except StudyError as exc:
        return fail(str(exc))
    _print(data)
    print(f"soften {args.case}: {data['conclusion']}; table {out / 'soften.json'}")
    return 0


def _print(data: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    ref = data["scales"][0]
    verdict = {v["scale"]: v for v in data["verdicts"]}
    t = Table(title="softened contacts against full stiffness", header_style="bold")
    for c in ("scale", "energy per cycle (J) ± SE", "change", "collision share ± SE", "change", "max δ/R",
              "speed-up", "verdict"):
        t.add_column(c, justify="right" if c != "verdict" else "left")
    for r in data["scales"]:
        v = verdict.get(r["scale"])
        t.add_row(f"{r['scale']:g}", f"{r['energy_per_cycle_J']:.5g} ± {r['energy_per_cycle_se_J']:.2g}",
                  "" if v is None else f"{100 * v['energy_change']:+.1f} %",
                  f"{r['collision_share']:.4g} ± {r['collision_share_se']:.2g}",
                  "" if v is None else f"{100 * v['share_change']:+.1f} %",
                  f"{r['max_overlap_ratio']:.3g}", f"{ref['cpu_s'] / r['cpu_s']:.3g}×",
                  "reference" if v is None else ("within" if v["ok"] else "refused"))
    con = Console()
    con.print(t)
    for v in data["verdicts"]:   # the refusals, with their reasons (a scale whose runs failed is only here)
        if not v["ok"]:
            con.print(f"  ×{v['scale']:g} refused: {v['why']}", soft_wrap=True)
