"""The harmonic balance on the damper's apparent-mass map, checked against two-way coupled DEM of the same damper.

For each check, the damper's map (``granudamp characterize``, one per damper
mass) and a stepped sine of the coupled structure carrying the same damper
(``granudamp sweep`` of a study over the damper mass, the load level, the
frequency and the filling seed: each frequency run from rest and read over its
last quarter, ``steady_amplitude_m``) are run; then ``granudamp predict``'s
solver (:func:`granudamp.studies.predict.predict`) gives the steady attachment
amplitude at the same frequencies from the map alone.  The comparison is made
at every frequency and at the coupled DEM's resonance (its largest mean), with
the DEM's standard error over the seeds.

    python3 benchmarks/harmonic_check.py run sdof_box [--work DIR] [--workers 2] [--only filling.seed=1,2]
    python3 benchmarks/harmonic_check.py compare                                   # check.json from stored data
    python3 benchmarks/harmonic_check.py insitu RUN_FOLDER FREQUENCY_HZ               # M* in a coupled run

``run`` copies the maps and the coupled rows (the columns the check reads) into
``docs/data/harmonic_check/<check>/``; ``compare`` recomputes
``docs/data/harmonic_check/check.json`` from them, which
``python3 docs/make_docs.py`` turns into the table ``harmonic_check`` of
docs/coupling.md (tests/test_harmonic_check.py checks that the stored JSON is
what ``compare`` gives).
"""

from __future__ import annotations

import argparse
import json
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
STORED = ROOT / "docs" / "data" / "harmonic_check"

#: Each check: the damper's case (prescribed motion), the coupled case and its stepped-sine study, the
#: damper-mass key and values (one map each), the map's grid, and a softened scale with the checks that allow it.
CHECKS = {
    "sdof_box": {
        "damper": "benchmarks/harmonic_check/sdof_box_damper.toml",
        "coupled": "benchmarks/harmonic_check/sdof_box.toml",
        "study": "benchmarks/harmonic_check/sdof_box_coupled.toml",
        "mass_key": "filling.count", "masses": [40, 80],
        # a grid of the whole range, and one more closely spaced where the bed starts to lift off (Γ 0.8-1.9)
        "grids": [([3e-05, 4.86e-05, 7.86e-05, 0.000127, 0.000206, 0.000333, 0.00054, 0.000874, 0.00141,
                    0.00229, 0.00371, 0.006], [22.0, 24.5, 27.0]),
                  ([0.00039, 0.00046, 0.00062, 0.0007, 0.00078], [22.0, 24.5, 27.0])],
        "seeds": 3, "cycles": 8, "set": [],
        "soften": None,
    },
    "pipe_cantilever": {
        "damper": "pipe_clamp",
        "coupled": "pipe_cantilever",
        "study": "benchmarks/harmonic_check/pipe_cantilever_coupled.toml",
        "mass_key": "filling.fill_rate", "masses": [0.6],
        # None: chosen around the pipe's first mode (--around); then 0.9-1.25 mm, where the bed bounces with
        # period 2 (its energy alternates from cycle to cycle) and M'' dips between the first grid's points
        "grids": [None, ([0.0009, 0.001, 0.00111, 0.00125], [28.82, 30.95, 33.08, 33.53, 35.2])],
        "seeds": 3, "cycles": 6,
        # the clamp at the pipe's tip: the map's motion along z, as the pipe moves; pipe_cantilever's settling
        "set": ["contact.stiffness_scale=0.003", "filling.settle_min_s=0.03", "filling.settle_max_s=0.05"],
        # the soften checks stored in docs/data/soften that allow ×0.003 (pipe_clamp's own recommends it,
        # pipe_cantilever's ×0.001)
        "soften": {"map": "pipe_clamp", "coupled": "pipe_cantilever"},
    },
    "cable_20hz": {
        "damper": "ring_cable",
        "coupled": "cable_ring_damper_20hz",
        "study": "benchmarks/harmonic_check/cable_20hz_coupled.toml",
        "mass_key": "filling.count", "masses": [100],
        # chosen around the cable's 11th mode (--around): 17.1-20.2 Hz, 3.9-463 mm; then up to 1.5 m, where the
        # coupled runs go at 19 Hz
        "grids": [None, ([0.7, 1.0, 1.5], [17.14, 17.91, 18.67, 19.43, 20.0, 20.2])],
        "seeds": 3, "cycles": 6,
        # the ring damper as the cable carries it (its settling)
        "set": ["filling.settle_max_s=0.3"],
        "soften": None,
    },
}
#: the stepped sine's frequency step, Hz: every DEM frequency of a check is a multiple of it
GRID_HZ = 0.05
STUDY_COLUMNS = ["status", "load.amplitude", "load.frequency_hz", "filling.seed", "steady_amplitude_m",
                 "steady_amplitude_bare_m", "steady_amplitude_drift"]


