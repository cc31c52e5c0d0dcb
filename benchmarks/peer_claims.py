"""LIGGGHTS at the decisive points of the seed claims granudamp differs on: the peer's rows of docs/studies.md.

docs/make_studies.py judges each claim on granudamp's full-size rows, and, where
granudamp differs from the seed, on LIGGGHTS's rows of the same study at the
claim's decisive points (the seed's optimum and granudamp's, on the slices
where granudamp differs), read the same way: ``docs/data/peer_studies/<study>/<source>.csv``
(the study's axis columns, the claim's metrics, ``start``, ``cycles``, ``code``).
This script writes those rows.

    python3 benchmarks/peer_claims.py trends      # ring_friction, ring_restitution at 5 Hz: from ring_trends_peers.json
    NUMBA_NUM_THREADS=1 nice -n 10 python3 benchmarks/peer_claims.py ring ring_particle_count [--starts 3]

``trends`` turns the stored runs of ``benchmarks/ring_trends_peers.py`` (RC at
5 Hz, A 0.1 m, from 3 moved copies of the peers' lattice) into the rows of the
ring's friction and restitution studies.  ``ring STUDY`` runs the ring claims
of STUDY (``RING_POINTS``) in LIGGGHTS and in granudamp from the same starts:
the peers' RC case (the ring_cable annulus as the peers' mesh), with the
study's frequency, sphere count or radius, each from ``--starts`` copies of the
peers' lattice moved by 0.1 mm (the lattice itself is an invariant set, see
``mesh_rc_ensemble.py``), 0.5 s of settling and the study's own counted cycles
(the late energy per cycle: the mean container work of the cycles after the
first).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parents[1]
OUT = HERE / "docs" / "data" / "peer_studies"
STUDIES = HERE / "docs" / "data" / "studies"
FRICTION = "contact.particle_particle.friction"
RESTITUTION = "contact.particle_particle.restitution"
HZ = "motion.frequency_hz"


def _efficiency_per_joule(study: str, frequency_hz: float) -> float:
    """η per J of energy per cycle at a frequency of a ring study: 1 / the peak kinetic energy (fixed motion)."""
    import sys

    sys.path.insert(0, str(HERE / "docs"))
    from make_studies import read_study

    df, _ = read_study(STUDIES / study)
    row = df[(df["status"] == "ok") & (abs(df[HZ] - frequency_hz) < 1e-12)].iloc[0]
    return float(row["efficiency"] / row["energy_per_cycle_J"])


def write_rows(study: str, source: str, rows: list[dict], meta: dict) -> Path:
    """``docs/data/peer_studies/<study>/<source>.csv`` and ``<source>.json`` (the protocol and the command).

    One pair per source (``trends``, ``ring``), so that one source's rerun leaves the other's rows.
    """
    import pandas as pd

    folder = OUT / study
    folder.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(folder / f"{source}.csv", index=False)
    (folder / f"{source}.json").write_text(json.dumps(meta, indent=1) + "\n")
    return folder / f"{source}.csv"


def trends() -> None:
    """The ring's friction and restitution rows at 5 Hz from docs/data/ring_trends_peers.json."""
    d = json.loads((HERE / "docs" / "data" / "ring_trends_peers.json").read_text())
    per_j = _efficiency_per_joule("ring_friction", 5.0)
    assert abs(per_j / _efficiency_per_joule("ring_restitution", 5.0) - 1) < 1e-9   # the same motion and masses
    for study, keep in (("ring_friction", lambda r: r["restitution"] == 0.2),
                        ("ring_restitution", lambda r: r["friction"] == 0.5)):
        rows = []
        for r in d["runs"]:
            if not keep(r):
                continue
            w = r["liggghts"]["work_per_cycle_J"]
            e = r["liggghts"]["last4_work_J"]
            rows.append({"code": "liggghts", "start": r["start"], HZ: 5.0, FRICTION: r["friction"],
                         RESTITUTION: r["restitution"], "energy_per_cycle_J": e, "efficiency": e * per_j,
                         "cycles": 4, "cycles_run": len(w)})
        meta = {"source": "docs/data/ring_trends_peers.json", "protocol": d["protocol"],
                "command": f"{d['command']} && python3 benchmarks/peer_claims.py trends",
                "efficiency": "energy per cycle over the peak kinetic energy of granudamp's row at the same point "
                              "(the same masses and motion)"}
        print(write_rows(study, "trends", rows, meta))


