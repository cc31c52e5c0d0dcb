"""``granudamp predict CASE --damper MAP``: a structure's steady response with the damper, from its map, in seconds.

CASE is a coupled case (its ``[structure]``, ``[container]`` and ``[load]``);
MAP is an ``apparent_mass.parquet`` of ``granudamp characterize`` (or its
folder).  For the case's sine load (``harmonic_force``, ``sine_sweep`` or
``base_harmonic``), over ``--band F0,F1`` (default the sweep's, or the map's
frequencies) in ``--steps`` frequencies, the harmonic balance at the attachment
gives the attachment's amplitude on the way up and on the way down, the jumps
between branches, the bare structure's (the container's mass only), the peak
reduction and the damping added to each mode in the band.  ``--psd FILE``
adds the response to a random base acceleration (a CSV table of
``frequency_hz`` and ``psd_g2_hz`` or ``psd_m2_s4_hz``), by equivalent
linearisation.  It writes ``predict.json``, ``predict.png``, ``random.png``
and ``report.html`` to ``--out`` (default ``predict/<case>``).  Outside the
map's amplitudes or frequencies it refuses; it never extrapolates.
(:mod:`granudamp.studies.predict`.)
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from .common import add_set_option, fail, whole

NAME = "predict"


def _band(text: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: two frequencies F0,F1 in Hz") from None
    if not (0 < a < b < math.inf):
        raise argparse.ArgumentTypeError(f"{text!r}: need 0 < F0 < F1")
    return a, b


def add_parser(sub) -> None:
    s = sub.add_parser(NAME, help="a structure's steady response with the damper, from its apparent-mass map")
    s.add_argument("case", help="coupled case file or embedded case ([structure] and a sine [load])")
    s.add_argument("--damper", type=Path, required=True, metavar="MAP",
                   help="apparent_mass.parquet of granudamp characterize, or its folder")
    s.add_argument("--band", type=_band, default=None, metavar="F0,F1", help="frequency band, Hz")
    s.add_argument("--steps", type=whole(2, 100000), default=200, help="frequencies in the band (default 200)")
    s.add_argument("--psd", type=Path, default=None, metavar="FILE",
                   help="random base acceleration: CSV of frequency_hz and psd_g2_hz (or psd_m2_s4_hz)")
    s.add_argument("--out", type=Path, default=None, help="output folder (default predict/<case name>)")
    s.add_argument("--no-plots", action="store_true", help="skip the figures")
    s.add_argument("--no-report", action="store_true", help="skip report.html")
    add_set_option(s)


def run(args) -> int:
    from ..case.load import load_case
    from ..core.errors import CaseError
    from ..io.atomic import StagingDir
    from ..io.safety import check_output_folder, output_lock
    from ..studies.predict import figures, predict, read_map, read_psd

    try:
        case = load_case(args.case, args.overrides)
        table = read_map(args.damper)
        psd = read_psd(args.psd) if args.psd is not None else None
        out = check_output_folder(args.out or Path("predict") / case.name, False)
        pred = predict(case, table, args.band, args.steps, psd)
    except CaseError as exc:
        return fail(str(exc))
    data = pred.data
    data["map"] = str(args.damper)
    with output_lock(out):       # written whole, through a staging folder, as run writes its folder
        with StagingDir(out, "predict") as stage:
            (stage.path / "predict.json").write_text(json.dumps(data, indent=1) + "\n")
            if not args.no_plots:
                figures(stage.path, pred)
        stage.commit()
        if not args.no_report:
            from ..report import write_report
            write_report(out)
    if pred.sweep is not None:
        modes = "; ".join(f"mode {m['mode']} ({m['frequency_hz']:.4g} Hz): added damping ratio "
                          f"{m['added_damping_ratio']:.3g}" for m in data["modes"])
        print(f"predict {case.name}: {args.steps} frequencies in {data['solve_s']:.3g} s; attachment peak "
              f"{data['peak_bare_m']:.4g} m bare, {data['peak_m']:.4g} m with the damper (bare over damped "
              f"{data['peak_reduction']:.3g}); {len(data['jumps_up_hz']) + len(data['jumps_down_hz'])} jump(s)"
              + (f"; {modes}" if modes else ""))
    if pred.random is not None:
        r = data["random"]
        print(f"predict {case.name}: random base acceleration {r['input_rms_m_s2']:.4g} m/s² RMS in "
              f"{r['solve_s']:.3g} s: attachment {r['bare_rms_acceleration_m_s2']:.4g} m/s² RMS bare, "
              f"{r['rms_acceleration_m_s2']:.4g} m/s² with the damper ({r['iterations']} iteration(s))")
    print(f"predict {case.name}: {out / 'predict.json'}")
    return 0