def _granudamp(*args: str) -> None:
    cmd = [sys.executable, "-m", "granudamp", *args]
    print("$", " ".join(cmd[2:]), flush=True)
    subprocess.run(cmd, check=True, cwd=ROOT)


def _copy_soften(name: str, folder: Path) -> None:
    """The stored soften check ``docs/data/soften/<name>`` beside a study's rows (``folder/soften``)."""
    src = ROOT / "docs" / "data" / "soften" / name
    dst = folder / "soften"
    if not dst.exists():
        shutil.copytree(src, dst)


def run(name: str, work: Path, workers: int, store: Path = STORED, only: list[str] = ()) -> None:
    """Run a check's maps and coupled stepped sine into ``work`` (resumable), then store what it reads in ``store``."""
    c = CHECKS[name]
    out = store / name
    out.mkdir(parents=True, exist_ok=True)
    import pandas as pd

    for mass in c["masses"]:
        tables = []
        for i, grid in enumerate(c["grids"]):
            folder = work / name / f"map_{mass}_{i}"
            if c["soften"]:
                _copy_soften(c["soften"]["map"], folder)
            args = (["--amplitudes", ",".join(f"{a:g}" for a in grid[0]),
                     "--frequencies", ",".join(f"{f:g}" for f in grid[1])] if grid else ["--around", c["coupled"]])
            sets = [a for s in c["set"] + [f"{c['mass_key']}={mass}"] for a in ("--set", s)]
            _granudamp("characterize", c["damper"], *args, "--seeds", str(c["seeds"]), "--cycles", str(c["cycles"]),
                       "--workers", str(workers), "--quiet", "--no-plots", "--no-report", "--out", str(folder), *sets)
            tables.append(pd.read_parquet(folder / "apparent_mass.parquet"))
        merged = pd.concat(tables).sort_values(["frequency_hz", "amplitude_m"]).reset_index(drop=True)
        merged.to_parquet(out / f"map_{mass}.parquet", index=False)
    folder = work / name / "coupled"
    if c["soften"]:
        _copy_soften(c["soften"]["coupled"], folder)
    _granudamp("sweep", c["study"], "--workers", str(workers), "--quiet", "--no-plots", "--no-report",
               "--out", str(folder), *[a for o in only for a in ("--only", o)])
    df = pd.read_parquet(folder / "results.parquet")
    df[[c["mass_key"], *STUDY_COLUMNS]].to_csv(out / "coupled_rows.csv", index=False)


