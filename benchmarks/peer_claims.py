"""LIGGGHTS at the decisive points of the seed claims granudamp differs on: the peer's rows of docs/studies.md.

docs/make_studies.py judges each claim on granudamp's full-size rows, and, where
granudamp differs from the seed, on LIGGGHTS's rows of the same study at the
claim's decisive points (the seed's optimum and granudamp's, on the slices
where granudamp differs), read the same way: ``docs/data/peer_studies/<study>/<source>.csv``
(the study's axis columns, the claim's metrics, ``start``, ``cycles``, ``code``).
This script writes those rows.

    python3 benchmarks/peer_claims.py trends      # ring_friction, ring_restitution at 5 Hz: from ring_trends_peers.json
    NUMBA_NUM_THREADS=1 nice -n 10 python3 benchmarks/peer_claims.py ring ring_particle_count [--starts 3]
    NUMBA_NUM_THREADS=1 nice -n 10 python3 benchmarks/peer_claims.py ring ring_amplitude_frequency --code yade
    NUMBA_NUM_THREADS=1 nice -n 10 python3 benchmarks/peer_claims.py clamp pipe_clamp_fill_rate [--starts 3]

``ring STUDY --code yade`` runs YADE instead, at ``YADE_POINTS``: YADE's contact law
counts its normal damping apart, so its rows carry the collision share, which
LIGGGHTS's total does not break down.  ``clamp STUDY`` runs the whole pipe clamp
(``CLAMP_POINTS``): its four cavities with their 3 mm radial walls as one mesh in
LIGGGHTS (:func:`clamp_mesh`), ``sector_clamp`` in granudamp, both from
pipe_clamp's own random placement and both softened by the study's scale (``clamp_scale``).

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
#: the sphere radius at the ring's constant total mass (a derived axis: the count follows as 100 (20 mm / R)^3)
R_MASS = "radius_at_constant_mass"
#: a ring study's decisive points: (the slice, the claim's axis, its values there)
RING_POINTS = {
    "ring_particle_count": [({HZ: 2.0}, "filling.count", [60, 80]), ({HZ: 5.0}, "filling.count", [60, 80])],
    # "above 1 Hz η falls as the amplitude grows" fails at 2 Hz; "at A = 500 mm the optimum is 1 Hz" (ours: 5)
    "ring_amplitude_frequency": [({HZ: 2.0}, AMPLITUDE, [0.05, 0.1]), ({AMPLITUDE: 0.5}, HZ, [1.0, 5.0])],
    # "η falls as the restitution rises, at every frequency" fails at 2 Hz; from the study's 0.2, not its 0.001:
    # LIGGGHTS refuses a restitution of 0.05 or less
    "ring_restitution": [({HZ: 2.0}, RESTITUTION, [0.2, 1.0])],
    # "above 2 Hz η is highest at R 10 mm" (ours: 20 mm), at its cheapest slice (800 spheres at 10 mm); "at 2 Hz
    # η falls as the diameter grows": 16 against 20 mm, where granudamp's η rises by a quarter (the study's ends
    # are 1 % apart, inside a run's spread)
    "ring_radius_constant_mass": [({HZ: 20.0}, R_MASS, [0.01, 0.02]), ({HZ: 2.0}, R_MASS, [0.016, 0.02])],
}
#: YADE's points: "collisions take 60-90 % of the dissipation", judged at 20 Hz over the amplitude
YADE_POINTS = {"ring_amplitude_frequency": [({HZ: 20.0}, AMPLITUDE, [0.1, 0.5])]}


def decisive_points(points: list, ours):
    """(the point's parameters, granudamp's study row there) for each of a study's decisive ``points``."""
    for where, axis, values in points:
        for value in values:
            params = {**where, axis: value}
            sel = ours
            for key, v in params.items():
                sel = sel[abs(sel[key] - v) < 1e-12]
            yield params, sel.iloc[0]


def _run_params(cases: Path, run: str) -> dict:
    """The harness's resolved ``run`` (its step, steps per cycle, ...) from a copy's ``cases.py``."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("peer_cases_copy", cases)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.run_params(run)


def _run_harness(work: Path, run: str, code: str, cycles: int) -> dict:
    """Run ``run`` in ``code`` through a copy's ``run_peer.sh``; its ``summary.json``."""
    import os
    import subprocess

    subprocess.run([str(work / "run_peer.sh"), run, code, "--cycles", str(cycles), "--timeout", "7200"],
                   check=True, env={**os.environ, "PEERS_RESULTS": str(work / "results")}, stdout=subprocess.DEVNULL)
    return json.loads((work / "results" / f"{run}_{code}_c{cycles}" / "summary.json").read_text())


def _ring_copy(peers: Path, work: Path, start: np.ndarray, frequency_hz: float, amplitude_m: float,
               restitution_pp: float) -> dict:
    """A copy of the peers' folder whose RC lattice is ``start`` (n spheres), with a run ``RC_claim`` at (A, f).

    ``start`` is (n, 4): x, y, z and radius (m), in the peers' frame; a radius other than the
    lattice's 20 mm is set in ``liggghts/RC.in`` and ``cases.py`` (the step follows it by the
    peers' own rule).  ``restitution_pp`` sets the particle-particle restitution only (the
    study's axis), in ``liggghts/RC.in``'s pair table and in ``cases.py``.
    """
    import re

    from mesh_rc_ensemble import copy_harness

    copy_harness(peers, work, "RC", start)
    radius = float(start[0, 3])
    cases = work / "cases.py"
    text, n = re.subn(r'("RC": dict\(.*?)R=0\.02, n=100,', rf"\g<1>R={radius!r}, n={len(start)},", cases.read_text(),
                      count=1, flags=re.S)
    if n != 1:
        raise SystemExit(f"{cases}: RC's sphere radius and count are not the expected 20 mm and 100")
    if radius != 0.02:
        inp = work / "liggghts" / "RC.in"
        lig, m = re.subn(r"^(set +group all diameter) 0\.04 ", rf"\g<1> {2 * radius!r} ", inp.read_text(), flags=re.M)
        if m != 1:
            raise SystemExit(f"{inp}: RC's sphere diameter is not the expected 0.04")
        inp.write_text(lig)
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
    return _run_params(cases, "RC_claim")


