"""The report of a study folder (``granudamp sweep``): the design, the optimum, figures, the table, failures."""

from __future__ import annotations

import math
from pathlib import Path

from .. import __version__
from ..analysis import registry
from ..studies.plots import label, plot_study
from ..studies.table import read_results
from .html import fmt, image_uri, read_json, render

#: columns of the results table, after the study's axes and metrics, when present (registered metrics)
TABLE_COLUMNS = ["energy_per_cycle_J", "energy_per_cycle_std_J", "efficiency", "collision_share",
                 "dimensionless_acceleration", "energy_balance_residual", "steady_reached", "settled",
                 "n_particles", "fill_ratio", "wall_s"]


def _value(v):
    """A table value as plain Python (numpy scalars unwrapped, NaN as None)."""
    if hasattr(v, "item"):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _sorted(values) -> list:
    try:
        return sorted(values)
    except TypeError:   # mixed kinds: as text
        return sorted(values, key=str)


def _optima(df, axes: list, metrics: list) -> tuple[list[dict], list[str]]:
    """The best finished row of each metric with a better direction, and the labels of those without one."""
    ok = df[df["status"] == "ok"] if "status" in df else df
    out, unranked = [], []
    for m in metrics:
        if m not in ok or not ok[m].notna().any():
            continue
        j = registry.best_index(ok[m].to_numpy(), m)
        if j is None:
            unranked.append(label(m))
            continue
        best = ok.index[j]
        out.append({"metric": label(m), "key": m, "sense": registry.sense(m),
                    "value": fmt(_value(ok.loc[best, m]), 4),
                    "at": ", ".join(f"{label(a)} = {fmt(_value(ok.loc[best, a]), 4)}" for a in axes if a in ok),
                    "row": str(ok.loc[best, "key"]) if "key" in ok else ""})
    return out, unranked


#: the figures the commands built on a study write beside its rows (``characterize``, ``soften``), shown first
COMMAND_FIGURES = {"apparent_mass.png": "the apparent-mass map: M′/M_p and M″/M_p against Γ at each frequency",
                   "soften.png": "the soften check: energy per cycle and collision share at each scale"}


def study_page(folder) -> str:
    """The HTML report of a study results folder."""
    folder = Path(folder)
    meta = read_json(folder / "study.json")
    df = read_results(folder)
    axes = [a for a in meta.get("axes", []) if a in df.columns]
    metrics = [m for m in (meta.get("metrics") or ["energy_per_cycle_J"]) if m in df.columns]
    n_ok = int((df["status"] == "ok").sum()) if len(df) else 0
    failed = df[df["status"] != "ok"] if len(df) else df
    figs_dir = folder / "figures"
    pngs = sorted(figs_dir.glob("*.png")) if figs_dir.is_dir() else []
    if not pngs and n_ok:
        pngs = plot_study(folder)
    figures = [(caption, image_uri(folder / name)) for name, caption in COMMAND_FIGURES.items()
               if (folder / name).is_file()]
    figures += [(p.stem.replace("_", " "), image_uri(p)) for p in pngs]
    optima, unranked = _optima(df, axes, metrics)
    best_keys = {o["row"] for o in optima}
    cols = list(dict.fromkeys(axes + metrics + [c for c in TABLE_COLUMNS if c in df.columns]))
    rows = []
    for _, r in df.iterrows():
        cells = [(_value(r[c]), fmt(_value(r[c]), 4)) for c in cols]
        rows.append({"key": r.get("key", ""), "index": _value(r.get("index")), "status": r.get("status", ""),
                     "cells": cells, "best": r.get("key", "") in best_keys})
    fails = [{"key": r.get("key", ""), "params": ", ".join(f"{label(a)} = {fmt(_value(r[a]), 4)}" for a in axes),
              "error": r.get("error", ""), "traceback": r.get("traceback", "") or ""}
             for _, r in failed.iterrows()]
    name = meta.get("study", folder.name) + (" (quick)" if meta.get("quick") else "")
    sections = [("design", "Design"), ("optimum", "Optimum"), ("figures", "Figures"), ("table", "Results")]
    sections += [("failed", f"Failed ({len(fails)})")] if fails else []
    return render("study", title=f"granudamp study: {name}", version=__version__, folder=str(folder),
                  subtitle=meta.get("description", ""), sections=sections, meta=meta,
                  axes=[(a, label(a), _sorted({_value(v) for v in df[a].dropna()})) for a in axes],
                  metrics=[(m, label(m)) for m in metrics], n_ok=n_ok, n_points=len(df), optima=optima,
                  unranked=unranked, figures=figures, columns=[(c, label(c)) for c in cols],
                  rows=rows, fails=fails)
