"""``granudamp characterize CASE``: the damper's apparent-mass map M*(ω, X) from DEM, as a resumable study.

The case's harmonic motion runs at every ``--amplitudes`` x ``--frequencies``
point over ``--seeds`` filling seeds (``--out``, default
``characterize/<case>``; ``--workers``, ``--scheduler``, ``--dry-run``), each
counted until steady unless ``--cycles`` fixes the count.  ``--around CASE``
chooses the amplitudes and frequencies not given around the modes of the
structure that will carry the damper
(:func:`granudamp.studies.characterize.auto_grid`).  It writes
``apparent_mass.parquet`` (:data:`granudamp.studies.characterize.COLUMNS`),
``apparent_mass.png`` (M′/M_p and M″/M_p against Γ at each frequency) and
the study's ``report.html`` with the map's figure.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .common import add_set_option, fail, numbers, whole
from .sweep import generated_study_command, run_with_lines

NAME = "characterize"


_POSITIVE = numbers(lambda v: 0.0 < v < float("inf"), "every value must be a positive number")


def add_parser(sub) -> None:
    s = sub.add_parser(NAME, help="the damper's apparent-mass map M*(frequency, amplitude) from DEM runs")
    s.add_argument("case", help="case TOML file or embedded case name (harmonic motion, no structure)")
    s.add_argument("--amplitudes", type=_POSITIVE, default=None, metavar="A1,A2,...",
                   help="amplitudes of the container's harmonic motion, m")
    s.add_argument("--frequencies", type=_POSITIVE, default=None, metavar="F1,F2,...", help="frequencies, Hz")
    s.add_argument("--around", default=None, metavar="CASE",
                   help="a coupled case (structure and sine load): choose the amplitudes and frequencies not "
                        "given around the modes its load reaches")
    s.add_argument("--seeds", type=whole(2, 1000), default=3,
                   help="filling seeds per point (default 3; their spread is the standard error)")
    s.add_argument("--cycles", type=whole(1, 10000), default=None,
                   help="counted cycles of every run (default: counted until steady, at least 3)")
    s.add_argument("--out", type=Path, default=None, help="results folder (default characterize/<case name>)")
    s.add_argument("--workers", type=whole(0, 4096), default=None,
                   help="local worker processes (default: CPUs; 0: in this process)")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS", help="an existing Dask scheduler")
    s.add_argument("--no-plots", action="store_true", help="skip apparent_mass.png")
    s.add_argument("--no-report", action="store_true", help="skip report.html (the study's page, with the map)")
    s.add_argument("--quiet", action="store_true", help="no progress lines")
    s.add_argument("--dry-run", action="store_true",
                   help="only estimate: the runs still to do and their CPU time (the planner's, an upper bound)")
    add_set_option(s)


def run(args) -> int:
    """Run the map's points (resumable), reduce them to the map, write it."""
    from ..studies import StudyError
    from ..studies.characterize import characterize_study

    amps, freqs = args.amplitudes, args.frequencies
    if args.around is not None and (amps is None or freqs is None):
        from ..case.load import load_case
        from ..core.errors import CaseError
        from ..studies.characterize import auto_grid

        try:
            f_auto, a_auto, info = auto_grid(load_case(args.case, args.overrides), load_case(args.around))
        except (CaseError, StudyError) as exc:
            return fail(str(exc))
        amps, freqs = amps or a_auto, freqs or f_auto
        print(f"characterize: the grid around {args.around}'s mode(s) at "
              f"{', '.join(f'{f:.4g}' for f in info['modes_hz'])} Hz (particles about {info['particle_mass_kg']:.3g} "
              f"kg): --frequencies {','.join(f'{f:g}' for f in freqs)} --amplitudes "
              f"{','.join(f'{a:g}' for a in amps)}", file=sys.stderr)
    if amps is None or freqs is None:
        return fail(f"{'--amplitudes' if amps is None else '--frequencies'}: give the grid, or --around a "
                    f"coupled case to choose it")
    try:
        study = characterize_study(args.case, amps, freqs, args.seeds, args.overrides, args.cycles)
    except StudyError as exc:
        return fail(str(exc))
    return generated_study_command(args, study, "characterize", "characterize_",
                                   lambda study, out, log: _run(args, study, out, log))


def _run(args, study, out: Path, log) -> int:
    from ..studies import StudyError
    from ..studies.characterize import MAP_FILE, write_map

    try:
        df = run_with_lines(study, out, args, f"characterize {args.case}", log)
    except StudyError as exc:
        return fail(str(exc))
    table = write_map(out, df, plots=not args.no_plots)
    if not args.no_report:
        from ..report import write_report
        write_report(out)
    n_bad = int((df["status"] != "ok").sum()) if len(df) else 0
    print(f"characterize {args.case}: {len(table)} point(s) of the map ({n_bad} run(s) failed), "
          f"{out / MAP_FILE}")
    return 0
