"""Rebuild the seeds' studies section of docs/studies.md from the stored rows under docs/data/studies/.

``python3 docs/make_studies.py`` reads each embedded study's full-size rows
(``docs/data/studies/<study>/rows/*.parquet``, written by
``granudamp sweep <study> --out docs/data/studies/<study>``), judges each seed
claim of :data:`CLAIMS` against them (agree, differ, or untested where the
rows are missing or incomplete), and rewrites the text between the
``<!-- studies:scoreboard -->`` and ``<!-- studies:claims -->`` /
``<!-- studies:tables -->`` / ``<!-- studies:progress -->`` markers: the
scoreboard, one line per claim (what the seed shows, what granudamp gives,
the verdict and the reason where known), one table per study of its stored
points, and what is left of every embedded study with the planner's CPU
hours for it (:func:`granudamp.studies.design.points_left`).  The figures go to
``docs/figures/studies/<study>/`` (``granudamp.studies.plots.plot_study``).
``--check`` writes nothing and fails if the page is out of date;
``--data DIR --page FILE`` point it elsewhere (the tests).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent
DATA = ROOT / "data" / "studies"
PAGE = ROOT / "studies.md"
FIGURES = ROOT / "figures" / "studies"


@dataclass(frozen=True)
class Claim:
    """One seed claim: on study ``study``, ``metric`` along ``axis`` does ``kind``.

    ``kind``: ``"argmax"`` / ``"argmin"`` (the optimum is at the grid point nearest
    ``value``, or within ``value = (lo, hi)``; otherwise the text says how far that
    point is from the optimum),
    ``"rises"`` / ``"falls"`` (from the first to the last value, by more than ``tol``
    of the larger; the page gives the change as a percentage of the first value,
    or as a factor when it is 2 or more), ``"flat"`` (within ``tol``), ``"below"``
    (every value under ``value``).  With
    ``by``, the claim holds for each value of that axis (``at`` picks one).
    """

    study: str
    seed: str
    shows: str
    axis: str
    metric: str
    kind: str
    value: float | tuple | None = None
    tol: float = 0.1
    at: tuple | None = None      # (axis, value): judge only the points with this value
    reason: str = ""             # why they differ, where known


CLAIMS = [
    Claim("ring_amplitude_frequency", "thesis Fig. 2.8", "η is highest at small amplitude and high frequency",
          "motion.amplitude_m", "efficiency", "falls", at=("motion.frequency_hz", 20.0)),
    Claim("ring_amplitude_frequency", "thesis §2.3.1", "at 1 Hz η rises with the amplitude",
          "motion.amplitude_m", "efficiency", "rises", at=("motion.frequency_hz", 1.0)),
    Claim("ring_amplitude_frequency", "thesis §2.3.1", "at A = 50 mm the optimum frequency is 10 Hz",
          "motion.frequency_hz", "efficiency", "argmax", 10.0, at=("motion.amplitude_m", 0.05)),
    Claim("ring_amplitude_frequency", "thesis §2.3.1", "at A = 500 mm the optimum frequency is 1 Hz",
          "motion.frequency_hz", "efficiency", "argmax", 1.0, at=("motion.amplitude_m", 0.5)),
    Claim("ring_particle_count", "thesis §2.3.2", "at 5 Hz the optimal fill is 0.220 (60 spheres)",
          "filling.count", "efficiency", "argmax", 60, at=("motion.frequency_hz", 5.0)),
    Claim("ring_particle_count", "thesis §2.3.2", "at 2 Hz the optimal fill is 0.147 (40 spheres)",
          "filling.count", "efficiency", "argmax", 40, at=("motion.frequency_hz", 2.0)),
    Claim("ring_radius_constant_mass", "thesis §2.3.3", "η is highest at R = 10 mm",
          "radius_at_constant_mass", "efficiency", "argmax", 0.01, at=("motion.frequency_hz", 5.0)),
    Claim("ring_restitution", "thesis §2.3.4", "η falls as the restitution rises",
          "contact.particle_particle.restitution", "efficiency", "falls", at=("motion.frequency_hz", 5.0)),
    Claim("ring_friction", "thesis §2.3.5", "η rises with friction",
          "contact.particle_particle.friction", "efficiency", "rises", at=("motion.frequency_hz", 5.0)),
    Claim("pipe_clamp_fill_rate", "seed 003 §3.4.1", "the energy dissipated peaks at a fill rate of 80 %",
          "filling.fill_rate", "energy_per_cycle_J", "argmax", 0.8),
    Claim("pipe_clamp_size", "seed 003 §3.4.2", "larger spheres dissipate more",
          "particles.radius_m", "energy_per_cycle_J", "rises"),
    Claim("pipe_clamp_density", "seed 003 §3.4.3", "denser spheres dissipate more",
          "particles.material.density_kg_m3", "energy_per_cycle_J", "rises"),
    Claim("pipe_clamp_restitution", "seed 003 §3.4.4", "the energy falls as the restitution rises",
          "contact.particle_particle.restitution", "energy_per_cycle_J", "falls"),
    Claim("pipe_clamp_friction", "seed 003 §3.4.5", "the energy rises with friction",
          "contact.particle_particle.friction", "energy_per_cycle_J", "rises"),
    Claim("pipe_clamp_cavities", "seed 003 §3.4.6", "more cavities dissipate more",
          "container.n_cavities", "energy_per_cycle_J", "rises"),
    Claim("aircraft_amplitude_fill_rate", "seed 002 Figs. 6-7", "at A = 1 mm the optimal fill rate of 3 mm spheres "
          "is 90-100 % of the poured capacity", "filling.fill_rate", "energy_per_cycle_J", "argmax", (0.9, 1.0),
          at=("motion.amplitude_m", 0.001)),
    Claim("aircraft_amplitude_fill_rate", "seed 002 Fig. 7(b)", "the optimal fill rate falls as the amplitude grows",
          "motion.amplitude_m", "optimal_fill_rate", "falls"),
    Claim("aircraft_fill_rate_size", "seed 002 Fig. 6", "at A = 1 mm the optimal fill rate of 2 mm spheres is "
          "75-97 %", "filling.fill_rate", "energy_per_cycle_J", "argmax", (0.75, 0.97),
          at=("particles.radius_m", 0.001)),
    Claim("shaft_rotation", "seed 004 Table 4", "the damping peaks at 90 rpm",
          "motion.rotation_rpm", "energy_per_cycle_J", "argmax", 90.0),
    Claim("shaft_mass_ratio", "seed 004 Table 4", "the damping rises with the mass ratio",
          "filling.mass_ratio", "energy_per_cycle_J", "rises"),
    Claim("shaft_amplitude", "seed 004 Table 4", "the damping rises with the amplitude",
          "motion.amplitude_m", "energy_per_cycle_J", "rises"),
    Claim("cable_fill_ratio", "seed 001 Fig. 7(a)", "the normalized response falls with the fill ratio",
          "filling.count", "normalized_response", "falls"),
    Claim("cable_restitution_friction", "seed 001 Fig. 7(c)", "the response is lowest (best damping) at a "
          "restitution of 0.8 (μ 0.5)", "contact.particle_particle.restitution", "normalized_response", "argmin", 0.8,
          at=("contact.particle_particle.friction", 0.5)),
    Claim("cable_restitution_friction", "seed 001 Fig. 7(d)", "the response is lowest at friction 0 (0.68-0.84 over "
          "0-1; mean over e here)", "contact.particle_particle.friction", "normalized_response", "argmin", 0.0),
    Claim("cable_radius_ratio", "seed 001 Fig. 7(b)", "smaller spheres at the same fill damp more (0.70 to 0.73 "
          "from λ 0.727 to 0.909)", "radius_at_constant_mass", "normalized_response", "rises", tol=0.02),
    Claim("cable_amplitude", "seed 001 Fig. 5(b)", "the normalized response hardly changes from 50 to 500 mm",
          "load.amplitude", "normalized_response", "flat", tol=0.15),
    Claim("cable_frequency", "seed 001 Fig. 5(a)", "the response falls as the frequency rises",
          "load.frequency_hz", "normalized_response", "falls"),
    Claim("cable_frequency", "seed 001 conclusion 1", "the damper halves the response (RMS acceleration); "
          "judged at 20 Hz, 100 mm: below 0.55", "load.frequency_hz", "normalized_response", "below", 0.55,
          at=("load.frequency_hz", 20.0)),
    Claim("cable_time_1hz", "seed 001 Fig. 4", "at 1 Hz the response falls below 0.7 after 1 s (0.40 at 4.2 s); "
          "whole run here, both tensions", "structure.tension_n", "normalized_response", "below", 0.7,
          reason="at 1 Hz the midspan accelerates at about 1 g: the spheres barely lift off (docs/coupling.md)"),
]


def read_study(folder: Path):
    """The ok rows of a stored study (pandas DataFrame) and its study.json, or (None, None)."""
    import pandas as pd

    meta_path = folder / "study.json"
    rows = sorted((folder / "rows").glob("*.parquet")) if (folder / "rows").is_dir() else []
    if not meta_path.exists() or not rows:
        return None, None
    df = pd.concat([pd.read_parquet(p) for p in rows], ignore_index=True).sort_values("index")
    return df, json.loads(meta_path.read_text())


def _fmt(v) -> str:
    if v is None or v != v:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _optimal_fill_rate(ok):
    """Per amplitude, the fill rate of the largest energy per cycle (seed 002 Fig. 7(b))."""
    best = ok.loc[ok.groupby("motion.amplitude_m")["energy_per_cycle_J"].idxmax()]
    return best.assign(optimal_fill_rate=best["filling.fill_rate"])


#: Metrics derived from a study's rows (one row per value of the claim's axis).
DERIVED = {"optimal_fill_rate": _optimal_fill_rate}


def _change_text(lo: float, hi: float) -> str:
    """From ``lo`` to ``hi`` as a reader counts it: a percentage of ``lo``, or the factor when it is 2 or more."""
    if lo == 0 or lo * hi < 0:
        return f"{_fmt(hi - lo)} in all"
    r = hi / lo
    return f"x{r:.3g}" if r >= 2.0 or r <= 0.5 else f"{100 * (r - 1):+.0f} %"


def judge(claim: Claim, df, meta) -> tuple[str, str]:
    """(verdict, what granudamp gives) for one claim; untested when its points are not all stored ok."""
    if df is None:
        return "untested", "no full-size rows stored"
    sel = df
    if claim.at is not None:
        if claim.at[0] not in df:
            return "untested", f"no axis {claim.at[0]}"
        sel = df[(df[claim.at[0]] - claim.at[1]).abs() < 1e-12]
    n_points = meta["n_points"]
    if len(df) < n_points:
        return "untested", f"{len(df)} of {n_points} points stored"
    ok = sel[sel["status"] == "ok"] if "status" in sel else sel
    if claim.metric in DERIVED and len(ok):
        ok = DERIVED[claim.metric](ok)
    if claim.metric not in ok or len(ok) < (1 if claim.kind == "below" else 2) or ok[claim.metric].isna().any():
        return "untested", f"{len(ok)} ok point(s) with {claim.metric}"
    g = ok.groupby(claim.axis)[claim.metric].mean().sort_index()
    xs, ys = list(g.index), list(g.values)
    steady = ""
    if "steady" in ok:
        steady = f"; {int(ok['steady'].fillna(False).astype(bool).sum())} of {len(ok)} steady"
    if claim.kind in ("argmax", "argmin"):
        extreme = max(ys) if claim.kind == "argmax" else min(ys)
        best = xs[ys.index(extreme)]
        lo, hi = claim.value if isinstance(claim.value, tuple) else (claim.value, claim.value)
        inside = [k for k in range(len(xs)) if lo <= xs[k] <= hi] or \
            [min(range(len(xs)), key=lambda k: abs(xs[k] - 0.5 * (lo + hi)))]
        near = max(inside, key=lambda k: ys[k]) if claim.kind == "argmax" else min(inside, key=lambda k: ys[k])
        gap = abs(ys[near] - extreme) / max(abs(extreme), 1e-300)
        text = f"optimum at {_fmt(best)} ({_fmt(extreme)})"
        if xs[near] != best:
            text += f"; {100 * gap:.0f} % {'below' if claim.kind == 'argmax' else 'above'} it at {_fmt(xs[near])}"
        return ("agree" if xs[near] == best else "differ"), text + steady
    if claim.kind == "below":
        text = ", ".join(f"{_fmt(y)} at {_fmt(x)}" for x, y in zip(xs, ys)) + steady
        return ("agree" if max(ys) < claim.value else "differ"), text
    lo, hi = ys[0], ys[-1]
    change = (hi - lo) / max(abs(lo), abs(hi), 1e-300)      # the verdict's measure: of the larger end
    text = f"{_fmt(lo)} at {_fmt(xs[0])} to {_fmt(hi)} at {_fmt(xs[-1])} ({_change_text(lo, hi)}){steady}"
    if claim.kind == "rises":
        return ("agree" if change > claim.tol else "differ"), text
    if claim.kind == "falls":
        return ("agree" if change < -claim.tol else "differ"), text
    return ("agree" if abs(change) <= claim.tol else "differ"), text


def claims_section(data: Path) -> tuple[str, str]:
    """(scoreboard, claims table) as Markdown."""
    cache, lines, count = {}, [], {"agree": 0, "differ": 0, "untested": 0}
    lines += ["| study | seed | the seed shows | granudamp gives (full size) | verdict | reason, where known |",
              "|---|---|---|---|---|---|"]
    for c in CLAIMS:
        if c.study not in cache:
            cache[c.study] = read_study(data / c.study)
        verdict, gives = judge(c, *cache[c.study])
        count[verdict] += 1
        reason = c.reason if verdict == "differ" else ""
        lines.append(f"| `{c.study}` | {c.seed} | {c.shows} | {gives} | **{verdict}** | {reason} |")
    board = (f"**Scoreboard: {count['agree']} of the seeds' {len(CLAIMS)} claims agree, {count['differ']} differ, "
             f"{count['untested']} untested** (judged at full size from the rows in `docs/data/studies/`).")
    return board, "\n".join(lines)


def tables_section(data: Path, figures: Path | None, page_dir: Path = ROOT, draw: bool = True) -> str:
    """One table per stored study: its points, the metrics, steadiness; figures drawn beside."""
    out = []
    for folder in sorted(p for p in data.iterdir() if p.is_dir()) if data.is_dir() else []:
        df, meta = read_study(folder)
        if df is None:
            continue
        axes, metrics = meta["axes"], [m for m in meta["metrics"] if m in df]
        cols = axes + metrics + [c for c in ("steady", "cycles_counted", "n_particles") if c in df] + ["status"]
        out += [f"### `{meta['study']}` ({meta.get('reference', '')}): {len(df)} of {meta['n_points']} points",
                "", "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for _, r in df.iterrows():
            out.append("| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |")
        out.append("")
        if figures is not None:
            if draw:
                from granudamp.studies.plots import plot_study

                for old in (figures / folder.name).glob("*.png"):    # figures of an earlier grid go
                    old.unlink()
                for p in plot_study(folder):        # drawn into <folder>/figures/, moved beside the page
                    target = figures / folder.name / p.name
                    target.parent.mkdir(parents=True, exist_ok=True)
                    p.replace(target)
                with contextlib.suppress(OSError):
                    (folder / "figures").rmdir()
            for target in sorted((figures / folder.name).glob("*.png")):
                out.append(f"![{target.stem}]({Path(os.path.relpath(target, page_dir)).as_posix()})")
            out.append("")
    if not out:
        return "No full-size study rows are stored yet."
    return "\n".join(out).rstrip()


def progress_section(data: Path) -> str:
    """Every embedded study: points in its full grid, stored, left, and the planner's CPU hours for the rest."""
    from granudamp.studies.design import embedded_studies, load_study, points_left

    out = ["| study | seed | points (full grid) | stored | left | CPU hours left (planner) |",
           "|---|---|---|---|---|---|"]
    total_left, total_cpu = 0, 0.0
    for name in sorted(embedded_studies()):
        study = load_study(name)
        n = len(study.points())
        todo, cpu = points_left(study, data / name)
        total_left += len(todo)
        total_cpu += cpu
        out.append(f"| `{name}` | {study.spec.reference} | {n} | {n - len(todo)} | {len(todo)} "
                   f"| {cpu / 3600:.2g} |" if todo else f"| `{name}` | {study.spec.reference} | {n} | {n} | 0 | – |")
    out.append(f"| **all** | | | | **{total_left}** | **{total_cpu / 3600:.3g}** |")
    return "\n".join(out)