def _ring_peer(peers: Path, work: Path, start: np.ndarray, point: dict, cycles: int, code: str = "liggghts") -> dict:
    """LIGGGHTS (or YADE) on the peers' RC at a study's ``point`` (its f, A, restitution) from ``start``.

    The work of each cycle after the first; for YADE also the collision share, its contact law's
    normal damping over the law's whole dissipation over the same cycles (YADE does not track the
    rolling law's plastic work, which granudamp's total includes).
    """
    params = _ring_copy(peers, work, start, point[HZ], point.get(AMPLITUDE, 0.1), point.get(RESTITUTION, 0.2))
    s = _run_harness(work, "RC_claim", code, cycles)
    out = {"counted_work_J": s["W_per_cycle"][1:], "wall_s": s["wall_s"], "dt_s": params["dt"]}
    if code == "yade":
        counted = s["yade_energy"]["per_cycle"][1:]
        out["collision_share"] = (sum(c["normDampDissip"] for c in counted)
                                  / sum(c["law_dissip_total"] for c in counted))
    return out


def _ring_granudamp(start_file: Path, n: int, point: dict, cycles: int, dt_s: float) -> dict:
    """granudamp's ring_cable (the exact annulus) at ``point`` from the same start, at the peers' step and settling."""
    from granudamp.case.load import load_case
    from granudamp.engine import simulate

    sets = [f"{k}={v!r}" for k, v in point.items() if k in (HZ, AMPLITUDE, RESTITUTION)]
    if R_MASS in point:
        sets.append(f"particles.radius_m={point[R_MASS]!r}")
    case = load_case("ring_cable", sets + [f"simulation.dt_s={dt_s!r}",
                                    "filling.settle_min_s=0.5", "filling.settle_max_s=0.5", f"filling.count={n}",
                                    "filling.layout=file", f"filling.positions_path={start_file}",
                                    "simulation.warmup_cycles=1", f"simulation.counted_cycles={cycles - 1}"])
    r = simulate(case)
    # the summary's cycles are the counted ones: those after the warm-up cycle
    return {"counted_work_J": r.summary["work_per_cycle_J"], "collision_share": r.summary.get("collision_share"),
            "loop_wall_s": r.summary.get("loop_wall_s")}


def ring(study: str, peers: Path, starts: int, jitter_m: float, granudamp_only: bool = False,
         code: str = "liggghts") -> None:
    """LIGGGHTS (or YADE) and granudamp from the same starts at a ring study's decisive points; writes the rows.

    ``granudamp_only`` runs granudamp's side again and keeps the stored peer rows.  YADE runs the
    points of ``YADE_POINTS``: the claims on the collision share, which LIGGGHTS does not break down.
    """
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
    source = "ring" if code == "liggghts" else f"ring_{code}"
    if granudamp_only:
        import pandas as pd

        stored = pd.read_csv(OUT / study / f"{source}.csv")
        stored = stored[stored["code"] == code]
    meta = {"protocol": f"the peers' RC (their mesh in {code.upper()}, the exact annulus in granudamp, their dt) at "
                        f"the study's point (its frequency and whichever of the amplitude, the sphere count and the "
                        f"particle-particle restitution it sets; else RC's 0.1 m, 100 and 0.2), 0.5 s settling, "
                        f"then as many cycles as granudamp's study counted at the point; the energy per cycle is "
                        f"the mean container work after the first; {starts} starts, the peers' lattice with each "
                        f"sphere moved by {jitter_m:g} m (the spheres of a count below 100 spread evenly through "
                        f"the lattice's order; where the sphere radius is the study's axis, the study's own "
                        f"random placement at the point, filling.seed = start)",
            "command": f"NUMBA_NUM_THREADS=1 nice -n 10 python3 benchmarks/peer_claims.py ring {study}"
                       + (f" --starts {starts}" if starts != 3 else "") + (" --code yade" if code == "yade" else ""),
            "efficiency": "energy per cycle over the peak kinetic energy of granudamp's row at the same point"}
    if granudamp_only:
        meta["granudamp_rows"] = (f"{meta['command']} --granudamp-only: granudamp's side run again from the same "
                                  f"starts, the stored {code} rows kept")
    if code == "yade":
        meta["collision_share"] = ("YADE: its contact law's normal damping over the law's dissipation (normal and "
                                   "shear damping, friction; YADE does not track the rolling law's plastic work) over "
                                   "the cycles after the first; granudamp: its summary's collision_share")
    with tempfile.TemporaryDirectory(prefix="granudamp-peer-claims-") as tmp:
        for params, row in decisive_points((RING_POINTS if code == "liggghts" else YADE_POINTS)[study], ours):
            # counted as granudamp counted this point: to the end of its steady cycles
            cycles = int(row["steady_first_cycle"] + row["steady_cycles"])
            per_j = float(row["efficiency"] / row["energy_per_cycle_J"])
            n = int(params.get("filling.count", 100))
            for k in range(1, starts + 1):
                if R_MASS in params:     # no lattice of these spheres: the study's own random placement
                    placed = study_start(study, params, k) - shift
                    start = np.column_stack([placed, np.full(len(placed), params[R_MASS])])
                    n = len(start)
                else:
                    full = moved_start(lattice, k, jitter_m)
                    start = full[np.round(np.linspace(0, len(full) - 1, n)).astype(int)]   # spread along it
                tag = "_".join(f"{v:g}" for v in params.values()) + f"_s{k}"
                if granudamp_only:
                    here = stored[stored["start"] == k]
                    for key, v in params.items():
                        here = here[abs(here[key] - v) < 1e-12]
                    dt = _ring_copy(peers, Path(tmp) / f"peers_{tag}", start, params[HZ],
                                    params.get(AMPLITUDE, 0.1), params.get(RESTITUTION, 0.2))["dt"]
                    lig = {**here.iloc[0].to_dict(), "dt_s": dt}
                else:
                    lig = _ring_peer(peers, Path(tmp) / f"peers_{tag}", start, params, cycles, code)
                ours_start = start.copy()
                ours_start[:, :3] += shift
                f = Path(tmp) / f"start_{tag}.txt"
                np.savetxt(f, ours_start, fmt="%.17e")
                gd = _ring_granudamp(f, n, params, cycles, lig["dt_s"])
                if granudamp_only:
                    rows.append({c: v for c, v in lig.items() if c != "dt_s"})
                for who, res in ((code, lig), ("granudamp", gd))[int(granudamp_only):]:
                    w = res["counted_work_J"]                # the cycles after the warm-up one
                    e = float(np.mean(w))
                    rows.append({"code": who, "start": k, **params, "energy_per_cycle_J": e,
                                 "efficiency": e * per_j, "cycles": len(w), "cycles_run": cycles,
                                 "wall_s": res.get("wall_s", res.get("loop_wall_s")),
                                 **({"collision_share": res.get("collision_share")} if code == "yade" else {})})
                print(study, params, k, {r["code"]: (round(r["efficiency"], 4), r.get("collision_share"))
                                         for r in rows[-2:]}, flush=True)
                write_rows(study, source, rows, meta)     # each start kept as it ends
    print(write_rows(study, source, rows, meta))


