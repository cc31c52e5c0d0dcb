"""Damper-level checks: the energy balance and the time-step convergence on the embedded cases.

Every case runs at dt and dt/2 (full mode: also dt/4 where cheap) from one
settled bed per filling seed, and the change of the mean energy per cycle is
judged against its standard error (:mod:`.convergence`, where the criterion
is stated).  Quick mode runs three short cases with one seed; full mode runs
every embedded case with enough counted cycles, and an ensemble of filling
seeds where the fill is random; its jobs (one per case and seed) can run in
several processes.
"""

from __future__ import annotations

import time

import numpy as np

from .checks import Check, Problem
from .convergence import Z, judge, step_stats

QUICK_DAMPERS = {
    # label: (embedded case, overrides, seeds, refinements), each run in seconds
    # FT counts its first two cycles from the settled grid (no warm-up): at 1 Hz and dt 2.2 us each
    # cycle is 4.6e5 steps, the longest job of the quick suite, and the check is on dt, not on steadiness
    "FT (A 0.1 m, 1 Hz)": ("floor_tile", ["simulation.warmup_cycles=0", "simulation.counted_cycles=2"],
                           (1,), (1, 2)),
    "RC (20 Hz)": ("ring_cable", ["motion.frequency_hz=20", "simulation.warmup_cycles=2",
                                  "simulation.counted_cycles=4", "filling.settle_min_s=0.1",
                                  "filling.settle_max_s=0.2"], (1,), (1, 2)),
    "PP (one cavity, 305 spheres)": ("pipe_clamp", ["filling.full_count=",
                                                    "filling.count=305", "filling.cavities=[2]",
                                                    "filling.settle_min_s=0.03", "filling.settle_max_s=0.03",
                                                    "simulation.counted_cycles=4"], (1,), (1, 2)),
}
# Full mode: the embedded cases at their default steps, with the warm-up their measured transients
# need (FT's grid start disorders over ~8 cycles, +7 %; AP's bed takes ~20 cycles at 400 Hz to reach
# its level, 0.32 -> 0.70 J; SH ~4; PP and RC as their defaults) and the counted cycles and seeds
# their cycle-to-cycle spread calls for (FT 1 %, RC 3 %, SH 3 %, PP 5 %); dt/4 where cheap (RC).
FULL_DAMPERS = {
    "FT": ("floor_tile", ["simulation.warmup_cycles=8", "simulation.counted_cycles=8"], (1,), (1, 2)),
    "RC": ("ring_cable", ["simulation.warmup_cycles=6", "simulation.counted_cycles=10"], (1, 2, 3), (1, 2, 4)),
    "PP": ("pipe_clamp", ["simulation.warmup_cycles=1", "simulation.counted_cycles=4"], (1, 2), (1, 2)),
    "AP": ("aircraft_pipe_clamp", ["simulation.warmup_cycles=20", "simulation.counted_cycles=6"], (1,), (1, 2)),
    "SH": ("shaft", ["simulation.warmup_cycles=4", "simulation.counted_cycles=6"], (1, 2), (1, 2)),
}
TOLERANCE = 0.02      # of the energy per cycle, for the change from dt to dt/2


def series_job(job) -> list[dict]:
    """One case and seed at every refinement (module level: runs in a worker process)."""
    from ..case.load import load_case
    from ..engine import simulate_dt_series

    name, overrides, seed, refinements = job
    case = load_case(name, list(overrides) + [f"filling.seed={seed}"])
    out = []
    for k, r in zip(refinements, simulate_dt_series(case, refinements)):
        s = r.summary
        out.append({"k": k, "dt_s": s["dt_s"], "dissipated_J": s["dissipated_per_cycle_J"],
                    "work_J": s["work_per_cycle_J"], "residual": s["energy_balance_residual"],
                    "loop_s": s["loop_wall_s"]})
    return out


def _series_label(j) -> str:
    return f"{j[0]} seed {j[2]}: dt / {', '.join(str(k) for k in j[3])}"


def run_jobs(jobs: list, workers: int = 1, progress=None, fn=series_job, label=_series_label) -> list:
    """Run ``fn`` (module level) over ``jobs`` in order (``workers > 1``: in that many processes).

    ``label(job)`` is the line given to ``progress`` as each job ends.
    """
    if workers <= 1:
        out = []
        for j in jobs:
            out.append(fn(j))
            if progress:
                progress(label(j))
        return out
    from concurrent.futures import ProcessPoolExecutor

    from ..core.interrupt import die_with_parent

    with ProcessPoolExecutor(max_workers=workers, initializer=die_with_parent) as ex:   # none outlives a kill -9
        # the last cases are the slow ones: submit them first, return in order
        futures = {i: ex.submit(fn, jobs[i]) for i in reversed(range(len(jobs)))}
        out = []
        for i, j in enumerate(jobs):
            out.append(futures[i].result())
            if progress:
                progress(label(j))
        return out


