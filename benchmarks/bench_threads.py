#!/usr/bin/env python3
"""Scaling benchmark: particle-steps/s and memory per sphere from 100 to 10^5 spheres, 1 and 2 threads.

What it measures
----------------
A box of steel spheres R 5 mm (the grid layout: a simple-cubic lattice of
touching spheres, half the box high) is built for each size, settled for
``--settle`` seconds (default 5 ms: the lattice sags under gravity into a
dense, fully contacting bed) with one thread, and then, from copies of that
state, run for a fixed number of steps

* **at rest** (the container still: the dense-bed regime of settling), and
* **shaken** (A 2 mm at 50 Hz, vertical: 2 g, the bed lifts off and lands),

with 1 thread (the serial sweeps) and with 2 threads (the threaded sweeps,
forced on whatever ``PARALLEL_MIN_SPHERES`` says), in particle-steps per
second of wall time.  Both thread counts give bitwise the same state (checked
here on every size, by hashing positions, velocities and the ledger).  The
memory per sphere is the bytes of the model's and the state's arrays
(neighbour lists and contact history included) over the number of spheres.

With ``--liggghts``, the same bed (granudamp's settled positions, the box as a
12-triangle STL, the same materials, step and contact law: Hertz-Mindlin with
CDT rolling friction) is run by LIGGGHTS 3.8 on 1 and on 2 MPI processes
(``mpirun --allow-run-as-root -np 2 liggghts``) for the same number of steps,
at rest and shaken, for the sizes given by ``--liggghts-sizes``.

Usage
-----
    python3 benchmarks/bench_threads.py                        # 100 .. 1e4 spheres
    python3 benchmarks/bench_threads.py --sizes 100 1000 10000 100000 --liggghts \\
        --json docs/data/bench_threads.json --plot docs/figures/threads.png

Run it on an otherwise idle machine; the docs table is rebuilt from the JSON
by ``docs/make_docs.py``.
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
os.environ.setdefault("NUMBA_NUM_THREADS", str(os.cpu_count() or 1))   # before bench_speed's one-core default
sys.path.insert(0, str(HERE))
from bench_speed import _commit, machine  # noqa: E402

RADIUS_M = 0.005
STEEL = dict(density_kg_m3=7850.0, youngs_modulus_pa=2.0e11, poisson_ratio=0.3)
CONTACT = dict(restitution=0.45, friction=0.3, rolling_friction=0.01)


def grid_counts(n: int) -> list[int]:
    """A nearly cubic lattice of about ``n`` spheres: nx = ny = 2 nz."""
    nz = max(1, round((n / 4) ** (1 / 3)))
    nx = max(1, round(math.sqrt(n / nz)))
    return [nx, nx, nz]


def case_data(n: int, settle_s: float) -> dict:
    c = grid_counts(n)
    d = 2 * RADIUS_M
    size = [c[0] * d + 1e-4, c[1] * d + 1e-4, 2 * c[2] * d]
    return {
        "name": f"box_{n}", "description": "scaling benchmark box",
        "particles": {"radius_m": RADIUS_M, "material": STEEL},
        "container": {"type": "box", "size_m": size, "mass_kg": 1.0, "material": STEEL},
        "contact": {"normal_model": "hertz_mindlin", "particle_particle": CONTACT, "particle_wall": CONTACT},
        "filling": {"count": int(np.prod(c)), "layout": "grid", "grid_counts": c,
                    "settle_min_s": settle_s, "settle_max_s": settle_s},
        "motion": {"type": "harmonic", "amplitude_m": 0.002, "frequency_hz": 50.0, "direction": [0.0, 0.0, 1.0]},
        "simulation": {"dt_fraction": 0.2, "warmup_cycles": 0, "counted_cycles": 1, "samples_per_cycle": 50},
    }


def _hash(st) -> str:
    h = hashlib.sha256()
    for a in (st.x_m, st.v_m_s, st.w_rad_s, st.ledger_J):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def _bytes(obj) -> int:
    return sum(v.nbytes for v in vars(obj).values() if isinstance(v, np.ndarray))


def run_granudamp(n: int, settle_s: float, steps: int) -> dict:
    """Build, settle (1 thread) and time ``steps`` steps at rest and shaken on 1 and 2 threads."""
    from granudamp.case.build import build
    from granudamp.case.load import validate_case
    from granudamp.sim import driver, threads
    from granudamp.sim.state import State

    built = build(validate_case(case_data(n, settle_s), HERE))
    model = built.model
    st0 = State.initial(model, built.positions_m)
    threads.set_threads(1)
    t0 = time.perf_counter()
    info = driver.settle(model, st0, settle_s, settle_s, 1e-9)
    settle_wall = time.perf_counter() - t0
    window = max(1, steps // 4)
    row = {"n": model.n, "dt_s": model.dt_s, "grid_counts": grid_counts(n), "settle_s": info.settle_s,
           "settle_steps": info.settle_steps, "settle_wall_s": settle_wall, "steps": 4 * window,
           "bytes_per_sphere": (_bytes(model) + _bytes(st0)) / model.n, "runs": []}
    real = driver.use_threads
    try:
        for k in (1, 2):
            threads.set_threads(k)
            driver.use_threads = (lambda _n, k=k: k > 1)
            for moving in (False, True):
                st = copy.deepcopy(st0)
                if moving:
                    driver.start_excitation(model, st, driver.initial_pose(model)[:3])
                driver.advance(model, st, 1, 2, moving=moving)        # warm the threads and caches
                t = time.perf_counter()
                driver.advance(model, st, 4, window, moving=moving)
                wall = time.perf_counter() - t
                row["runs"].append({"threads": k, "phase": "shaken" if moving else "rest", "wall_s": wall,
                                    "pps": model.n * (4 * window) / wall, "hash": _hash(st)})
                print(f"#   n {model.n} threads {k} {'shaken' if moving else 'rest'}: "
                      f"{row['runs'][-1]['pps']:.3g} particle-steps/s", flush=True)
    finally:
        driver.use_threads = real
        threads.set_threads(1)
    by = {(r["threads"], r["phase"]): r for r in row["runs"]}
    row["bitwise_same"] = all(by[(1, p)]["hash"] == by[(2, p)]["hash"] for p in ("rest", "shaken"))
    row["positions_m"] = st0.x_m.tolist() if n <= 20000 else None
    row["box_m"] = list(built.case.container.size_m)
    return row


STL_FACES = [((0, 0, 0), (1, 1, 0), (1, 0, 0)), ((0, 0, 0), (0, 1, 0), (1, 1, 0)),   # z = 0, normal -z
             ((0, 0, 1), (1, 0, 1), (1, 1, 1)), ((0, 0, 1), (1, 1, 1), (0, 1, 1)),
             ((0, 0, 0), (1, 0, 0), (1, 0, 1)), ((0, 0, 0), (1, 0, 1), (0, 0, 1)),
             ((0, 1, 0), (1, 1, 1), (1, 1, 0)), ((0, 1, 0), (0, 1, 1), (1, 1, 1)),
             ((0, 0, 0), (0, 0, 1), (0, 1, 1)), ((0, 0, 0), (0, 1, 1), (0, 1, 0)),
             ((1, 0, 0), (1, 1, 0), (1, 1, 1)), ((1, 0, 0), (1, 1, 1), (1, 0, 1))]


def _write_stl(path: Path, box) -> None:
    lines = ["solid box"]
    for tri in STL_FACES:
        v = np.array(tri, float) * np.asarray(box)
        nrm = np.cross(v[1] - v[0], v[2] - v[0])
        nrm /= np.linalg.norm(nrm)
        lines += [f"facet normal {nrm[0]:g} {nrm[1]:g} {nrm[2]:g}", "outer loop"]
        lines += [f"vertex {p[0]:.9e} {p[1]:.9e} {p[2]:.9e}" for p in v]
        lines += ["endloop", "endfacet"]
    lines.append("endsolid box")
    path.write_text("\n".join(lines) + "\n")


LIGGGHTS_IN = """units si
hard_particles yes
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
processors * * *
region domain block -0.01 {bx} -0.01 {by} -0.01 {bz} units box
create_box 2 domain
neighbor {skin} bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 2.0e11 2.0e11
fix m2 all property/global poissonsRatio peratomtype 0.3 0.3
fix m3 all property/global coefficientRestitution peratomtypepair 2 {e} {e} {e} {e}
fix m4 all property/global coefficientFriction peratomtypepair 2 {mu} {mu} {mu} {mu}
fix m5 all property/global coefficientRollingFriction peratomtypepair 2 {mur} {mur} {mur} {mur}
pair_style gran model hertz tangential history cohesion off rolling_friction cdt
pair_coeff * *
timestep {dt}
fix gravi all gravity 9.81 vector 0.0 0.0 -1.0
fix cad all mesh/surface file box.stl type 2
fix walls all wall/gran model hertz tangential history cohesion off rolling_friction cdt mesh n_meshes 1 meshes cad
include particles.lig
set group all diameter {d} density 7850
fix integr all nve/sphere
thermo 1000
run {steps}
fix shake all move/mesh mesh cad wiggle amplitude 0.0 0.0 0.002 period 0.02
run {steps}
"""


def run_liggghts(row: dict, procs: int, timeout: int) -> dict:
    """LIGGGHTS on the granudamp bed of ``row``: Loop times of the rest and the shaken run."""
    with tempfile.TemporaryDirectory(prefix="bench_threads_") as tmp:
        tmp = Path(tmp)
        _write_stl(tmp / "box.stl", row["box_m"])
        pos = np.asarray(row["positions_m"]) + 0.5 * np.asarray(row["box_m"])   # granudamp's box is centred
        (tmp / "particles.lig").write_text("".join(
            f"create_atoms 1 single {x:.12e} {y:.12e} {z:.12e} units box\n" for x, y, z in pos))
        b = row["box_m"]
        (tmp / "in.box").write_text(LIGGGHTS_IN.format(
            bx=b[0] + 0.01, by=b[1] + 0.01, bz=b[2] + 0.02, skin=0.4 * RADIUS_M, dt=repr(row["dt_s"]),
            e=CONTACT["restitution"], mu=CONTACT["friction"], mur=CONTACT["rolling_friction"], d=2 * RADIUS_M,
            steps=row["steps"]))
        mpi = ["mpirun", "--allow-run-as-root", "--oversubscribe", "-np", str(procs)] if procs > 1 else []
        t0 = time.perf_counter()
        rc = subprocess.call(["timeout", str(timeout)] + mpi + ["liggghts", "-in", "in.box", "-log", "log.lig",
                                                               "-screen", "screen.txt", "-nocite"], cwd=tmp)
        wall = time.perf_counter() - t0
        log = (tmp / "log.lig").read_text() if (tmp / "log.lig").exists() else ""
    found = re.findall(r"Loop time of ([0-9.eE+-]+) on \d+ procs for \d+ steps with (\d+) atoms", log)
    loops = [float(t) for t, _ in found]
    out = {"procs": procs, "rc": rc, "wall_s": wall, "n_final": int(found[-1][1]) if found else None}
    for phase, loop in zip(("rest", "shaken"), loops):
        out[phase] = {"wall_s": loop, "pps": row["n"] * row["steps"] / loop}
    return out


LAYER_PROBE = """
import sys, time
import numba, numpy as np
from numba import njit, prange
@njit(parallel=True)
def f(a):
    for i in prange(a.shape[0]):
        a[i] += 1.0