FILL = "filling.fill_rate"
RADIUS = "particles.radius_m"
#: the pipe clamp's decisive points: the seed's optimum (60 %) against granudamp's (100 %); the restitution's and the
#: friction's ends at the default fill, where granudamp's change is inside the claim's tolerance
CLAMP_POINTS = {
    "pipe_clamp_fill_rate": [({}, FILL, [0.6, 1.0])],
    "pipe_clamp_fill_rate_horizontal": [({}, FILL, [0.6, 1.0])],
    "pipe_clamp_restitution": [({FILL: 0.6}, RESTITUTION, [0.15, 0.75])],
    "pipe_clamp_friction": [({FILL: 0.6}, FRICTION, [0.15, 0.95])],
    # "at each fill, the energy falls as the spheres grow": at the lowest fill, the study's ends (x4.4 rise in
    # granudamp); at the highest, 1.25 against 2 mm (the rise is there; 0.5 mm is 12 993 spheres)
    "pipe_clamp_size": [({"fill_ratio_by_count": 0.0868}, RADIUS, [0.0005, 0.002]),
                        ({"fill_ratio_by_count": 0.3471}, RADIUS, [0.00125, 0.002])],
    # "at A = 1 mm the optimal fill rate of 2 mm spheres is 75-97 %": 90 % (the seed's range) against 100 %
    # (granudamp's optimum, 18 % above 90 %; 95 % is only 7 % below it)
    "aircraft_fill_rate_size": [({RADIUS: 0.001}, FILL, [0.9, 1.0])],
}
#: where granudamp's rows at the decisive points are another study's: pipe_clamp_size's full-stiffness rows lack
#: its small spheres, its softened twin (at the scale both codes run) has them all
CLAMP_ROWS = {"pipe_clamp_size": "pipe_clamp_size_soft"}
#: the clamp a study shakes where it is not pipe_clamp: [seed002]'s six-cavity aircraft clamp
CLAMP_BASES = {"aircraft_fill_rate_size": "aircraft_pipe_clamp"}
#: the settling both codes give a start: pipe_clamp's random placement falls into place in 0.1 s; the aircraft
#: study's starts are poured (filling.layout = "poured"), already at rest, and get the study's own 0.03 s
CLAMP_SETTLE_S = {"pipe_clamp": 0.1, "aircraft_pipe_clamp": 0.03}
#: the studies shaken horizontally across the pipe (y), as [seed003] describes; the others along z
CLAMP_HORIZONTAL = ("pipe_clamp_fill_rate_horizontal",)
#: both codes soften the contacts by this (the scale pipe_clamp's stored soften check allows, shaken along z)
CLAMP_SCALE = 0.003
#: ... except where the study's own check allows less: shaken along y, pipe_clamp's check allows x0.01 only
CLAMP_SCALES = {"pipe_clamp_fill_rate_horizontal": 0.01,
                # the aircraft clamp's own check refuses every scale (docs/validation.md): full stiffness
                "aircraft_fill_rate_size": 1.0}


def clamp_scale(study: str) -> float:
    """The contact stiffness scale both codes run a pipe-clamp study's decisive points at."""
    return CLAMP_SCALES.get(study, CLAMP_SCALE)


