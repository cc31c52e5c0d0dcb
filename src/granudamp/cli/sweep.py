"""``granudamp sweep STUDY [--out DIR] [--quick] [--workers N] [--scheduler ADDRESS] [--only KEY=V,...]``.

Runs a study (a TOML path or an embedded study name) into DIR, skipping the
points already stored there (``--only`` runs a slice of the grid first: its
rows are the whole study's, so a later run without it does the rest), and
writes the figures and ``report.html`` at the end;
``granudamp sweep --list`` lists the embedded studies.  Bad input (unknown
dotted key, wrong type, empty axis, unreachable scheduler) prints one line
``granudamp: error: <key>: <problem>`` and returns 2; Ctrl-C keeps every
finished run (rerun the same command to resume).
"""

from __future__ import annotations

import sys
import time
import tomllib
from pathlib import Path

from .common import check_workers_and_timeout, fail

NAME = "sweep"
INTERRUPTED = "interrupted (finished runs are stored; rerun the same command to resume)"


def add_parser(sub) -> None:
    s = sub.add_parser(NAME, help="run a parameter study (resumable)")
    s.add_argument("study", nargs="?", help="study TOML file or embedded study name")
    s.add_argument("--out", type=Path, default=None,
                   help="results folder (default studies/<name>, or studies/<name>_quick with --quick)")
    s.add_argument("--quick", action="store_true", help="the study's reduced size")
    s.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: CPUs; 0: in this process)")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run on an existing Dask scheduler, e.g. tcp://host:8786")
    s.add_argument("--connect-timeout", type=float, default=5.0, metavar="SECONDS",
                   help="how long to try to reach the scheduler (default 5)")
    s.add_argument("--retry-failed", action="store_true", help="run failed points again")
    s.add_argument("--keep-series", action="store_true",
                   help="also write each run's timeseries.h5 and summary.json under DIR/series/")
    s.add_argument("--no-plots", action="store_true", help="skip the figures at the end")
    s.add_argument("--no-report", action="store_true", help="skip report.html at the end")
    s.add_argument("--list", action="store_true", help="list the embedded studies")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.add_argument("--only", action="append", default=None, metavar="KEY=V1,V2",
                   help="run only the points with these values of an axis (repeatable; the rows are the "
                        "whole study's, so a later run without it does the rest)")
    s.add_argument("--dry-run", action="store_true",
                   help="only estimate: points to run and their CPU time (the planner's, an upper bound)")


def list_studies() -> int:
    """Print the embedded studies, one line each."""
    from ..studies import embedded_studies

    for name, path in sorted(embedded_studies().items()):
        print(f"{name:32s} {tomllib.loads(path.read_text()).get('description', '')}")
    return 0


def run(args) -> int:
    """Run the study; Ctrl-C and SIGTERM stop it with every finished run stored (exit 130)."""
    import contextlib
    import signal

    from ..core import interrupt

    def _terminate(signum, frame):
        raise KeyboardInterrupt

    # in this process (--workers 0) the compiled loop is stopped between windows; with worker
    # processes the runner stops them, and no interrupted point is stored as failed
    guard = interrupt.handling() if args.workers == 0 else contextlib.nullcontext()
    old = signal.signal(signal.SIGTERM, _terminate) if args.workers != 0 else None
    try:
        with guard:
            return _sweep(args)
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


def dry_run(study, out: Path, only: dict | None = None) -> int:
    """Print the points still to run and the planner's CPU-time estimate of them (one core each)."""
    from ..studies.design import points_left

    todo, cpu = points_left(study, out, only)
    print(f"{study.name}: {len(todo)} of {len(study.select(only))} point(s) to run, about {cpu / 3600:.3g} CPU hours "
          f"(planner estimate, counting to max_cycles)")
    return 0


def line_progress(log, heading: str, out: Path):
    """``on_start`` and ``on_row`` for :func:`granudamp.studies.run_study` that print one line each."""
    t0 = time.perf_counter()

    def start(n, skipped):
        log(f"granudamp: {heading}: {n} run(s) to do, {skipped} already in {out}")

    def row(r, done, failed, total):
        eta = (time.perf_counter() - t0) / done * (total - done)
        log(f"  {done}/{total} done, {failed} failed, ETA {eta:.0f} s"
            + ("" if r["status"] == "ok" else f"  ({r['key']}: {r['error']})"))
    return start, row


