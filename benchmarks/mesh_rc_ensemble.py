"""RC at 20 Hz on the peers' mesh, late energy per cycle: granudamp and LIGGGHTS from the same starts.

The peers start RC from a lattice (``geom/RC_particles.txt``): 11 rings of
7 to 10 spheres, each ring in a plane x = const, 41.77 mm apart (1.77 mm
gaps).  Forces between spheres of one plane, and from walls whose normals
have no x part, lie in that plane, so the planes are an invariant set: from
that exact start granudamp keeps every sphere in its plane through the whole
run (11 distinct x values in every snapshot) and stays near 2390 J per
cycle, a bed of 11 two-dimensional layers.  LIGGGHTS loses the planes to
round-off (its final positions are spread in x) and climbs after the warm-up
to about 3360 J as the bed becomes three-dimensional; YADE's energy climbs
the same way (3022 J).  Each sphere moved by 0.1 mm in a random
direction is enough to send granudamp to the same late level.  So one run
from the lattice compares the codes' round-off, not their physics.

This script runs the harness's ``--cycles 10`` protocol (0.5 s settling, one
warm-up and nine counted cycles at the peers' dt; the late energy per cycle is
the mean container work of the last four) from the lattice and from ``K``
copies of it, each sphere moved by ``--jitter`` m in a random direction (seed
100 + k), in LIGGGHTS (a copy of the peers' folder with that start in
``geom/``), in granudamp on the same mesh (``ring_cable_mesh``) and on the
exact annulus (``ring_cable``), and compares the means over the moved starts;
once more in granudamp from moved copy 1 with one coordinate changed in its
last bit, to show how far one run's late level is from another's; and the
lattice in both codes on the peers' finer mesh (96 x 8, 3456 triangles), on
which the peers' README saw no climb within its four cycles.
Writes ``docs/data/mesh_rc_ensemble.json``; ``python3 docs/make_docs.py``
turns it into the table of docs/validation.md.

    NUMBA_NUM_THREADS=1 nice -n 10 python3 benchmarks/mesh_rc_ensemble.py [--starts 8] [--jitter 1e-4]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from granudamp.case.load import load_case
from granudamp.engine import simulate
from granudamp.io.atomic import write_text_atomic
from granudamp.verify.peers import PEER_CASES

HERE = Path(__file__).resolve().parents[1]
#: The peers' harness: the repository's copy.
PEERS = str(HERE / "peers")
# one snapshot per cycle: the distinct x values of the spheres (11 while the lattice's layers hold)
LATE = ["simulation.warmup_cycles=1", "simulation.counted_cycles=9", "output.snapshots_per_cycle=1"]


def moved_start(lattice: np.ndarray, k: int, jitter_m: float) -> np.ndarray:
    """The lattice (k = 0) or every sphere moved by ``jitter_m`` in a random direction (seed 100 + k)."""
    p = lattice.copy()
    if k:
        d = np.random.default_rng(100 + k).normal(size=(len(p), 3))
        p[:, :3] += jitter_m * d / np.linalg.norm(d, axis=1)[:, None]
    gap = np.linalg.norm(p[:, None, :3] - p[None, :, :3], axis=2) + np.eye(len(p)) - (p[:, None, 3] + p[None, :, 3])
    if gap.min() <= 0.0:
        raise SystemExit(f"start {k}: jitter {jitter_m} m makes spheres overlap; take a smaller one")
    return p


def copy_harness(peers: Path, work: Path, family: str, spheres: np.ndarray) -> None:
    """A copy of the peers' folder (without results) whose ``family`` starts from ``spheres`` (n, 4: x y z r, m)."""
    shutil.copytree(peers, work, ignore=shutil.ignore_patterns("results"))
    np.savetxt(work / "geom" / f"{family}_particles.txt", spheres, fmt="%.12e")
    lines = [f"create_atoms 1 single {x:.12e} {y:.12e} {z:.12e} units box\n" for x, y, z in spheres[:, :3]]
    head = f"# {len(spheres)} spheres (benchmarks/{Path(__file__).name})\n"
    (work / "geom" / f"{family}_particles.lig").write_text(head + "".join(lines))