a = np.zeros(2)
numba.set_num_threads(2)
f(a)
t = time.perf_counter()
for _ in range(N):
    f(a)
print(numba.threading_layer(), (time.perf_counter() - t) / N)
"""


def layer_overhead(calls: int = 5000) -> dict:
    """Wall time of one empty 2-thread parallel call (us) for each of Numba's threading layers.

    Each layer in its own process (``NUMBA_THREADING_LAYER``); a layer that is
    not installed is reported with Numba's one-line reason.  A step of the
    threaded sweeps makes two or three parallel calls (docs/performance.md).
    """
    out = {}
    for layer in ("omp", "tbb", "workqueue"):
        env = dict(os.environ, NUMBA_THREADING_LAYER=layer, NUMBA_NUM_THREADS="2")
        p = subprocess.run([sys.executable, "-c", f"N = {calls}\n" + LAYER_PROBE], env=env,
                           capture_output=True, text=True, timeout=300)
        if p.returncode == 0:
            name, sec = p.stdout.split()
            out[layer] = {"us_per_call": 1e6 * float(sec)}
        else:
            out[layer] = {"error": (p.stderr.strip().splitlines() or ["failed"])[-1][:200]}
    return out


def plot(data: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    rows = data["rows"]
    n = [r["n"] for r in rows]
    for k, ls in ((1, "-"), (2, "--")):
        for phase, c in (("rest", "C0"), ("shaken", "C1")):
            y = [next(x["pps"] for x in r["runs"] if x["threads"] == k and x["phase"] == phase) for r in rows]
            ax.plot(n, y, ls, color=c, marker="o", label=f"granudamp, {k} thread{'s' if k > 1 else ''}, {phase}")
    for r in rows:
        for lg in r.get("liggghts", []):
            for phase, c in (("rest", "C0"), ("shaken", "C1")):
                if phase in lg:
                    ax.plot(r["n"], lg[phase]["pps"], "x" if lg["procs"] == 1 else "+", color=c, ms=9)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("spheres")
    ax.set_ylabel("particle-steps per second (wall)")
    ax.set_title("Box of R 5 mm spheres (x, +: LIGGGHTS on 1, 2 processes)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000])
    ap.add_argument("--settle", type=float, default=0.005, help="settling before the timed steps, s")
    ap.add_argument("--steps", type=int, default=2000, help="timed steps per phase (rounded to 4 windows)")
    ap.add_argument("--liggghts", action="store_true", help="also LIGGGHTS on 1 and 2 MPI processes")
    ap.add_argument("--liggghts-sizes", type=int, nargs="+", default=[1000, 10000])
    ap.add_argument("--timeout", type=int, default=1200)
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--plot", type=Path, default=None, help="write the figure (from this run, or --from)")
    ap.add_argument("--from", dest="from_json", type=Path, default=None, help="only plot a stored JSON")
    a = ap.parse_args(argv)
    if a.from_json:
        plot(json.loads(a.from_json.read_text()), a.plot)
        return 0
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    info = machine()
    print(f"# bench_threads: {info['date']}, {info['nproc']} cores, {info['cpu']}", flush=True)
    layers = layer_overhead()
    for k, v in layers.items():
        print(f"# threading layer {k}: " + (f"{v['us_per_call']:.1f} us per empty parallel call"
                                            if "us_per_call" in v else v["error"]), flush=True)
    import numba

    from granudamp.sim import threads as _threads  # noqa: F401  (sets the layer priority)
    run_granudamp(100, 0.0005, 40)     # untimed: load or compile the kernels
    rows = []
    for n in a.sizes:
        print(f"# granudamp, about {n} spheres ...", flush=True)
        row = run_granudamp(n, a.settle, a.steps)
        if a.liggghts and n in a.liggghts_sizes and row["positions_m"] is not None:
            row["liggghts"] = []
            for procs in (1, 2):
                print(f"# liggghts, {row['n']} spheres, {procs} process(es) ...", flush=True)
                row["liggghts"].append(run_liggghts(row, procs, a.timeout))
        row.pop("positions_m")
        rows.append(row)
    print("| spheres | bytes/sphere | threads | rest (p-steps/s) | shaken | 2 threads / 1 (rest, shaken) | bitwise |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        by = {(x["threads"], x["phase"]): x["pps"] for x in r["runs"]}
        for k in (1, 2):
            ratio = f"{by[(2, 'rest')] / by[(1, 'rest')]:.2f}, {by[(2, 'shaken')] / by[(1, 'shaken')]:.2f}" \
                if k == 2 else ""
            print(f"| {r['n']} | {r['bytes_per_sphere']:.0f} | {k} | {by[(k, 'rest')]:.3g} | "
                  f"{by[(k, 'shaken')]:.3g} | {ratio} | {r['bitwise_same']} |")
        for lg in r.get("liggghts", []):
            print(f"| {r['n']} | | LIGGGHTS np {lg['procs']} | {lg.get('rest', {}).get('pps', float('nan')):.3g} | "
                  f"{lg.get('shaken', {}).get('pps', float('nan')):.3g} | rc {lg['rc']} | |")
    try:
        used = numba.threading_layer()
    except ValueError:
        used = None
    data = dict(machine=info, commit=_commit(), settle_s=a.settle, steps=a.steps, threading_layer=used,
                layer_overhead=layers, rows=rows)
    if a.json:
        a.json.parent.mkdir(parents=True, exist_ok=True)
        a.json.write_text(json.dumps(data, indent=1))
    if a.plot:
        plot(data, a.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
