"""[seed002]'s pipeline shaker test rebuilt: the clamp damper's maps, the pipe's response by harmonic balance.

[seed002] clamps its damper on a pipe of outer diameter 21 mm at the point of
largest displacement, sweeps it 300-440 Hz at 1 g base acceleration (the pipe
has a single resonance there) and plots the peak acceleration against the fill
rate for spheres of 1, 2 and 3 mm, in the single-unit clamp (2 cavities) and the
multi-unit clamp (6 cavities) (its Fig. 9).  Here:

- the pipe is ``benchmarks/shaker_002/aircraft_pipe_shaker.toml``: a steel
  cantilever 0.15 m long, 1 mm wall, 0.2 % damping, with the clamp at its free
  end (length, wall and damping *chosen*: the seed gives only the diameter and
  the band);
- ``map`` runs the damper's map (``granudamp characterize aircraft_pipe_clamp``,
  2 filling seeds a point, 4 counted cycles after 2 warm-up cycles, ``WARMUP``
  from ``WARM_FROM_M`` up) for each sphere size, clamp and fill rate, on the grid
  ``AMPLITUDES_M`` x ``FREQUENCIES_HZ``, and stores it in ``docs/data/shaker_002/``;
- ``coupled`` runs the two-way coupled pipe with the same damper, each frequency
  from rest (``benchmarks/shaker_002/shaker_coupled.toml``), as the check of the
  maps' prediction;
- ``compare`` solves the harmonic balance on every stored map over ``BAND_HZ``
  (:func:`granudamp.studies.predict.predict`) and writes
  ``docs/data/shaker_002/shaker.json`` (the peaks and the coupled check) and the
  rows the scoreboard of docs/studies.md judges the seed's claims on
  (``docs/data/studies/shaker_002/``).

    python3 benchmarks/shaker_002.py map --radius 0.0015 --units 6,2 [--fills 0.6,0.85,0.95,1] [--work DIR]
    python3 benchmarks/shaker_002.py coupled [--only KEY=V1,V2 ...] [--work DIR] [--workers 2]
    python3 benchmarks/shaker_002.py compare

Each map point's bed is poured once per seed and fill (the bed cache of
:func:`granudamp.filling.poured.pour_cached`) and settled again only 5-30 ms
before its motion (it comes settled from the pour).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CASE = "benchmarks/shaker_002/aircraft_pipe_shaker.toml"
#: the coupled stepped sine: 0.1 s from rest at each frequency; then 0.3 s where 0.1 s had not settled (its rows
#: replace the shorter ones at the same points)
COUPLED_STUDIES = ("benchmarks/shaker_002/shaker_coupled.toml", "benchmarks/shaker_002/shaker_coupled_long.toml")
DAMPER = "aircraft_pipe_clamp"
STORED = ROOT / "docs" / "data" / "shaker_002"
ROWS = ROOT / "docs" / "data" / "studies" / "shaker_002"
G = 9.80665
RADIUS, UNITS, FILL = "particles.radius_m", "container.n_cavities", "filling.fill_rate"
#: the test's grid: sphere radii (1, 2, 3 mm diameters), the clamps (6 cavities: multi unit, 2: single) and fill rates
RADII_M = (0.0005, 0.001, 0.0015)
CLAMPS = (6, 2)
FILLS = (0.6, 0.85, 0.95, 1.0)
#: the maps' grid: the container's amplitude (m) and frequency (Hz) over the sweep; down to 1 µm, where the bed moves
#: with the clamp (Γ 0.4-0.8), since above the resonance the balance's root lies below 3 µm
AMPLITUDES_M = (1e-06, 2e-06, 3e-06, 6e-06, 1e-05, 2e-05, 3e-05, 6e-05, 0.0001, 0.0002, 0.0003, 0.0006)
FREQUENCIES_HZ = (300.0, 360.0, 400.0, 420.0, 440.0)
#: the band the harmonic balance is solved on (the seed's sweep), Hz, and its steps
BAND_HZ = (300.0, 440.0)
STEPS = 281
#: the map's runs: the bed comes settled from its pour
MAP_SET = ("filling.layout=poured", "filling.settle_min_s=0.005", "filling.settle_max_s=0.03")
SEEDS, CYCLES = 2, 4
#: Warm-up cycles of the maps' runs: 2 below WARM_FROM_M, WARMUP from there up.  A bed started settled needs about
#: 13 cycles to reach its steady dissipation where it flies: at 60 % fill, 430 Hz and 72 µm a 60-cycle run (after
#: 2 warm-up cycles) dissipates on average 0.65e-4 J a cycle over its first 10 counted cycles and 1.54e-4 J over
#: its last 40, so 2 warm-up cycles read a transient there (the first maps had 2 everywhere; WARM_CHECK keeps one
#: of them, for the check).
WARMUP, WARM_FROM_M = 16, 2e-05
WARM_CHECK = (0.0015, 6, 0.6)
STUDY_COLUMNS = ["status", RADIUS, UNITS, FILL, "load.frequency_hz", "filling.seed", "steady_amplitude_m",
                 "steady_amplitude_drift", "n_particles", "wall_s"]


def map_name(radius_m: float, units: int, fill: float) -> str:
    """The stored map's file name of one damper."""
    return f"map_d{2e3 * radius_m:g}mm_{units}cav_fill{fill:g}.parquet"


