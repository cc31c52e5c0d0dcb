"""The ``granudamp`` command line.

``granudamp run [CASE] [--out DIR] [--set dotted.key=value ...] [--quiet]``
    Run a case (a TOML path or an embedded case name or code; default the
    floor-tile damper) and write its outputs into DIR.
``granudamp cases``
    List the embedded cases, one line each.

Exit codes: 0 success, 2 bad input (one line naming the key), 3 a run that
blew up (its samples so far are written), 130 interrupted.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

from .analytic import commands as analytic_commands

DEFAULT_CASE = "floor_tile"


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit code 2
        self.exit(2, f"granudamp: error: {message}\n")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="granudamp", description="Particle-damper design with a compiled DEM.")
    p.add_argument("--version", action="store_true", help="print the version and exit")
    sub = p.add_subparsers(dest="command", parser_class=_Parser)
    r = sub.add_parser("run", help="run one case and write its outputs")
    r.add_argument("case", nargs="?", default=DEFAULT_CASE,
                   help=f"TOML file or embedded case name/code (default {DEFAULT_CASE})")
    r.add_argument("--out", type=Path, default=None, help="output folder (default runs/<case name>)")
    r.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a case value, e.g. motion.amplitude_m=0.01 (repeatable)")
    r.add_argument("--quiet", action="store_true", help="print only the final summary table")
    r.add_argument("--no-plots", action="store_true", help="skip the PNG figures")
    sub.add_parser("cases", help="list the embedded cases")
    from .study_commands import add_parsers as _study_parsers
    _study_parsers(sub)
    v = sub.add_parser("validate", help="run the verification suite")
    v.add_argument("--quick", action="store_true", help="contact-level problems and three quick dampers")
    v.add_argument("--peers", action="store_true", help="also run LIGGGHTS and YADE on the reference cases")
    v.add_argument("--peers-dir", type=Path, default=None,
                   help="the peers' harness (default: peers/ of the checkout, else ../shared/peers)")
    v.add_argument("--out", type=Path, default=Path("validation"), help="report folder (default validation/)")
    v.add_argument("--json", action="store_true", help="print validation.json to stdout instead of the table")
    analytic_commands.add_parsers(sub)
    return p


def _fail(message: str, code: int = 2) -> int:
    print(f"granudamp: error: {message}", file=sys.stderr)
    return code


def _summary_table(summary: dict):
    from rich.table import Table

    t = Table(title=f"granudamp: {summary['case']}", show_header=True, header_style="bold")
    t.add_column("quantity")
    t.add_column("value", justify="right")

    def fmt(v):
        if v is None:
            return "-"
        if isinstance(v, float):
            return f"{v:.5g}"
        return str(v)

    rows = [("spheres", summary["n_particles"]), ("particle mass (kg)", summary["particle_mass_kg"]),
            ("fill ratio", summary["fill_ratio"]), ("dt (s)", summary["dt_s"]),
            ("steps", summary["steps"]), ("simulated (s)", summary["simulated_s"]),
            ("wall time (s)", summary["wall_s"]), ("particle-steps/s", summary["particle_steps_per_s"]),
            ("settled", summary["settled"]), ("cycles counted", summary["cycles_counted"]),
            ("energy per cycle (J)", summary["energy_per_cycle_J"]),
            ("  std over cycles (J)", summary["energy_per_cycle_std_J"])]
    rows += [(f"  {k.replace('_', ' ')} (J)", v) for k, v in summary["dissipated_by_mechanism_J"].items()]
    rows += [(f"  {k.replace('_', '-')} (J)", v) for k, v in summary["dissipated_by_pair_J"].items()]
    rows += [("collision share", summary["collision_share"]), ("efficiency", summary["efficiency"]),
             ("energy balance residual", summary["energy_balance_residual"])]
    for k, v in rows:
        t.add_row(k, fmt(v))
    return t


def _cmd_cases() -> int:
    from .case import embedded_cases

    for name, path in sorted(embedded_cases().items()):
        data = tomllib.loads(path.read_text())
        print(f"{name:22s} {data.get('code', ''):3s} {data.get('description', '')}")
    return 0


def _cmd_run(args) -> int:
    from rich.console import Console

    from .case import CaseError, load_case
    from .engine import simulate
    from .model import SimulationError
    from .output import write_failure, write_result

    console = Console(stderr=False)
    try:
        case = load_case(args.case, args.overrides)
    except CaseError as exc:
        return _fail(str(exc))
    out = args.out or Path("runs") / case.name
    show_bar = not args.quiet and sys.stdout.isatty()
    try:
        if show_bar:
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn
            with Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                          TextColumn("{task.completed:.4g}/{task.total:.4g} s simulated"),
                          TextColumn("{task.fields[rate]}"), TimeElapsedColumn(),
                          TextColumn("ETA"), TimeRemainingColumn(), console=console) as bar:
                task = bar.add_task(case.name, total=1.0, rate="")
                state = {"t0": None}

                def progress(sim_s, total_s, steps):
                    import time
                    now = time.perf_counter()
                    if state["t0"] is None:
                        state["t0"] = (now, steps)
                    t0, s0 = state["t0"]
                    rate = (steps - s0) / (now - t0) if now > t0 else 0.0
                    bar.update(task, completed=sim_s, total=total_s, rate=f"{rate:,.0f} steps/s")

                result = simulate(case, progress=progress)
        else:
            if not args.quiet:
                print(f"granudamp: running {case.name} ...", flush=True)
            result = simulate(case)
    except CaseError as exc:
        return _fail(str(exc))
    except SimulationError as exc:
        c = exc.context
        write_failure(c["case"], exc.samples, str(exc), out, c["dt_s"], c["spc"], c["warm"],
                      c["counted"], c["radius_m"], c["mass_kg"])
        return _fail(f"{exc} (samples so far written to {out})", 3)
    path = write_result(result, out, plots=not args.no_plots)
    console.print(_summary_table(result.summary))
    if not args.quiet:
        console.print(f"outputs written to {path}/")
    return 0


def _cmd_validate(args) -> int:
    import json

    from rich.console import Console
    from rich.table import Table

    from . import validate

    console = Console(stderr=args.json, width=None if sys.stdout.isatty() else 150)
    say = (lambda msg: console.print(f"[dim]done: {msg}[/dim]")) if not args.json else None
    problems = validate.suite(quick=args.quick, progress=say)
    extra = ""
    if args.peers:
        from . import peers
        try:
            extra = peers.compare(args.peers_dir, args.out.parent / f".{args.out.name}.peers", say)
        except peers.PeerError as exc:
            return _fail(str(exc))
    validate.write_report(problems, args.out, extra)
    data = validate.as_json(problems)
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        t = Table(title="granudamp validate" + (" --quick" if args.quick else ""))
        for col in ("problem", "quantity", "expected", "obtained", "error", "tolerance", "result"):
            t.add_column(col, justify="right" if col in ("expected", "obtained", "error", "tolerance") else "left")
        style = {"pass": "green", "FAIL": "bold red", "info": "dim", "skipped": "yellow"}
        for row in validate.table_rows(problems):
            t.add_row(*row[:-1], f"[{style[row[-1]]}]{row[-1]}[/]")
        console.print(t)
        if extra:
            console.print(extra)
        console.print(f"{data['n_checks']} checks, {data['n_failed']} failed; report in {args.out}/")
    return 0 if data["passed"] else 1


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``granudamp`` command."""
    args = _parser().parse_args(argv)
    if args.version:
        from . import __version__
        print(__version__)
        return 0
    try:
        if args.command == "cases":
            return _cmd_cases()
        if args.command == "run":
            return _cmd_run(args)
        if args.command in ("sweep", "plot"):
            from .study_commands import run as _run_study_command
            return _run_study_command(args)
        if args.command == "validate":
            return _cmd_validate(args)
        if args.command in analytic_commands.COMMANDS:
            return analytic_commands.run(args)
    except KeyboardInterrupt:
        return _fail("interrupted", 130)
    _parser().print_help()
    return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