def damper_closure(quick: bool = True, progress=None, workers: int = 1) -> Problem:
    """Energy balance residual and the time-step convergence of the energy per cycle on damper cases."""
    t0 = time.perf_counter()
    cases = QUICK_DAMPERS if quick else FULL_DAMPERS
    p = Problem("damper_closure", "Dampers: energy balance and time-step convergence",
                xlabel="case", ylabel="energy per cycle / its value at dt",
                note=(f"Each case runs at dt and dt/2{'' if quick else ' (and dt/4 where cheap)'} from one settled "
                      "bed per filling seed.  Residual: |work in - delta mechanical - dissipated| / dissipated "
                      "over the counted cycles, at most 0.5 % at every step and seed.  Time step: the mean "
                      "energy per cycle E over every seed's counted cycles, its standard error SE (per seed "
                      "from its cycles with the lag-1 autocorrelation, seeds independent; with three seeds or "
                      "more at least the spread of the seed means); the step passes unless the change from "
                      f"dt to dt/2 exceeds {100 * TOLERANCE:g} % of E by more than {Z:g} SE of the change, "
                      f"|E(dt/2) - E(dt)| <= {100 * TOLERANCE:g} % E + {Z:g} SE: it fails where the data show a "
                      "larger time-step effect.  The SE is reported beside it: an effect smaller than about "
                      f"{Z:g} SE is within the noise of the run.  With three steps the observed order "
                      "p = log2(|E1 - E2| / |E2 - E4|) and its SE are given, or 'not resolved' when a "
                      "difference is within 2 SE; the dt -> 0 value is Richardson's with the resolved order, "
                      "else with p = 1."))
    jobs = [(name, tuple(ov), seed, tuple(refs)) for name, ov, seeds, refs in cases.values() for seed in seeds]
    # Fewer jobs than twice the workers leave processes idle behind the longest series: then each
    # step is its own job.  Each settles the same bed at the case's own step (simulate_dt_series),
    # so the numbers are bitwise those of the series; the settling is paid once per step instead.
    split = workers > 1 and len(jobs) < 2 * workers
    if split:
        jobs = [(name, ov, seed, (k,)) for name, ov, seed, refs in jobs for k in refs]
    results = iter(run_jobs(jobs, workers, progress))
    labels, rel = [], []
    for label, (_name, _ov, seeds, refs) in cases.items():
        runs = [[next(results)[0] for _ in refs] if split else next(results) for _ in seeds]
        steps = []
        for i, k in enumerate(refs):
            per_seed = [r[i]["dissipated_J"] for r in runs]
            steps.append(step_stats(runs[0][i]["dt_s"], per_seed, [r[i]["residual"] for r in runs]))
            p.checks.append(Check(p.name, f"{label}: balance residual at dt/{k}" if k > 1 else
                                  f"{label}: balance residual", 0.0, steps[-1].max_residual, 0.005,
                                  absolute=True))
        v = judge(steps, TOLERANCE)
        a, b = steps[0], steps[1]
        allowed = TOLERANCE + Z * v.difference_se_J / abs(b.mean_J) if b.mean_J else TOLERANCE
        p.checks.append(Check(p.name, f"{label}: energy per cycle, dt/2 vs dt (J)", a.mean_J, b.mean_J,
                              allowed, note=f"{b.cycles} cycles x {b.seeds} seed(s); SE of the change "
                              f"{100 * v.difference_se_J / abs(b.mean_J):.2g} %, SE at dt "
                              f"{100 * a.se_J / abs(a.mean_J):.2g} %"))
        if len(steps) >= 3:
            c = steps[2]
            p.checks.append(Check(p.name, f"{label}: energy per cycle at dt/4 (J)", b.mean_J, c.mean_J, None,
                                  note=f"SE {100 * c.se_J / abs(c.mean_J):.2g} %"))
            p.checks.append(Check(p.name, f"{label}: observed order", float("nan"), v.order, None,
                                  note=(f"SE {v.order_se:.2g}" if v.order_resolved else
                                        "not resolved: a difference is within 2 SE")))
        p.checks.append(Check(p.name, f"{label}: dt -> 0 estimate (Richardson, p = {v.extrapolation_order:.2g}) "
                              "(J)", a.mean_J, v.extrapolated_J, None))
        labels.append(label)
        rel.append([s.mean_J / a.mean_J for s in steps])
        p.data[label] = {
            "case": _name, "overrides": list(_ov), "seeds": list(seeds), "refinements": list(refs),
            "steps": [{"dt_s": s.dt_s, "mean_J": s.mean_J, "se_J": s.se_J, "cycles": s.cycles,
                       "max_residual": s.max_residual} for s in steps],
            "difference_J": v.difference_J, "difference_se_J": v.difference_se_J, "allowed": allowed,
            "passed": v.passed, "order": v.order, "order_se": v.order_se, "order_resolved": v.order_resolved,
            "extrapolated_J": v.extrapolated_J, "extrapolation_order": v.extrapolation_order,
            "loop_s": [sum(r[i]["loop_s"] for r in runs) for i in range(len(refs))],
            "per_seed_cycles_J": [[r[i]["dissipated_J"] for r in runs] for i in range(len(refs))]}
    x = np.arange(len(labels))
    for i, tag in enumerate(("dt", "dt / 2", "dt / 4")):
        ys = np.array([r[i] if len(r) > i else np.nan for r in rel])
        if np.isfinite(ys).any():
            p.curves.append((tag, x, ys, "os^"[i]))
    p.xlabel = "; ".join(f"{i}: {lab}" for i, lab in enumerate(labels))
    p.seconds = time.perf_counter() - t0
    return p