def _granudamp(*args: str) -> None:
    cmd = [sys.executable, "-m", "granudamp", *args]
    print("$", " ".join(cmd[2:]), flush=True)
    subprocess.run(cmd, check=True, cwd=ROOT)


def damper_sets(radius_m: float, units: int, fill: float) -> list[str]:
    """The ``--set`` values of one damper (the case's sphere size, clamp and fill rate)."""
    return [f"{RADIUS}={radius_m:g}", f"{UNITS}={units}", f"{FILL}={fill:g}"]


def run_maps(radii, clamps, fills, work: Path, workers: int) -> None:
    """Each damper's map into ``work`` (resumable), copied into ``STORED`` when complete.

    Two characterizations a damper: the amplitudes below ``WARM_FROM_M`` with the case's 2 warm-up cycles
    (``map_...``), those from it up with ``WARMUP`` (``warm16_...``); the stored map holds both.
    """
    import pandas as pd

    STORED.mkdir(parents=True, exist_ok=True)
    for r in radii:
        for units in clamps:
            for fill in fills:
                name = map_name(r, units, fill)
                parts = []
                for amps, extra, folder in (
                        ([a for a in AMPLITUDES_M if a < WARM_FROM_M], [], name),
                        ([a for a in AMPLITUDES_M if a >= WARM_FROM_M], [f"simulation.warmup_cycles={WARMUP}"],
                         name.replace("map_", f"warm{WARMUP}_"))):
                    out = work / folder.removesuffix(".parquet")
                    sets = [a for s in [*MAP_SET, *damper_sets(r, units, fill), *extra] for a in ("--set", s)]
                    _granudamp("characterize", DAMPER, "--amplitudes", ",".join(f"{a:g}" for a in amps),
                               "--frequencies", ",".join(f"{f:g}" for f in FREQUENCIES_HZ), "--seeds", str(SEEDS),
                               "--cycles", str(CYCLES), "--workers", str(workers), "--quiet", "--no-plots",
                               "--no-report", "--out", str(out), *sets)
                    table = pd.read_parquet(out / "apparent_mass.parquet")
                    parts.append(table[table["amplitude_m"].isin(amps)])
                pd.concat(parts).sort_values(["frequency_hz", "amplitude_m"]).reset_index(drop=True) \
                    .to_parquet(STORED / name, index=False)


def run_coupled(work: Path, workers: int, only: list[str]) -> None:
    """The coupled stepped sines (resumable); their rows (the columns the check reads) stored."""
    import pandas as pd

    tables = []
    for study in COUPLED_STUDIES:
        folder = work / Path(study).stem
        _granudamp("sweep", study, "--workers", str(workers), "--quiet", "--no-plots", "--no-report",
                   "--out", str(folder), *[a for o in only for a in ("--only", o)])
        df = pd.read_parquet(folder / "results.parquet")
        tables.append(df[[c for c in STUDY_COLUMNS if c in df]].assign(**{"structure.duration_s": _duration(study)}))
    STORED.mkdir(parents=True, exist_ok=True)
    pd.concat(tables, ignore_index=True).to_csv(STORED / "coupled_rows.csv", index=False)


