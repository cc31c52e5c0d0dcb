"""LIGGGHTS at the decisive points of the seed claims granudamp differs on: the peer's rows of docs/studies.md.

docs/make_studies.py judges each claim on granudamp's full-size rows, and, where
granudamp differs from the seed, on LIGGGHTS's rows of the same study at the
claim's decisive points (the seed's optimum and granudamp's, on the slices
where granudamp differs), read the same way: ``docs/data/peer_studies/<study>/rows.csv``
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


def write_rows(study: str, rows: list[dict], meta: dict) -> Path:
    """``docs/data/peer_studies/<study>/rows.csv`` and ``meta.json`` (the protocol and the command)."""
    import pandas as pd

    folder = OUT / study
    folder.mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(folder / "rows.csv", index=False)
    (folder / "meta.json").write_text(json.dumps(meta, indent=1) + "\n")
    return folder / "rows.csv"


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
        print(write_rows(study, rows, meta))


#: The decisive points of the ring claims granudamp differs on: per study, (slice, the axis's values): the seed's
#: optimum and granudamp's.  ring_particle_count: at 2 Hz the seed's 40-60 spheres against granudamp's 80, at
#: 5 Hz the seed's 60 against granudamp's 80 (3 % apart, inside one run's spread: hence the starts).
RING_POINTS = {
    "ring_particle_count": [({HZ: 2.0}, "filling.count", [60, 80]), ({HZ: 5.0}, "filling.count", [60, 80])],
}


def _ring_copy(peers: Path, work: Path, start: np.ndarray, frequency_hz: float) -> dict:
    """A copy of the peers' folder whose RC lattice is ``start`` (n spheres) and with a run ``RC_claim`` at f."""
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
    text = text.replace('    "RC_f2": dict(', f'    "RC_claim": dict(family="RC", A=0.1, f={frequency_hz!r}),\n'
                                           f'    "RC_f2": dict(', 1)
    cases.write_text(text)
    import importlib.util

    spec = importlib.util.spec_from_file_location("peer_cases_copy", cases)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.run_params("RC_claim")


def _ring_liggghts(peers: Path, work: Path, start: np.ndarray, frequency_hz: float, cycles: int) -> dict:
    """LIGGGHTS on the peers' RC (A 0.1 m) at ``frequency_hz`` from ``start``: the work of each cycle."""
    import os
    import subprocess

    params = _ring_copy(peers, work, start, frequency_hz)
    subprocess.run([str(work / "run_peer.sh"), "RC_claim", "liggghts", "--cycles", str(cycles), "--timeout", "7200"],
                   check=True, env={**os.environ, "PEERS_RESULTS": str(work / "results")}, stdout=subprocess.DEVNULL)
    s = json.loads((work / "results" / f"RC_claim_liggghts_c{cycles}" / "summary.json").read_text())
    return {"work_per_cycle_J": s["W_per_cycle"], "wall_s": s["wall_s"], "dt_s": params["dt"]}


def _ring_granudamp(start_file: Path, n: int, frequency_hz: float, cycles: int, dt_s: float) -> dict:
    """granudamp's ring_cable (the exact annulus) from the same start, at the peers' step and settling."""
    from granudamp.case.load import load_case
    from granudamp.engine import simulate

    case = load_case("ring_cable", [f"motion.frequency_hz={frequency_hz!r}", f"simulation.dt_s={dt_s!r}",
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
                    lig = _ring_liggghts(peers, Path(tmp) / f"peers_{tag}", start, params[HZ], cycles)
                    ours_start = start.copy()
                    ours_start[:, :3] += shift
                    f = Path(tmp) / f"start_{tag}.txt"
                    np.savetxt(f, ours_start, fmt="%.17e")
                    gd = _ring_granudamp(f, n, params[HZ], cycles, lig["dt_s"])
                    for code, res in (("liggghts", lig), ("granudamp", gd)):
                        w = res["work_per_cycle_J"][1:]          # the cycles after the warm-up one
                        e = float(np.mean(w))
                        rows.append({"code": code, "start": k, **params, "energy_per_cycle_J": e,
                                     "efficiency": e * per_j, "cycles": len(w), "cycles_run": cycles,
                                     "wall_s": res.get("wall_s", res.get("loop_wall_s"))})
                    print(study, params, k, {r["code"]: round(r["efficiency"], 4) for r in rows[-2:]}, flush=True)
    meta = {"protocol": f"the peers' RC (A 0.1 m, their mesh in LIGGGHTS, the exact annulus in granudamp, their dt) "
                        f"at the study's frequency and count, 0.5 s settling, then as many cycles as granudamp's "
                        f"study counted at the point; the energy per cycle is the mean container work after the "
                        f"first; {starts} starts, the peers' lattice with each sphere moved by {jitter_m:g} m (the "
                        f"spheres of a count below 100 spread evenly through the lattice's order)",
            "command": f"NUMBA_NUM_THREADS=1 nice -n 10 python3 benchmarks/peer_claims.py ring {study}"
                       + (f" --starts {starts}" if starts != 3 else ""),
            "efficiency": "energy per cycle over the peak kinetic energy of granudamp's row at the same point"}
    print(write_rows(study, rows, meta))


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