def clamp_mesh(path: Path, shift_x_m: float, segments: int = 30, base: str = "pipe_clamp") -> int:
    """A clamp's cavities (the ``sector_clamp`` of case ``base``, radial walls included) as one ASCII STL.

    Each cavity is bounded by its two cylinders, its two end caps and its two side planes, each
    ``radial_wall_m / 2`` from the radial line; ``segments`` per cavity along the angle (3 degrees:
    a sagitta of 14 um on the outer wall), in the peers' frame (x from 0: the case's x plus
    ``shift_x_m``).  The faces share their edges' vertices.  Returns the triangle count.
    """
    import math

    import trimesh

    from granudamp.case.load import load_case

    c = load_case(base).container
    ri, ro, half_l, h = c.inner_diameter_m / 2, c.outer_diameter_m / 2, c.length_m / 2, c.radial_wall_m / 2
    nr, nx = 8, 8
    radii = ri + (ro - ri) * np.linspace(0.0, 1.0, nr + 1)
    xs = np.linspace(-half_l, half_l, nx + 1) + shift_x_m
    u = np.linspace(0.0, 1.0, segments + 1)
    verts, faces = [], []

    def grid(points: np.ndarray) -> None:   # (a, b, 3): two triangles per cell
        a, b, _ = points.shape
        base = sum(len(v) for v in verts)
        verts.append(points.reshape(-1, 3))
        idx = base + np.arange(a * b).reshape(a, b)
        for i in range(a - 1):
            for j in range(b - 1):
                faces.append((idx[i, j], idx[i + 1, j], idx[i + 1, j + 1]))
                faces.append((idx[i, j], idx[i + 1, j + 1], idx[i, j + 1]))

    def polar(x, r, th):
        return np.stack(np.broadcast_arrays(x, r * np.cos(th), r * np.sin(th)), axis=-1)

    for k in range(c.n_cavities):
        t0 = math.radians(c.first_angle_deg) + k * 2 * math.pi / c.n_cavities
        t1 = t0 + 2 * math.pi / c.n_cavities
        def th(r, t0=t0, t1=t1):     # the cavity's angles at radius r (an array), the walls' half taken off
            lo, hi = t0 + np.arcsin(h / r), t1 - np.arcsin(h / r)
            return lo + u[None, :] * (hi - lo)

        for r in (ri, ro):                                   # the cylinders: x by angle
            grid(polar(xs[:, None], r, th(np.full((1, 1), r))))
        for x in (xs[0], xs[-1]):                            # the end caps: radius by angle
            grid(polar(x, radii[:, None], th(radii[:, None])))
        for ang, sign in ((t0, 1.0), (t1, -1.0)):            # the side planes, h from the radial line
            s = np.sqrt(radii ** 2 - h ** 2)
            radial, normal = np.array([math.cos(ang), math.sin(ang)]), np.array([-math.sin(ang), math.cos(ang)])
            yz = s[:, None] * radial + sign * h * normal     # (nr + 1, 2)
            pts = np.stack(np.broadcast_arrays(xs[:, None], yz[None, :, 0], yz[None, :, 1]), axis=-1)
            grid(pts)
    mesh = trimesh.Trimesh(np.concatenate(verts), np.array(faces), process=True)
    path.write_bytes(mesh.export(file_type="stl_ascii").encode())
    return len(mesh.faces)


def _pp_claim_run(cases: Path, text: str, amplitude_m: float, frequency_hz: float) -> dict:
    """``cases.py`` (its PP family already rewritten in ``text``) with a run ``PP_claim`` at (A, f); its params."""
    cases.write_text(text.replace(
        '    "PP": dict(family="PP",', f'    "PP_claim": dict(family="PP", A={amplitude_m!r}, f={frequency_hz!r}),\n'
                                      f'    "PP": dict(family="PP",', 1))
    return _run_params(cases, "PP_claim")