def _duration(study: str) -> float:
    import tomllib

    return float(tomllib.loads((ROOT / study).read_text())["set"]["structure.duration_s"])


def _case(radius_m: float, units: int, fill: float):
    from granudamp.case.load import load_case

    return load_case(str(ROOT / CASE), damper_sets(radius_m, units, fill))


def peak_of(radius_m: float, units: int, fill: float, table) -> dict:
    """The pipe's response with one damper over ``BAND_HZ``: the peak of the attachment's acceleration.

    The test sweeps up from 300 to 440 Hz, so the peak is the up-sweep's (the branch it follows from the
    smallest amplitude at 300 Hz, with its jumps); the down-sweep's peak is kept beside it.  ``peak_2se_m_s2``
    is the range of the up-sweep's peak with every M'' of the map moved by 2 standard errors down and up:
    near a fold of the response a small change of M'' moves the jump, and the peak with it.
    """
    from granudamp.studies.predict import PredictError, predict

    case = _case(radius_m, units, fill)
    try:
        d = predict(case, table, BAND_HZ, STEPS).data
    except PredictError as exc:
        return {"failure": str(exc)}
    f = np.asarray(d["frequency_hz"])
    w2 = (2 * math.pi * f) ** 2
    up, down = (w2 * np.asarray(d[k], float) for k in ("up_m", "down_m"))
    bare = w2 * np.asarray(d["bare_m"], float)
    k, kd, kb = int(np.nanargmax(up)), int(np.nanargmax(down)), int(np.argmax(bare))
    spread = []          # the up-sweep's peak with M'' moved by 2 standard errors of the map, each way
    # (none where every point has one run: a 100 % fill is the capacity of seed 1's pour, which other seeds miss)
    for sign in (-2.0, 2.0) if table["m_second_se_kg"].notna().any() else ():
        moved = table.assign(m_second_kg=table["m_second_kg"] + sign * table["m_second_se_kg"].fillna(0.0))
        try:
            dm = predict(case, moved, BAND_HZ, STEPS).data
            spread.append(float(np.nanmax(w2 * np.asarray(dm["up_m"], float))))
        except PredictError:      # the moved map has no steady answer somewhere in the band: no range then
            spread = []
            break
    return {"peak_acceleration_m_s2": float(up[k]), "peak_frequency_hz": float(f[k]),
            "peak_2se_m_s2": [min(spread + [float(up[k])]), max(spread + [float(up[k])])] if spread else None,
            "runs_per_point": sorted({int(v) for v in table["runs"]}),
            "peak_amplitude_m": float(d["up_m"][k]), "peak_at_band_edge": bool(k in (0, f.size - 1)),
            "peak_down_m_s2": float(down[kd]), "peak_down_frequency_hz": float(f[kd]),
            "bare_peak_acceleration_m_s2": float(bare[kb]), "bare_peak_frequency_hz": float(f[kb]),
            "jumps_up_hz": d["jumps_up_hz"], "jumps_down_hz": d["jumps_down_hz"],
            "modes": [{k2: v for k2, v in m.items() if isinstance(v, (int, float))} for m in d["modes"]]}


def _parse(name: str) -> tuple[float, int, float]:
    stem = name.removeprefix("map_d").removesuffix(".parquet")
    d, rest = stem.split("mm_")
    units, fill = rest.split("cav_fill")
    return float(d) / 2e3, int(units), float(fill)