def liggghts(peers: Path, start: np.ndarray, work: Path, case: str = "RC_f20", cycles: int = 10,
             contact: tuple[float, float] | None = None) -> dict:
    """The harness's ``case --cycles cycles`` in a copy of the peers' folder whose RC lattice is ``start``.

    ``contact = (restitution, friction)`` sets both the particle-particle and
    the particle-wall values in the copy (``liggghts/RC.in`` and ``cases.py``),
    rolling friction unchanged; ``None`` keeps the peers' 0.2 and 0.5.
    """
    copy_harness(peers, work, "RC", start)
    if contact is not None:
        set_rc_contact(work, *contact)
    tail = work / "liggghts" / "common_tail.lig"      # the final dump with the velocities too (columns after r)
    tail.write_text(tail.read_text().replace("final.dump id x y z radius\n", "final.dump id x y z radius vx vy vz\n"))
    subprocess.run([str(work / "run_peer.sh"), case, "liggghts", "--cycles", str(cycles)], check=True,
                   env={**os.environ, "PEERS_RESULTS": str(work / "results")}, stdout=subprocess.DEVNULL)
    s = json.loads((work / "results" / f"{case}_liggghts_c{cycles}" / "summary.json").read_text())
    w = s["W_per_cycle"]
    dump = (work / "results" / f"{case}_liggghts_c{cycles}" / "final.dump").read_text().split("ITEM: ATOMS")[1]
    final = np.array([[float(v) for v in line.split()[1:8]] for line in dump.splitlines()[1:] if line.strip()])
    # the run ends after whole cycles of u = A sin(w t): the container is back at rest position, moving at +A w
    p = s["params"]
    v_container = np.zeros(3)
    v_container[p["axis"]] = p["A"] * 2.0 * math.pi * p["f"]
    return {"last4_work_J": sum(w[-4:]) / len(w[-4:]), "work_per_cycle_J": w, "wall_s": s["wall_s"],
            "final_mean_azimuthal_speed_m_s": mean_azimuthal_speed(final[:, :3], final[:, 4:7] - v_container)}


def mean_azimuthal_speed(positions_m: np.ndarray, velocities_m_s: np.ndarray) -> float:
    """Mean velocity of the spheres around the ring's axis, relative to the container, m/s.

    ``positions_m`` from the axis (x through y = z = 0), ``velocities_m_s``
    relative to the container; positive counter-clockwise from +y towards +z.
    About 0 in a bed that only rattles, large in one that circulates around
    the annulus as a whole.
    """
    y, z = positions_m[:, 1], positions_m[:, 2]
    return float(np.mean((y * velocities_m_s[:, 2] - z * velocities_m_s[:, 1]) / np.hypot(y, z)))


def set_rc_contact(work: Path, restitution: float, friction: float) -> None:
    """Set RC's restitution and sliding friction (both pairs) in a copy of the peers' folder."""
    inp = work / "liggghts" / "RC.in"
    text = inp.read_text()
    for prop, value in (("coefficientRestitution", restitution), ("coefficientFriction", friction)):
        text, n = re.subn(rf"^(fix m\d all property/global {prop} peratomtypepair 2)( [0-9.eE+-]+){{4}}$",
                          rf"\g<1>{f' {value!r}' * 4}", text, flags=re.M)
        if n != 1:
            raise SystemExit(f"{inp}: no single {prop} line to set")
    inp.write_text(text)
    cases = work / "cases.py"
    text, n = re.subn(r'("RC": dict\(.*?)pp=\(0\.2, 0\.5, 0\.01\), pw=\(0\.2, 0\.5, 0\.01\)',
                      rf"\g<1>pp=({restitution!r}, {friction!r}, 0.01), pw=({restitution!r}, {friction!r}, 0.01)",
                      cases.read_text(), count=1, flags=re.S)
    if n != 1:
        raise SystemExit(f"{cases}: RC's contact values are not the expected (0.2, 0.5, 0.01)")
    cases.write_text(text)


def granudamp(name: str, start_file: Path, extra=()) -> dict:
    case = load_case(name, list(PEER_CASES["RC_f20"][1]) + ["filling.layout=file",
                                                            f"filling.positions_path={start_file}", *extra] + LATE)
    r = simulate(case)
    w = r.summary["work_per_cycle_J"]
    layers = [int(np.unique(s.positions_m[:, 0]).size) for s in r.snapshots]
    return {"last4_work_J": sum(w[-4:]) / 4, "work_per_cycle_J": w, "distinct_x_per_snapshot": layers}


def fine_mesh(peers: Path, work: Path, sections: int = 96, strips: int = 8) -> tuple[Path, Path, int]:
    """A copy of the peers' folder whose RC mesh is their finer one (``sections`` x ``strips``).

    The mesh is made by the harness's own ``gen_geometry.annulus_sector_tris``
    (the peers' README: 96 segments x 8 axial strips, 3456 triangles, the mesh
    of their ``results/finemesh`` runs); granudamp reads the same file with
    its winding made consistent (``trimesh.repair.fix_normals``), as
    ``ring_cable_mesh`` does for the coarse one.  Returns the copy, the
    path of granudamp's copy of the mesh and its number of triangles.
    """
    import importlib.util
    import sys

    import trimesh

    shutil.copytree(peers, work, ignore=shutil.ignore_patterns("results"))
    sys.path.insert(0, str(work))
    try:
        spec = importlib.util.spec_from_file_location("peers_gen_geometry", work / "gen_geometry.py")
        gen = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(gen)
        fam = gen.FAMILIES["RC"]
        tris = gen.annulus_sector_tris(fam["ri"], fam["ro"], fam["L"], 0.0, 2 * math.pi, nth=sections, nax=strips,
                                       nr=1, closed_sector=False)
        gen.write_stl(str(work / "geom" / "RC_container.stl"), tris, "RC")
    finally:
        sys.path.remove(str(work))
    mesh = trimesh.load(str(work / "geom" / "RC_container.stl"), process=True)
    trimesh.repair.fix_normals(mesh)
    ours = work / "RC_container_outward.stl"
    mesh.export(str(ours))
    return work, ours, len(tris)