def compare_one(name: str, store: Path = STORED) -> list[dict]:
    """The check's rows, one per (damper mass, load level), from the stored maps and coupled rows."""
    import pandas as pd

    from granudamp.case.load import load_case
    from granudamp.studies.predict import PredictError, predict

    c = CHECKS[name]
    rows = pd.read_csv(store / name / "coupled_rows.csv")
    out = []
    for (mass, load), g in rows.groupby([c["mass_key"], "load.amplitude"], sort=True):
        table = pd.read_parquet(store / name / f"map_{mass}.parquet")
        case = load_case(c["coupled"], [*c["set"], f"{c['mass_key']}={mass}", f"load.amplitude={load}"])
        ok = g[g["status"] == "ok"]
        freqs = sorted({float(f) for f in ok["load.frequency_hz"]})
        # one stepped sine through the DEM's frequencies, on a grid of GRID_HZ that holds every one of them
        steps = int(round((freqs[-1] - freqs[0]) / GRID_HZ)) + 1
        m_p = float(table["particle_mass_kg"].iloc[0]) if "particle_mass_kg" in table.columns else math.nan
        try:
            dense = predict(case, table, (freqs[0], freqs[-1]), steps).data
        except PredictError as exc:      # the balance has no answer inside the map: the row says where, and why
            dem = [{"frequency_hz": f, "dem_m": float(ok[ok["load.frequency_hz"] == f]["steady_amplitude_m"].mean()),
                    "max_drift": float(ok[ok["load.frequency_hz"] == f]["steady_amplitude_drift"].abs().max())}
                   for f in freqs]
            peak = max(dem, key=lambda r: r["dem_m"])
            out.append({"check": name, "mass_key": c["mass_key"], "mass": mass, "particle_mass_kg": m_p,
                        "load": float(load), "load_kind": case.load.type, "points": dem,
                        "dem_peak_hz": peak["frequency_hz"], "dem_peak_m": peak["dem_m"], "failure": str(exc)})
            continue
        grid = np.array(dense["frequency_hz"])
        per = []
        for f in freqs:
            j = int(np.argmin(np.abs(grid - f)))
            if abs(grid[j] - f) > 1e-6:
                raise SystemExit(f"{name}: {f} Hz is not on the {GRID_HZ} Hz grid of the stepped sine")
            sel = ok["load.frequency_hz"] == f
            v = ok[sel]["steady_amplitude_m"].to_numpy(float)
            drift = ok[sel]["steady_amplitude_drift"].to_numpy(float)
            pred_up, pred_down = dense["up_m"][j], dense["down_m"][j]
            mean = float(v.mean())
            se = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan
            per.append({"frequency_hz": f, "dem_m": mean, "dem_se_m": se, "runs": int(v.size),
                        "max_drift": float(np.max(np.abs(drift))), "predicted_up_m": pred_up,
                        "predicted_down_m": pred_down, "bare_m": dense["bare_m"][j],
                        # the branch further from the DEM where the balance has two
                        "error": max(pred_up, pred_down, key=lambda x: abs(x - mean)) / mean - 1.0})
        peak = max(per, key=lambda r: r["dem_m"])
        out.append({"check": name, "mass_key": c["mass_key"], "mass": mass, "particle_mass_kg": m_p,
                    "load": float(load), "load_kind": case.load.type, "points": per,
                    "dem_peak_hz": peak["frequency_hz"], "dem_peak_m": peak["dem_m"], "dem_peak_se_m": peak["dem_se_m"],
                    "predicted_at_dem_peak_m": max(peak["predicted_up_m"], peak["predicted_down_m"]),
                    "peak_error": peak["error"],
                    "predicted_peak_hz": dense["frequency_hz"][int(np.nanargmax(np.fmax(dense["up_m"],
                                                                                         dense["down_m"])))],
                    "predicted_peak_m": dense["peak_m"], "jumps_hz": dense["jumps_up_hz"] + dense["jumps_down_hz"],
                    "max_abs_error": max(abs(r["error"]) for r in per)})
    return out


def compare(store: Path = STORED) -> dict:
    """``check.json``: every stored check's rows."""
    return {"checks": [r for name in CHECKS if (store / name / "coupled_rows.csv").is_file()
                       for r in compare_one(name, store)]}