def coupled_check(maps: dict, only: tuple | None = None) -> list[dict]:
    """The coupled DEM's steady amplitude at each frequency against the harmonic balance on the same damper's map."""
    import pandas as pd

    from granudamp.studies.predict import PredictError, predict

    path = STORED / "coupled_rows.csv"
    if not path.is_file():
        return []
    rows = pd.read_csv(path)
    ok = rows[rows["status"] == "ok"]
    # at each point, the longest runs only (a longer study's rows replace the shorter ones')
    longest = ok.groupby([RADIUS, UNITS, FILL, "load.frequency_hz"])["structure.duration_s"].transform("max")
    ok = ok[ok["structure.duration_s"] == longest]
    out = []
    for (r, units, fill), g in ok.groupby([RADIUS, UNITS, FILL]):
        key = (round(float(r), 9), int(units), round(float(fill), 9))
        if only is not None and key != only:
            continue
        table = maps.get(key)
        case = _case(r, units, fill)
        per = []
        for f, h in g.groupby("load.frequency_hz"):
            v = h["steady_amplitude_m"].to_numpy(float)
            mean = float(v.mean())
            se = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else None     # one run: no SE
            row = {"frequency_hz": float(f), "duration_s": float(h["structure.duration_s"].iloc[0]),
                   "dem_m": mean, "dem_se_m": se, "runs": int(v.size),
                   "max_drift": float(h["steady_amplitude_drift"].abs().max())}
            if table is not None and BAND_HZ[0] <= f <= BAND_HZ[1]:
                try:
                    # a one-frequency sweep starts from rest on the balance's smallest root each way: the
                    # amplitude a run from rest, as the coupled runs are, starts out to
                    d = predict(case, table, (float(f), float(f) + 1e-6), 2).data
                    pred = [d["up_m"][0], d["down_m"][0]]
                    near = min(pred, key=lambda x: abs(math.log(x / mean)))
                    row.update(predicted_up_m=pred[0], predicted_down_m=pred[1], predicted_m=near,
                               two_branches=bool(abs(math.log(pred[0] / pred[1])) > 0.05),
                               error=near / mean - 1.0)
                except PredictError as exc:
                    row["failure"] = str(exc)
            per.append(row)
        peak = max(per, key=lambda q: q["dem_m"])
        out.append({RADIUS: float(r), UNITS: int(units), FILL: float(fill), "points": per,
                    "dem_peak_hz": peak["frequency_hz"], "dem_peak_m": peak["dem_m"],
                    "dem_peak_se_m": peak["dem_se_m"], "peak_error": peak.get("error"),
                    "max_abs_error": max((abs(q["error"]) for q in per if "error" in q), default=None)})
    return out


def compare() -> dict:
    """shaker.json: the peak of every stored damper and the coupled check, from the stored maps and rows."""
    import pandas as pd

    maps, dampers = {}, []
    for p in sorted(STORED.glob("map_*.parquet")):
        r, units, fill = _parse(p.name)
        table = pd.read_parquet(p)
        maps[(round(r, 9), units, round(fill, 9))] = table
        m_p = float(table["particle_mass_kg"].iloc[0])
        dampers.append({RADIUS: r, UNITS: units, FILL: fill, "particle_mass_kg": m_p,
                        "map_points": int(len(table)), **peak_of(r, units, fill, table)})
    data = {"case": CASE, "band_hz": list(BAND_HZ), "base_acceleration_m_s2": G,
            "map_grid": {"amplitudes_m": list(AMPLITUDES_M), "frequencies_hz": list(FREQUENCIES_HZ),
                         "seeds": SEEDS, "counted_cycles": CYCLES, "set": list(MAP_SET),
                         "warmup_cycles": WARMUP, "warmup_from_amplitude_m": WARM_FROM_M},
            "dampers": dampers, "coupled": coupled_check(maps)}
    short = STORED / map_name(*WARM_CHECK).replace("map_", "warmup2_")
    key = (round(WARM_CHECK[0], 9), WARM_CHECK[1], round(WARM_CHECK[2], 9))
    if short.is_file():
        table = pd.read_parquet(short)
        data["warmup2"] = {"damper": {RADIUS: WARM_CHECK[0], UNITS: WARM_CHECK[1], FILL: WARM_CHECK[2]},
                           "peak": peak_of(*WARM_CHECK, table), "coupled": coupled_check({key: table}, only=key)}
    return data