def _clamp_copy(peers: Path, work: Path, start: np.ndarray, point: dict, shift_x_m: float, axis: int = 2,
                scale: float = CLAMP_SCALE, base: str = "pipe_clamp") -> dict:
    """A copy of the peers' folder running a whole clamp (run ``PP_claim``) from ``start`` at ``point``.

    The peers' one-cavity PP becomes the clamp of case ``base`` (the same steel spheres in
    aluminium, the same contact law): its mesh (:func:`clamp_mesh`), ``start``'s spheres (n, 3;
    the case's frame) of the point's radius, a domain around all its cavities, the point's
    amplitude, frequency and particle-particle restitution and friction, both moduli times
    ``scale`` (the step follows, by the peers' own rule), shaken along ``axis`` (1: y, 2: z).
    """
    import math
    import re

    from mesh_rc_ensemble import copy_harness

    from granudamp.case.load import load_case

    case = load_case(base)
    c = case.container
    radius = point.get(RADIUS, case.particles.radius_m)
    pts = start + np.array([shift_x_m, 0.0, 0.0])
    copy_harness(peers, work, "PP", np.column_stack([pts, np.full(len(pts), radius)]))
    clamp_mesh(work / "geom" / "PP_container.stl", shift_x_m, base=base)
    amplitude, frequency = point.get(AMPLITUDE, case.motion.amplitude_m), point.get(HZ, case.motion.frequency_hz)
    e_pp = point.get(RESTITUTION, case.contact.particle_particle.restitution)
    mu_pp = point.get(FRICTION, case.contact.particle_particle.friction)
    s = scale
    inp = work / "liggghts" / "PP.in"
    text = inp.read_text()
    span = c.outer_diameter_m / 2 + amplitude + 0.004
    subs = [(r"^region +domain block .*$", f"region       domain block -0.002 {c.length_m + 0.002!r} {-span!r} "
                                          f"{span!r} {-span!r} {span!r} units box"),
            (r"^(fix m1 all property/global youngsModulus peratomtype) 2\.0e11 6\.89e10$",
             rf"\g<1> {2.0e11 * s!r} {6.89e10 * s!r}"),
            (r"^(set +group all diameter) 0\.002 ", rf"\g<1> {2 * radius!r} "),
            (r"^(fix m3 all property/global coefficientRestitution peratomtypepair 2) 0\.45 ", rf"\g<1> {e_pp!r} "),
            (r"^(fix m4 all property/global coefficientFriction peratomtypepair 2) 0\.15 ", rf"\g<1> {mu_pp!r} ")]
    for pattern, repl in subs:
        text, n = re.subn(pattern, repl, text, count=1, flags=re.M)
        if n != 1:
            raise SystemExit(f"{inp}: no line matches {pattern}")
    inp.write_text(text)
    cases = work / "cases.py"
    text = cases.read_text()
    block = re.search(r'    "PP": dict\(\n.*?\n    \),\n', text, flags=re.S)
    soft = f"n={len(pts)}, part=dict(STEEL, E=STEEL['E'] * {s!r}), wall=dict(ALU, E=ALU['E'] * {s!r}),"
    new = (block.group(0).replace("n=305, part=STEEL, wall=ALU,", soft).replace("R=0.001,", f"R={radius!r},")
           .replace("ri=0.01125, ro=0.020, L=0.026,", f"ri={c.inner_diameter_m / 2!r}, ro={c.outer_diameter_m / 2!r}, "
                                                      f"L={c.length_m!r},")
           .replace("pp=(0.45, 0.15, 0.15)", f"pp=({e_pp!r}, {mu_pp!r}, 0.15)")
           .replace("th0=math.radians(225.0), th1=math.radians(315.0)", f"th0=0.0, th1={2 * math.pi!r}")
           .replace("settle_time=0.10", f"settle_time={CLAMP_SETTLE_S[base]!r}")
           .replace("axis=2,", f"axis={axis},"))
    if (new.count("dict(STEEL") != 1 or "th0=0.0" not in new or f"pp=({e_pp!r}" not in new
            or f"R={radius!r}," not in new or f"axis={axis}," not in new or f"L={c.length_m!r}," not in new):
        raise SystemExit(f"{cases}: PP's family is not the expected one")
    return _pp_claim_run(cases, text.replace(block.group(0), new), amplitude, frequency)


def _clamp_granudamp(start_file: Path, n: int, point: dict, cycles: int, dt_s: float, axis: int = 2,
                     scale: float = CLAMP_SCALE, base: str = "pipe_clamp") -> dict:
    """granudamp's clamp ``base`` at ``point`` from the same start, softened as LIGGGHTS is, at its step and
    settling."""
    from granudamp.case.load import load_case
    from granudamp.engine import simulate

    sets = [f"{k}={v!r}" for k, v in point.items() if k in (HZ, AMPLITUDE, RESTITUTION, FRICTION, RADIUS)]
    sets.append(f"motion.direction={[float(i == axis) for i in range(3)]!r}")
    settle = CLAMP_SETTLE_S[base]
    case = load_case(base, sets + [
        "filling.fill_rate=", "filling.full_count=", f"filling.count={n}", "filling.layout=file",
        f"filling.positions_path={start_file}", f"filling.settle_min_s={settle!r}",
        f"filling.settle_max_s={settle!r}", f"contact.stiffness_scale={scale!r}",
        f"simulation.dt_s={dt_s!r}", "simulation.warmup_cycles=1", f"simulation.counted_cycles={cycles - 1}"])
    r = simulate(case)
    # the summary's cycles are the counted ones: those after the warm-up cycle
    return {"counted_work_J": r.summary["work_per_cycle_J"], "collision_share": r.summary.get("collision_share"),
            "loop_wall_s": r.summary.get("loop_wall_s")}


def study_start(study: str, point: dict, k: int, layout: str | None = None) -> np.ndarray:
    """The study's own placement at ``point`` with ``filling.seed = k``: (n, 3), the case's frame.

    The point is resolved as the study resolves it (its fill, or its count from a derived axis
    such as ``fill_ratio_by_count``, its sphere radius), then only the seed is changed, and the
    ``layout`` where one is given.
    """
    from granudamp.case.build import build
    from granudamp.case.load import set_key, validate_case
    from granudamp.studies.design import load_study

    st = load_study(study)
    (pt,) = st.select({key: [v] for key, v in point.items()})
    data = pt["case"]
    set_key(data, "filling.seed", k)
    if layout is not None:
        set_key(data, "filling.layout", layout)
    return np.asarray(build(validate_case(data, st.base_dir)).positions_m, float)


def _liggghts_result(summary: dict) -> dict:
    """A harness run's counted work (the cycles after the first), wall time and spheres found outside."""
    return {"counted_work_J": summary["W_per_cycle"][1:], "wall_s": summary["wall_s"],
            "n_outside": (summary.get("containment") or {}).get("n_outside")}