#: The decisive points of the ring claims granudamp differs on: per study, (slice, the axis's values): the seed's
#: optimum and granudamp's.  ring_particle_count: at 2 Hz the seed's 40-60 spheres against granudamp's 80, at
#: 5 Hz the seed's 60 against granudamp's 80 (3 % apart, inside one run's spread: hence the starts).
AMPLITUDE = "motion.amplitude_m"
E_PP = "contact.particle_particle.restitution"
#: a ring study's decisive points: (the slice, the claim's axis, its values there)
RING_POINTS = {
    "ring_particle_count": [({HZ: 2.0}, "filling.count", [60, 80]), ({HZ: 5.0}, "filling.count", [60, 80])],
    # "above 1 Hz η falls as the amplitude grows" fails at 2 Hz; "at A = 500 mm the optimum is 1 Hz" (ours: 5)
    "ring_amplitude_frequency": [({HZ: 2.0}, AMPLITUDE, [0.05, 0.1]), ({AMPLITUDE: 0.5}, HZ, [1.0, 5.0])],
    # "η falls as the restitution rises, at every frequency" fails at 2 Hz
    "ring_restitution": [({HZ: 2.0}, E_PP, [0.001, 1.0])],
}


def _ring_copy(peers: Path, work: Path, start: np.ndarray, frequency_hz: float, amplitude_m: float,
               restitution_pp: float) -> dict:
    """A copy of the peers' folder whose RC lattice is ``start`` (n spheres), with a run ``RC_claim`` at (A, f).

    ``restitution_pp`` sets the particle-particle restitution only (the study's
    axis), in ``liggghts/RC.in``'s pair table and in ``cases.py``.
    """
    import re
    import shutil

    shutil.copytree(peers, work, ignore=shutil.ignore_patterns("results"))
    np.savetxt(work / "geom" / "RC_particles.txt", start, fmt="%.12e")
    lines = [f"create_atoms 1 single {x:.12e} {y:.12e} {z:.12e} units box\n" for x, y, z in start[:, :3]]
    (work / "geom" / "RC_particles.lig").write_text(f"# {len(start)} spheres (benchmarks/peer_claims.py)\n"
                                                    + "".join(lines))
    cases = work / "cases.py"
    text, n = re.subn(r'("RC": dict\(.*?R=0\.02, )n=100,', rf"\g<1>n={len(start)},", cases.read_text(), count=1,
                      flags=re.S)
    if n != 1:
        raise SystemExit(f"{cases}: RC's sphere count is not the expected 100")
    run = f'    "RC_claim": dict(family="RC", A={amplitude_m!r}, f={frequency_hz!r}),\n'
    text = text.replace('    "RC_f2": dict(', run + '    "RC_f2": dict(', 1)
    if restitution_pp != 0.2:
        text, n = re.subn(r'("RC": dict\(.*?)pp=\(0\.2, ', rf"\g<1>pp=({restitution_pp!r}, ", text, count=1, flags=re.S)
        inp = work / "liggghts" / "RC.in"
        # the pair table's order is 11 12 21 22; type 1 is the spheres
        lig, m = re.subn(r"^(fix m\d all property/global coefficientRestitution peratomtypepair 2) 0\.2 ",
                         rf"\g<1> {restitution_pp!r} ", inp.read_text(), flags=re.M)
        if n != 1 or m != 1:
            raise SystemExit(f"{cases}, {inp}: RC's particle-particle restitution is not the expected 0.2")
        inp.write_text(lig)
    cases.write_text(text)
    import importlib.util

    spec = importlib.util.spec_from_file_location("peer_cases_copy", cases)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.run_params("RC_claim")


def _ring_liggghts(peers: Path, work: Path, start: np.ndarray, point: dict, cycles: int) -> dict:
    """LIGGGHTS on the peers' RC at a study's ``point`` (its f, A, restitution) from ``start``: each cycle's work."""
    import os
    import subprocess

    params = _ring_copy(peers, work, start, point[HZ], point.get(AMPLITUDE, 0.1), point.get(E_PP, 0.2))
    subprocess.run([str(work / "run_peer.sh"), "RC_claim", "liggghts", "--cycles", str(cycles), "--timeout", "7200"],
                   check=True, env={**os.environ, "PEERS_RESULTS": str(work / "results")}, stdout=subprocess.DEVNULL)
    s = json.loads((work / "results" / f"RC_claim_liggghts_c{cycles}" / "summary.json").read_text())
    return {"work_per_cycle_J": s["W_per_cycle"], "wall_s": s["wall_s"], "dt_s": params["dt"]}


def _ring_granudamp(start_file: Path, n: int, point: dict, cycles: int, dt_s: float) -> dict:
    """granudamp's ring_cable (the exact annulus) at ``point`` from the same start, at the peers' step and settling."""
    from granudamp.case.load import load_case
    from granudamp.engine import simulate

    sets = [f"{k}={v!r}" for k, v in point.items() if k in (HZ, AMPLITUDE, E_PP)]
    case = load_case("ring_cable", sets + [f"simulation.dt_s={dt_s!r}",
                                    "filling.settle_min_s=0.5", "filling.settle_max_s=0.5", f"filling.count={n}",
                                    "filling.layout=file", f"filling.positions_path={start_file}",
                                    "simulation.warmup_cycles=1", f"simulation.counted_cycles={cycles - 1}"])
    r = simulate(case)
    return {"work_per_cycle_J": r.summary["work_per_cycle_J"], "collision_share": r.summary.get("collision_share"),
            "loop_wall_s": r.summary.get("loop_wall_s")}