MARK = re.compile(r"(<!-- studies:(?P<name>[a-z]+) -->\n)(?P<body>.*?)(<!-- /studies:(?P=name) -->)", re.S)


def render(text: str, data: Path, figures: Path | None, page_dir: Path = ROOT, draw: bool = True) -> str:
    board, claims = claims_section(data)
    parts = {"scoreboard": board, "claims": claims, "tables": None, "progress": progress_section(data)}

    def sub(m):
        name = m.group("name")
        if name not in parts:
            raise SystemExit(f"make_studies: unknown section {name!r}")
        body = parts[name] if parts[name] is not None else tables_section(data, figures, page_dir, draw)
        return m.group(1) + body.rstrip() + "\n" + m.group(4)
    return MARK.sub(sub, text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="fail if the page is out of date; write nothing")
    ap.add_argument("--data", type=Path, default=DATA, help="stored studies (default docs/data/studies)")
    ap.add_argument("--page", type=Path, default=PAGE, help="page to rewrite (default docs/studies.md)")
    ap.add_argument("--figures", type=Path, default=FIGURES, help="figures folder (default docs/figures/studies)")
    a = ap.parse_args(argv)
    text = a.page.read_text()
    new = render(text, a.data, a.figures, a.page.resolve().parent, draw=not a.check)
    if a.check:
        if new != text:
            print(f"make_studies: out of date: {a.page.name} (run python3 docs/make_studies.py)", file=sys.stderr)
            return 1
        return 0
    if new != text:
        a.page.write_text(new)
    print(f"make_studies: {a.page.name} {'rewritten' if new != text else 'up to date'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