def _keep_pair(rows: list, study: str, source: str, meta: dict, params: dict, k: int, cycles: int, n: int,
               lig: dict, gd: dict) -> None:
    """Append LIGGGHTS's and granudamp's rows of start ``k`` at ``params``, print them, and store every row so far."""
    for code, res in (("liggghts", lig), ("granudamp", gd)):
        w = res["counted_work_J"]                # the cycles after the warm-up one
        rows.append({"code": code, "start": k, **params, "energy_per_cycle_J": float(np.mean(w)),
                     "cycles": len(w), "cycles_run": cycles, "n_particles": n,
                     "collision_share": res.get("collision_share"),
                     "wall_s": res.get("wall_s", res.get("loop_wall_s"))})
    print(study, params, k, {r["code"]: f"{r['energy_per_cycle_J']:.5g}" for r in rows[-2:]},
          "outside:", lig["n_outside"], flush=True)
    write_rows(study, source, rows, meta)     # each start kept as it ends


def clamp_meta(study: str, starts: int) -> dict:
    """The protocol and the command of a clamp study's peer rows (``<source>.json`` beside them)."""
    from granudamp.case.load import load_case

    shake = 1 if study in CLAMP_HORIZONTAL else 2
    base = CLAMP_BASES.get(study, "pipe_clamp")
    scale = clamp_scale(study)
    check = ("at full stiffness (the clamp's own soften check allows no scale)" if scale == 1.0 else
             f"with the moduli times {scale:g} (the scale "
             + ("the soften check beside the study's rows" if study in CLAMP_SCALES
                else "pipe_clamp's own soften check") + " allows)")
    n_cav = load_case(base).container.n_cavities
    return {"protocol": f"the whole clamp `{base}` (its {n_cav} cavities with their radial walls as one mesh in "
                        f"LIGGGHTS, sector_clamp in granudamp), shaken along {'yz'[shake - 1]}, at the study's "
                        f"point, from the study's own placement there (`{CLAMP_ROWS.get(study, study)}`, "
                        f"filling.seed = start), both codes {check} and the peers' "
                        f"step for it, {CLAMP_SETTLE_S[base]:g} s of settling, then as many cycles as granudamp's "
                        f"study "
                        f"counted at the point (at least 4); the energy per cycle is the mean container work after "
                        f"the first; {starts} starts",
            "command": f"NUMBA_NUM_THREADS=1 nice -n 10 python3 benchmarks/peer_claims.py clamp {study}"
                       + (f" --starts {starts}" if starts != 3 else "")}


def clamp(study: str, peers: Path, starts: int) -> None:
    """LIGGGHTS and granudamp from the same starts at a pipe-clamp study's decisive points; writes the peer rows."""
    import sys
    import tempfile

    sys.path.insert(0, str(HERE / "docs"))
    from make_studies import read_study

    from granudamp.case.load import load_case

    ours, _ = read_study(STUDIES / CLAMP_ROWS.get(study, study))
    shake = 1 if study in CLAMP_HORIZONTAL else 2          # the axis of the motion: y or z
    base = CLAMP_BASES.get(study, "pipe_clamp")
    shift = load_case(base).container.length_m / 2     # the peers' x runs from 0, the case's from -L/2
    rows = []
    meta = clamp_meta(study, starts)
    with tempfile.TemporaryDirectory(prefix="granudamp-peer-claims-") as tmp:
        for params, row in decisive_points(CLAMP_POINTS[study], ours):
            cycles = max(4, int(row["steady_first_cycle"] + row["steady_cycles"]))
            for k in range(1, starts + 1):
                start = study_start(CLAMP_ROWS.get(study, study), params, k)
                tag = "_".join(f"{v:g}" for v in params.values()) + f"_s{k}"
                work = Path(tmp) / f"peers_{tag}"
                lig_params = _clamp_copy(peers, work, start, params, shift, shake, clamp_scale(study), base)
                lig = _liggghts_result(_run_harness(work, "PP_claim", "liggghts", cycles))
                f = Path(tmp) / f"start_{tag}.txt"
                np.savetxt(f, start, fmt="%.17e")
                gd = _clamp_granudamp(f, len(start), params, cycles, lig_params["dt"], shake,
                                      clamp_scale(study), base)
                _keep_pair(rows, study, "clamp", meta, params, k, cycles, len(start), lig, gd)
    print(write_rows(study, "clamp", rows, meta))


RPM = "motion.rotation_rpm"
#: the shaft's decisive points: "the damping peaks at 90 rpm" against granudamp's 120 rpm (21 % above 90)
SHAFT_POINTS = {"shaft_rotation": [({}, RPM, [90.0, 120.0])]}
#: the shaft's starts are random placements (a poured bed of these soft spheres rests on its walls with overlaps a
#: file layout refuses, :mod:`granudamp.filling.from_file`): they fall at most 0.11 m, 0.15 s, and settle in both codes
SHAFT_SETTLE_S = 0.3