def ring(study: str, peers: Path, starts: int, jitter_m: float) -> None:
    """LIGGGHTS and granudamp from the same starts at a ring study's decisive points; writes the peer rows."""
    import sys
    import tempfile

    sys.path.insert(0, str(HERE / "benchmarks"))
    sys.path.insert(0, str(HERE / "docs"))
    from make_studies import read_study
    from mesh_rc_ensemble import moved_start

    from granudamp.case.load import load_case

    ours, _ = read_study(STUDIES / study)
    lattice = np.loadtxt(peers / "geom" / "RC_particles.txt")
    shift = load_case("ring_cable_mesh").container.translate_m       # the annulus case's frame: the peers' + shift
    rows = []
    with tempfile.TemporaryDirectory(prefix="granudamp-peer-claims-") as tmp:
        for where, axis, values in RING_POINTS[study]:
            for value in values:
                params = {**where, axis: value}
                sel = ours
                for k, v in params.items():
                    sel = sel[abs(sel[k] - v) < 1e-12]
                row = sel.iloc[0]
                # counted as granudamp counted this point: to the end of its steady cycles
                cycles = int(row["steady_first_cycle"] + row["steady_cycles"])
                per_j = float(row["efficiency"] / row["energy_per_cycle_J"])
                n = int(params.get("filling.count", 100))
                for k in range(1, starts + 1):
                    full = moved_start(lattice, k, jitter_m)
                    start = full[np.round(np.linspace(0, len(full) - 1, n)).astype(int)]   # spread along the lattice
                    tag = "_".join(f"{v:g}" for v in params.values()) + f"_s{k}"
                    lig = _ring_liggghts(peers, Path(tmp) / f"peers_{tag}", start, params, cycles)
                    ours_start = start.copy()
                    ours_start[:, :3] += shift
                    f = Path(tmp) / f"start_{tag}.txt"
                    np.savetxt(f, ours_start, fmt="%.17e")
                    gd = _ring_granudamp(f, n, params, cycles, lig["dt_s"])
                    for code, res in (("liggghts", lig), ("granudamp", gd)):
                        w = res["work_per_cycle_J"][1:]          # the cycles after the warm-up one
                        e = float(np.mean(w))
                        rows.append({"code": code, "start": k, **params, "energy_per_cycle_J": e,
                                     "efficiency": e * per_j, "cycles": len(w), "cycles_run": cycles,
                                     "wall_s": res.get("wall_s", res.get("loop_wall_s"))})
                    print(study, params, k, {r["code"]: round(r["efficiency"], 4) for r in rows[-2:]}, flush=True)
    meta = {"protocol": f"the peers' RC (their mesh in LIGGGHTS, the exact annulus in granudamp, their dt) at the "
                        f"study's point (its frequency and whichever of the amplitude, the sphere count and the "
                        f"particle-particle restitution it sets; else RC's 0.1 m, 100 and 0.2), 0.5 s settling, "
                        f"then as many cycles as granudamp's study counted at the point; the energy per cycle is "
                        f"the mean container work after the first; {starts} starts, the peers' lattice with each "
                        f"sphere moved by {jitter_m:g} m (the spheres of a count below 100 spread evenly through "
                        f"the lattice's order)",
            "command": f"NUMBA_NUM_THREADS=1 nice -n 10 python3 benchmarks/peer_claims.py ring {study}"
                       + (f" --starts {starts}" if starts != 3 else ""),
            "efficiency": "energy per cycle over the peak kinetic energy of granudamp's row at the same point"}
    print(write_rows(study, "ring", rows, meta))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    sub.add_parser("trends", help="ring_friction and ring_restitution rows from ring_trends_peers.json")
    r = sub.add_parser("ring", help="a ring study's decisive points in LIGGGHTS and granudamp, same starts")
    r.add_argument("study", choices=sorted(RING_POINTS))
    r.add_argument("--peers", type=Path, default=HERE / "peers", help="the peers' harness folder")
    r.add_argument("--starts", type=int, default=3, help="moved copies of the peers' lattice")
    r.add_argument("--jitter", type=float, default=1e-4, help="how far each sphere is moved, m")
    a = ap.parse_args()
    if a.what == "trends":
        trends()
    else:
        ring(a.study, a.peers, a.starts, a.jitter)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