def in_situ(folder: Path, frequency_hz: float) -> dict:
    """The damper's apparent mass in a coupled run, from its own time series (``timeseries.h5`` of ``granudamp run``).

    The first harmonics of the particles' force on the container and of the container's displacement
    along z, over the run's last quarter (least squares with a constant), give ``M* = F / (ω² X)``;
    the residual of the displacement's fit over its amplitude says how harmonic the motion is.
    """
    import h5py

    with h5py.File(folder / "timeseries.h5", "r") as f:
        t = f["time_s"][:]
        x = f["container/displacement_m"][:, 2]
        force = f["container/force_from_particles_n"][:, 2]
        m_p = float(np.sum(f["particles/mass_kg"][:]))
    w = 2 * math.pi * frequency_hz
    sel = t > t[-1] - 0.25 * (t[-1] - t[0])
    a = np.column_stack([np.ones(sel.sum()), np.cos(w * t[sel]), np.sin(w * t[sel])])
    cx, cf = (np.linalg.lstsq(a, v[sel], rcond=None)[0] for v in (x, force))
    xh, fh = cx[1] - 1j * cx[2], cf[1] - 1j * cf[2]
    mstar = fh / (w * w * xh)
    resid = float(np.sqrt(np.mean((x[sel] - a @ cx) ** 2)) / abs(xh))
    return {"amplitude_m": float(abs(xh)), "m_prime_kg": float(mstar.real), "m_second_kg": float(-mstar.imag),
            "particle_mass_kg": m_p, "nonharmonic": resid}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    r = sub.add_parser("run", help="run a check's DEM (resumable) and store what it reads")
    r.add_argument("check", choices=sorted(CHECKS))
    r.add_argument("--work", type=Path, default=Path("harmonic_check_runs"),
                   help="folder of the maps and the coupled study (default ./harmonic_check_runs)")
    r.add_argument("--workers", type=int, default=2)
    r.add_argument("--only", action="append", default=[], metavar="KEY=V1,V2",
                   help="run only these points of the coupled study (granudamp sweep --only; repeatable)")
    r.add_argument("--store", type=Path, default=STORED,
                   help="where the maps and rows are stored (default docs/data/harmonic_check; compare reads there)")
    sub.add_parser("compare", help="docs/data/harmonic_check/check.json from the stored maps and rows")
    i = sub.add_parser("insitu", help="the damper's apparent mass in a coupled run folder, from its time series")
    i.add_argument("folder", type=Path)
    i.add_argument("frequency_hz", type=float)
    args = ap.parse_args(argv)
    if args.what == "insitu":
        d = in_situ(args.folder, args.frequency_hz)
        print(f"X {d['amplitude_m']:.4g} m: M' {d['m_prime_kg'] / d['particle_mass_kg']:.3g} M_p, M'' "
              f"{d['m_second_kg'] / d['particle_mass_kg']:.3g} M_p; the motion's residual off its first harmonic "
              f"{100 * d['nonharmonic']:.1f} %")
        return 0
    if args.what == "run":
        run(args.check, args.work.resolve(), args.workers, args.store.resolve(), args.only)
        if args.store.resolve() != STORED:
            return 0
    data = compare()
    (STORED / "check.json").write_text(json.dumps(data, indent=1) + "\n")
    for row in data["checks"]:
        if "failure" in row:
            print(f"{row['check']} {row['mass_key']}={row['mass']} load {row['load']:g}: DEM peak "
                  f"{row['dem_peak_m']:.4g} m at {row['dem_peak_hz']:g} Hz; no prediction: {row['failure']}")
            continue
        print(f"{row['check']} {row['mass_key']}={row['mass']} load {row['load']:g}: DEM peak "
              f"{row['dem_peak_m']:.4g} ± {row['dem_peak_se_m']:.2g} m at {row['dem_peak_hz']:g} Hz, predicted "
              f"{row['predicted_at_dem_peak_m']:.4g} m ({100 * row['peak_error']:+.1f} %); largest error "
              f"{100 * row['max_abs_error']:.1f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
