"""Where the time goes on a dense bed: the cost of a sphere-step without contacts and of one contact.

Builds the box bed of ``bench_threads.py`` (about ``--n`` R 5 mm steel
spheres, Hertz-Mindlin with sliding and rolling friction), settles it for
5 ms into a dense, fully contacting bed, counts its touching sphere-sphere
and sphere-wall contacts, and times ``--steps`` steps at rest on one
thread.  Then the same number of spheres, at rest on a lattice of spacing
3 R with gravity off (no contact, no list rebuild), is timed the same way.
The difference, over the contacts, is the cost of one touching contact
(the normal, tangential and rolling laws, their history row and the
ledger's trapezoids); the free run is the per-sphere cost (two half kicks,
the drift, the skin check, the wall distances, the list's distance tests).
Times are the process's CPU time (``time.process_time``), less sensitive
than wall time to other jobs on a shared machine.  Writes
``docs/data/contact_cost.json``; ``python3 docs/make_docs.py`` turns it into
a table of docs/performance.md.

    NUMBA_NUM_THREADS=1 python3 benchmarks/contact_cost.py [--n 1000] [--steps 20000]
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_speed import _commit, machine  # noqa: E402
from bench_threads import RADIUS_M, case_data  # noqa: E402


def _timed(model, st, steps: int, repeats: int) -> float:
    """Best of ``repeats`` CPU times of ``steps`` steps at rest, s."""
    from granudamp.sim import driver

    driver.advance(model, copy.deepcopy(st), 1, 50, moving=False)      # load the kernels
    best = float("inf")
    for _ in range(repeats):
        s = copy.deepcopy(st)
        t = time.process_time()
        driver.advance(model, s, 4, steps // 4, moving=False)
        best = min(best, time.process_time() - t)
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", type=Path, default=HERE.parent / "docs" / "data" / "contact_cost.json")
    a = ap.parse_args()
    from granudamp.case.build import build
    from granudamp.case.load import validate_case
    from granudamp.physics.contact.normal import H_EN
    from granudamp.sim import driver
    from granudamp.sim.state import State

    data = case_data(a.n, 0.005)
    bed = build(validate_case(data, HERE))
    st = State.initial(bed.model, bed.positions_m)
    driver.settle(bed.model, st, 0.005, 0.005, 1e-9)
    driver.advance(bed.model, st, 1, 100, moving=False)
    n = bed.model.n
    pairs = int(np.count_nonzero(st.nb_xi[:, H_EN]))
    walls = int(np.count_nonzero(st.wall_xi[:, H_EN]))
    t_bed = _timed(bed.model, st, a.steps, a.repeats)

    k = int(np.ceil(n ** (1 / 3)))
    pitch = 3 * RADIUS_M
    free_data = copy.deepcopy(data)
    free_data["container"]["size_m"] = [k * pitch + 2 * RADIUS_M] * 3
    free_data["simulation"]["gravity_m_s2"] = [0.0, 0.0, 0.0]
    free = build(validate_case(free_data, HERE))
    g = np.stack(np.meshgrid(*[np.arange(k)] * 3, indexing="ij"), -1).reshape(-1, 3)[:n]
    lo = -0.5 * np.array(free_data["container"]["size_m"])
    pos = lo + RADIUS_M + 0.5 * RADIUS_M + g * pitch
    sf = State.initial(free.model, pos)
    t_free = _timed(free.model, sf, a.steps, a.repeats)
    free_contacts = int(np.count_nonzero(sf.nb_xi[:, H_EN])) + int(np.count_nonzero(sf.wall_xi[:, H_EN]))

    ns_sphere_free = 1e9 * t_free / (n * a.steps)
    ns_sphere_bed = 1e9 * t_bed / (n * a.steps)
    contacts = pairs + walls
    ns_contact = 1e9 * (t_bed - t_free * bed.model.n / free.model.n) / (contacts * a.steps)
    out = {"machine": machine(), "commit": _commit(), "n": n, "steps": a.steps,
           "pairs_touching": pairs, "walls_touching": walls, "listed_pairs": int(st.nb_j.size),
           "contacts_per_sphere": contacts / n, "free_contacts": free_contacts,
           "bed_cpu_s": t_bed, "free_cpu_s": t_free, "ns_per_sphere_step_bed": ns_sphere_bed,
           "ns_per_sphere_step_free": ns_sphere_free, "ns_per_contact": ns_contact,
           "contact_share": 1.0 - ns_sphere_free / ns_sphere_bed}
    print(json.dumps(out, indent=1))
    a.json.write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