def stats(v: list[float]) -> dict:
    a = np.asarray(v, float)
    return {"mean_J": float(a.mean()), "se_J": float(a.std(ddof=1) / math.sqrt(a.size)), "min_J": float(a.min()),
            "max_J": float(a.max())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--peers", default=PEERS, help="the peers' harness folder")
    ap.add_argument("--starts", type=int, default=8, help="moved starts besides the lattice")
    ap.add_argument("--jitter", type=float, default=1e-4, help="how far each sphere is moved, m")
    ap.add_argument("--out", default=str(HERE / "docs" / "data" / "mesh_rc_ensemble.json"))
    a = ap.parse_args()
    peers = Path(a.peers)
    lattice = np.loadtxt(peers / "geom" / "RC_particles.txt")
    shift = load_case("ring_cable_mesh").container.translate_m       # the case moves the peers' mesh by this
    codes = {"liggghts": None, "granudamp_mesh": "ring_cable_mesh", "granudamp_annulus": "ring_cable"}
    runs = []
    with tempfile.TemporaryDirectory(prefix="granudamp-rc-ensemble-") as tmp:
        for k in range(a.starts + 1):
            start = moved_start(lattice, k, a.jitter)
            ours = start.copy()
            ours[:, :3] += shift
            f = Path(tmp) / f"start_{k}.txt"
            np.savetxt(f, ours, fmt="%.17e")
            row = {"start": k, "moved_m": 0.0 if k == 0 else a.jitter}
            for code, name in codes.items():
                row[code] = liggghts(peers, start, Path(tmp) / f"peers_{k}") if name is None else granudamp(name, f)
            runs.append(row)
            print(k, {c: round(row[c]["last4_work_J"]) for c in codes}, flush=True)
        # the chaos in one number: moved copy 1 again, one coordinate changed in its last bit
        ours = moved_start(lattice, 1, a.jitter)
        ours[:, :3] += shift
        bumped = np.nextafter(ours[0, 0], np.inf)
        last_bit = {"start": 1, "sphere": 0, "x_change_m": float(bumped - ours[0, 0])}
        ours[0, 0] = bumped
        f = Path(tmp) / "start_1_last_bit.txt"
        np.savetxt(f, ours, fmt="%.17e")
        last_bit["granudamp_mesh"] = granudamp("ring_cable_mesh", f)
        print("last bit", round(last_bit["granudamp_mesh"]["last4_work_J"]), flush=True)
        # the lattice on the peers' finer mesh, in both codes
        work, ours, n_tris = fine_mesh(peers, Path(tmp) / "peers_fine")
        start = moved_start(lattice, 0, a.jitter)
        f = Path(tmp) / "start_0.txt"
        fine = {"mesh": "96 segments x 8 axial strips (the peers' finer mesh)",
                "triangles": n_tris,
                "liggghts": liggghts(work, start, Path(tmp) / "peers_fine_run"),
                "granudamp_mesh": granudamp("ring_cable_mesh", f, [f"container.path={ours}"])}
        print("fine mesh", {c: round(fine[c]["last4_work_J"]) for c in ("liggghts", "granudamp_mesh")}, flush=True)
    moved = [r for r in runs if r["start"]]
    summary = {c: stats([r[c]["last4_work_J"] for r in moved]) for c in codes}
    lig = summary["liggghts"]
    for c in ("granudamp_mesh", "granudamp_annulus"):
        s = summary[c]
        s["vs_liggghts"] = s["mean_J"] / lig["mean_J"] - 1.0
        s["vs_liggghts_se"] = math.hypot(s["se_J"] / lig["mean_J"], s["mean_J"] * lig["se_J"] / lig["mean_J"] ** 2)
    out = {"command": "NUMBA_NUM_THREADS=1 nice -n 10 python3 benchmarks/mesh_rc_ensemble.py"
                      + (f" --starts {a.starts}" if a.starts != 8 else "")
                      + (f" --jitter {a.jitter:g}" if a.jitter != 1e-4 else ""),
           "jitter_m": a.jitter, "protocol": "RC_f20 --cycles 10: 0.5 s settling, 1 warm-up + 9 counted cycles, "
                                             "late = mean work of the last 4", "runs": runs,
           "moved_starts": summary, "last_bit": last_bit, "fine_mesh_lattice": fine}
    write_text_atomic(Path(a.out), json.dumps(out, indent=1) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