def _shaft_copy(peers: Path, work: Path, start: np.ndarray, point: dict, shift_x_m: float,
                segments: int = 180) -> dict:
    """A copy of the peers' folder running the shaft damper (run ``PP_claim``) from ``start`` at ``point``.

    The peers' PP input becomes ``shaft``: its closed cylinder (``segments`` facets round, a
    sagitta of 9 um at 180) along x from 0 to L, ``start``'s rubber-coated spheres (n, 3; the
    case's frame, x shifted by ``shift_x_m``) in the steel drum, the case's materials and contact
    coefficients, and the drum both shaken along its axis (``wiggle``) and turned about it at the
    point's speed (a second ``move/mesh``, ``rotate``, superposed: its axis moves with the first).
    From the end of the settling both start, as in granudamp.  The container's work then
    counts the torque too: P = -F_x v - T_x w, with F and T the force and torque of the spheres
    on the drum (``mesh/surface/stress``; the torque about the x axis, whichever point of it).
    """
    import math
    import re

    import trimesh
    from mesh_rc_ensemble import copy_harness

    from granudamp.case.load import load_case

    case = load_case("shaft")
    c, part, wall = case.container, case.particles.material, case.container.material
    radius = case.particles.radius_m
    pts = start + np.array([shift_x_m, 0.0, 0.0])
    copy_harness(peers, work, "PP", np.column_stack([pts, np.full(len(pts), radius)]))
    drum = trimesh.creation.cylinder(radius=c.diameter_m / 2, height=c.length_m, sections=segments)
    drum.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, [0.0, 1.0, 0.0]))   # axis z -> x
    drum.apply_translation([shift_x_m, 0.0, 0.0])                  # centred on the case's origin: x from 0 to L
    (work / "geom" / "PP_container.stl").write_bytes(drum.export(file_type="stl_ascii").encode())
    rpm = point[RPM]
    amplitude, frequency = case.motion.amplitude_m, case.motion.frequency_hz
    omega = rpm * 2.0 * math.pi / 60.0

    def youngs(spec) -> float:                  # the table gives E or G
        return spec.material().youngs_modulus_pa

    pp, pw = case.contact.particle_particle, case.contact.particle_wall
    span = c.diameter_m / 2 + 0.01
    inp = work / "liggghts" / "PP.in"
    text = inp.read_text()
    subs = [(r"^region +domain block .*$", f"region       domain block {-amplitude - 0.01!r} "
                                          f"{c.length_m + amplitude + 0.01!r} {-span!r} {span!r} {-span!r} "
                                          f"{span!r} units box"),
            (r"^neighbor +0\.0003 bin$", f"neighbor     {0.2 * radius!r} bin"),
            (r"^(fix m1 all property/global youngsModulus peratomtype) .*$",
             rf"\g<1> {youngs(part)!r} {youngs(wall)!r}"),
            (r"^(fix m2 all property/global poissonsRatio peratomtype) .*$",
             rf"\g<1> {part.poisson_ratio!r} {wall.poisson_ratio!r}"),
            (r"^(fix m3 all property/global coefficientRestitution peratomtypepair 2) .*$",
             rf"\g<1> {pp.restitution!r} {pw.restitution!r} {pw.restitution!r} {pw.restitution!r}"),
            (r"^(fix m4 all property/global coefficientFriction peratomtypepair 2) .*$",
             rf"\g<1> {pp.friction!r} {pw.friction!r} {pw.friction!r} {pw.friction!r}"),
            (r"^(fix m5 all property/global coefficientRollingFriction peratomtypepair 2) .*$",
             rf"\g<1> {pp.rolling_friction!r} {pw.rolling_friction!r} {pw.rolling_friction!r} "
             rf"{pw.rolling_friction!r}"),
            (r"^(set +group all diameter) 0\.002 density 7850$",
             rf"\g<1> {2 * radius!r} density {part.density_kg_m3!r}")]
    for pattern, repl in subs:
        text, n = re.subn(pattern, repl, text, count=1, flags=re.M)
        if n != 1:
            raise SystemExit(f"{inp}: no line matches {pattern}")
    inp.write_text(text)
    tail = work / "liggghts" / "common_tail.lig"
    text = tail.read_text()
    shake = "fix          shake all move/mesh mesh cad wiggle amplitude ${ax} ${ay} ${az} period ${T}\n"
    power = "variable     pw  equal -f_cad[${axis}]*v_vc\n"
    if text.count(shake) != 1 or text.count(power) != 1:
        raise SystemExit(f"{tail}: the shake and power lines are not the expected ones")
    spin = (f"fix          spin all move/mesh mesh cad rotate origin 0.0 0.0 0.0 axis 1.0 0.0 0.0 "
            f"period {60.0 / rpm!r}\n")
    text = text.replace(shake, shake + spin)
    text = text.replace(power, f"variable     pw  equal -f_cad[${{axis}}]*v_vc-f_cad[4]*{omega!r}\n")
    tail.write_text(text)
    cases = work / "cases.py"
    text = cases.read_text()
    block = re.search(r'    "PP": dict\(\n.*?\n    \),\n', text, flags=re.S)
    mat = (f"part=dict(rho={part.density_kg_m3!r}, E={youngs(part)!r}, nu={part.poisson_ratio!r}), "
           f"wall=dict(rho={wall.density_kg_m3!r}, E={youngs(wall)!r}, nu={wall.poisson_ratio!r}),")
    new = (block.group(0).replace("n=305, part=STEEL, wall=ALU,", f"n={len(pts)}, {mat}")
           .replace("R=0.001,", f"R={radius!r},")
           .replace("pp=(0.45, 0.15, 0.15), pw=(0.45, 0.17, 0.001)",
                    f"pp=({pp.restitution!r}, {pp.friction!r}, {pp.rolling_friction!r}), "
                    f"pw=({pw.restitution!r}, {pw.friction!r}, {pw.rolling_friction!r})")
           .replace("ri=0.01125, ro=0.020, L=0.026,", f"ri=0.0, ro={c.diameter_m / 2!r}, L={c.length_m!r},")
           .replace("th0=math.radians(225.0), th1=math.radians(315.0)", f"th0=0.0, th1={2 * math.pi!r}")
           .replace("settle_time=0.10", f"settle_time={SHAFT_SETTLE_S!r}")
           .replace("axis=2,", "axis=0,"))
    if "STEEL" in new or "th0=0.0" not in new or "axis=0," not in new or f"R={radius!r}," not in new \
            or "ri=0.0," not in new or f"pp=({pp.restitution!r}" not in new:
        raise SystemExit(f"{cases}: PP's family is not the expected one")
    return _pp_claim_run(cases, text.replace(block.group(0), new), amplitude, frequency)