def scoreboard_rows(dampers: list[dict]):
    """The scoreboard's rows (a DataFrame, one per damper solved) and its study.json, the test's grid as the design."""
    import pandas as pd

    design = [{RADIUS: r, UNITS: u, FILL: f} for r in RADII_M for u in CLAMPS for f in FILLS]
    index = {(round(p[RADIUS], 9), p[UNITS], round(p[FILL], 9)): i for i, p in enumerate(design)}
    rows = []
    for d in dampers:
        i = index.get((round(d[RADIUS], 9), d[UNITS], round(d[FILL], 9)))
        if i is None or "failure" in d:
            continue
        rows.append({"key": f"shaker_002_{i}", "index": i, "status": "ok", RADIUS: d[RADIUS], UNITS: d[UNITS],
                     FILL: d[FILL],
                     "peak_acceleration_g": d["peak_acceleration_m_s2"] / G,
                     "peak_frequency_hz": d["peak_frequency_hz"], "particle_mass_kg": d["particle_mass_kg"]})
    meta = {"study": "shaker_002", "quick": False, "source": None, "axes": [FILL, RADIUS, UNITS],
            "metrics": ["peak_acceleration_g", "peak_frequency_hz"],
            "description": "[seed002]'s shaker test: the pipe's peak acceleration over 300-440 Hz at 1 g, by harmonic "
                           "balance on the clamp damper's apparent-mass maps (benchmarks/shaker_002.py)",
            "reference": "[seed002] Fig. 9", "combine": "grid", "n_points": len(design), "design": design,
            "command": "python3 benchmarks/shaker_002.py compare"}
    df = pd.DataFrame(rows).sort_values("index").reset_index(drop=True) if rows else None
    return df, meta


def store(data: dict) -> None:
    """Write shaker.json and the scoreboard's rows (docs/data/studies/shaker_002/)."""
    STORED.mkdir(parents=True, exist_ok=True)
    (STORED / "shaker.json").write_text(json.dumps(data, indent=1) + "\n")
    df, meta = scoreboard_rows(data["dampers"])
    (ROWS / "rows").mkdir(parents=True, exist_ok=True)
    for old in (ROWS / "rows").glob("*.parquet"):
        old.unlink()
    if df is not None:
        df.to_parquet(ROWS / "rows" / "predicted.parquet", index=False)
    (ROWS / "study.json").write_text(json.dumps(meta, indent=1) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    m = sub.add_parser("map", help="run and store the dampers' maps (resumable)")
    m.add_argument("--radius", default=",".join(f"{r:g}" for r in RADII_M), help="sphere radii, m")
    m.add_argument("--units", default=",".join(str(u) for u in CLAMPS), help="cavities of the clamp: 6 or 2")
    m.add_argument("--fills", default=",".join(f"{f:g}" for f in FILLS))
    c = sub.add_parser("coupled", help="run and store the two-way coupled check (resumable)")
    c.add_argument("--only", action="append", default=[], metavar="KEY=V1,V2")
    for p in (m, c):
        p.add_argument("--work", type=Path, default=Path("shaker_002_runs"))
        p.add_argument("--workers", type=int, default=2)
    sub.add_parser("compare", help="shaker.json and the scoreboard's rows from the stored maps")
    args = ap.parse_args(argv)
    if args.what == "map":
        run_maps([float(v) for v in args.radius.split(",")], [int(v) for v in args.units.split(",")],
                 [float(v) for v in args.fills.split(",")], args.work.resolve(), args.workers)
    elif args.what == "coupled":
        run_coupled(args.work.resolve(), args.workers, args.only)
    data = compare()
    store(data)
    for d in data["dampers"]:
        text = (d["failure"] if "failure" in d else
                f"peak {d['peak_acceleration_m_s2'] / G:.3g} g at {d['peak_frequency_hz']:.4g} Hz "
                f"(empty clamp {d['bare_peak_acceleration_m_s2'] / G:.3g} g)")
        print(f"d {2e3 * d[RADIUS]:g} mm, {d[UNITS]} cavities, fill {d[FILL]:g}: {text}")
    for c in data["coupled"]:
        print(f"coupled d {2e3 * c[RADIUS]:g} mm, {c[UNITS]} cavities, fill {c[FILL]:g}: DEM peak "
              f"{c['dem_peak_m']:.4g} m at {c['dem_peak_hz']:g} Hz; error {c['peak_error']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