def generated_study_command(args, study, default_root: str, prefix: str, body) -> int:
    """What ``soften`` and ``characterize`` share around the study they build: its folder (``--out``, or
    ``<default_root>/<study name less prefix>``), checked and locked while it runs, ``--dry-run``, and a
    progress log (silent with ``--quiet``).  ``body(study, out, log)`` runs it and returns the exit code.
    """
    from ..io.safety import output_lock
    from ..studies import StudyError, check_results_folder, study_meta

    out = args.out or Path(default_root) / study.name.removeprefix(prefix)
    try:
        check_results_folder(out, study_meta(study))
    except StudyError as exc:
        return fail(str(exc))
    with output_lock(Path(out).resolve()):   # a second command into the same folder is refused while one runs
        if args.dry_run:
            return dry_run(study, out)
        log = (lambda msg: None) if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
        return body(study, out, log)


def run_with_lines(study, out: Path, args, heading: str, log):
    """Run a study's points (the scheduler's ``args.scheduler`` or ``args.workers`` local processes) with
    one progress line each: the runs of ``soften`` and ``characterize``.  Returns the whole table.

    Raises
    ------
    StudyError
        The scheduler cannot be reached.
    """
    from ..studies import run_study, scheduler_client

    client = scheduler_client(args.scheduler) if args.scheduler else None
    start, row = line_progress(log, heading, out)
    try:
        return run_study(study, out, workers=args.workers, client=client, on_row=row, on_start=start)
    finally:
        if client is not None:
            client.close()


def _sweep(args) -> int:
    from ..core.errors import CaseError
    from ..studies import StudyError, check_results_folder, load_study, parse_only, study_meta

    if args.list:
        return list_studies()
    if not args.study:
        return fail("study: give a study file or embedded study name (granudamp sweep --list)")
    bad = check_workers_and_timeout(args.workers, args.connect_timeout)
    if bad is not None:
        return bad
    try:
        study = load_study(args.study, quick=args.quick)
    except CaseError as exc:  # StudyError is a CaseError
        return fail(str(exc))
    out = args.out or Path("studies") / study.name
    try:
        only = parse_only(study, args.only)
        check_results_folder(out, study_meta(study))
    except StudyError as exc:
        return fail(str(exc))
    from ..studies.soften import check_of_study

    why = check_of_study(study, out)     # softened contacts need their check stored beside the rows
    if why is not None:
        return fail(why)
    from ..io.safety import output_lock

    with output_lock(Path(out).resolve()):   # a second sweep into the same folder is refused while one runs
        if args.dry_run:
            return dry_run(study, out, only)
        return _run(args, study, out, only)


def _run(args, study, out: Path, only) -> int:
    """Run the points still to do, then the figures and the report (the folder locked)."""
    from ..studies import StudyError, run_study

    client = None
    if args.scheduler:
        from ..studies import scheduler_client

        try:
            client = scheduler_client(args.scheduler, args.connect_timeout)
        except StudyError as exc:
            return fail(str(exc))
    show = not args.quiet and sys.stderr.isatty()
    log = (lambda *a: None) if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))

    def note(line: str) -> None:    # a continuation on another machine: said even with --quiet
        print(f"granudamp: note: {line}", file=sys.stderr, flush=True)
    try:
        if show:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )
            with Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                          TextColumn("runs, [red]{task.fields[failed]} failed"),
                          TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(),
                          transient=False) as bar:
                task = bar.add_task(study.name, total=None, failed=0)

                def start(n, skipped):
                    bar.update(task, total=n)
                    if skipped:
                        bar.console.print(f"{skipped} point(s) already in {out}, skipped")

                def row(r, done, failed, total):
                    bar.update(task, completed=done, failed=failed)
                    if r["status"] != "ok":
                        bar.console.print(f"[red]failed[/red] {r['key']}: {r['error']}")

                df = run_study(study, out, workers=args.workers, client=client,
                               retry_failed=args.retry_failed, keep_series=args.keep_series,
                               on_row=row, on_start=start, only=only, on_note=note)
        else:
            start, row = line_progress(log, study.name, out)
            df = run_study(study, out, workers=args.workers, client=client,
                           retry_failed=args.retry_failed, keep_series=args.keep_series,
                           on_row=row, on_start=start, only=only, on_note=note)
    finally:
        if client is not None:
            client.close()
    n_ok = int((df["status"] == "ok").sum()) if len(df) else 0
    n_bad = len(df) - n_ok
    if not args.no_plots:
        from ..studies.plots import plot_study

        figs = plot_study(out)
        if figs and not args.quiet:
            log(f"figures written to {out / 'figures'}/")
    if not args.no_report and len(df):
        from ..report import write_report

        log(f"report {write_report(out)}")
    print(f"{study.name}: {n_ok} ok, {n_bad} failed, table {out / 'results.parquet'}")
    return 0