def _shaft_granudamp(start_file: Path, n: int, point: dict, cycles: int, dt_s: float) -> dict:
    """granudamp's shaft at ``point`` from the same start, at the peers' step and settling."""
    from granudamp.case.load import load_case
    from granudamp.engine import simulate

    case = load_case("shaft", [
        f"{RPM}={point[RPM]!r}", "filling.mass_ratio=", "filling.system_mass_kg=", f"filling.count={n}",
        "filling.layout=file", f"filling.positions_path={start_file}", f"filling.settle_min_s={SHAFT_SETTLE_S!r}",
        f"filling.settle_max_s={SHAFT_SETTLE_S!r}", f"simulation.dt_s={dt_s!r}", "simulation.warmup_cycles=1",
        f"simulation.counted_cycles={cycles - 1}"])
    r = simulate(case)
    return {"counted_work_J": r.summary["work_per_cycle_J"], "collision_share": r.summary.get("collision_share"),
            "loop_wall_s": r.summary.get("loop_wall_s")}


def shaft(study: str, peers: Path, starts: int) -> None:
    """LIGGGHTS and granudamp from the same starts at the shaft's decisive points; writes the peer rows."""
    import sys
    import tempfile

    sys.path.insert(0, str(HERE / "docs"))
    from make_studies import read_study

    from granudamp.case.load import load_case

    ours, _ = read_study(STUDIES / study)
    shift = load_case("shaft").container.length_m / 2     # the peers' x runs from 0, the case's from -L/2
    rows = []
    meta = {"protocol": "the shaft damper (its drum a closed cylinder mesh in LIGGGHTS, shaken along its axis by "
                        "one move/mesh and turned about it by a second, superposed; the exact cylinder in "
                        "granudamp), at the study's speed, from the study's own filling there placed at random "
                        "(filling.seed = start; the study pours it, and a poured bed of these soft spheres rests on "
                        f"the walls with overlaps a file layout refuses), the peers' step, {SHAFT_SETTLE_S:g} s of "
                        "settling at rest, then both motions at "
                        "once and as many cycles as granudamp's study counted at the point (at least 4); the "
                        "energy per cycle is the mean container work after the first, the torque's included "
                        f"(-F v - T w); {starts} starts",
            "command": f"NUMBA_NUM_THREADS=1 nice -n 10 python3 benchmarks/peer_claims.py shaft {study}"
                       + (f" --starts {starts}" if starts != 3 else "")}
    with tempfile.TemporaryDirectory(prefix="granudamp-peer-claims-") as tmp:
        for params, row in decisive_points(SHAFT_POINTS[study], ours):
            cycles = max(4, int(row["steady_first_cycle"] + row["steady_cycles"]))
            for k in range(1, starts + 1):
                start = study_start(study, params, k, layout="random")
                tag = "_".join(f"{v:g}" for v in params.values()) + f"_s{k}"
                work = Path(tmp) / f"peers_{tag}"
                lig_params = _shaft_copy(peers, work, start, params, shift)
                lig = _liggghts_result(_run_harness(work, "PP_claim", "liggghts", cycles))
                f = Path(tmp) / f"start_{tag}.txt"
                np.savetxt(f, start, fmt="%.17e")
                gd = _shaft_granudamp(f, len(start), params, cycles, lig_params["dt"])
                _keep_pair(rows, study, "shaft", meta, params, k, cycles, len(start), lig, gd)
    print(write_rows(study, "shaft", rows, meta))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    sub.add_parser("trends", help="ring_friction and ring_restitution rows from ring_trends_peers.json")
    r = sub.add_parser("ring", help="a ring study's decisive points in LIGGGHTS and granudamp, same starts")
    r.add_argument("study", choices=sorted(RING_POINTS))
    r.add_argument("--peers", type=Path, default=HERE / "peers", help="the peers' harness folder")
    r.add_argument("--starts", type=int, default=3, help="moved copies of the peers' lattice")
    r.add_argument("--jitter", type=float, default=1e-4, help="how far each sphere is moved, m")
    r.add_argument("--granudamp-only", action="store_true", help="run granudamp's side again, keep the peer's rows")
    r.add_argument("--code", choices=("liggghts", "yade"), default="liggghts",
                   help="the peer code (yade: the collision-share points of YADE_POINTS)")
    c = sub.add_parser("clamp", help="a pipe-clamp study's decisive points in LIGGGHTS and granudamp, same starts")
    c.add_argument("study", choices=sorted(CLAMP_POINTS))
    c.add_argument("--peers", type=Path, default=HERE / "peers", help="the peers' harness folder")
    c.add_argument("--starts", type=int, default=3, help="random placements (filling.seed = 1, 2, ...)")
    s = sub.add_parser("shaft", help="the shaft's decisive points in LIGGGHTS and granudamp, same starts")
    s.add_argument("study", choices=sorted(SHAFT_POINTS))
    s.add_argument("--peers", type=Path, default=HERE / "peers", help="the peers' harness folder")
    s.add_argument("--starts", type=int, default=3, help="poured beds (filling.seed = 1, 2, ...)")
    a = ap.parse_args()
    if a.what == "trends":
        trends()
    elif a.what == "ring":
        ring(a.study, a.peers, a.starts, a.jitter, a.granudamp_only, a.code)
    elif a.what == "clamp":
        clamp(a.study, a.peers, a.starts)
    else:
        shaft(a.study, a.peers, a.starts)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
