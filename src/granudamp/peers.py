"""Side-by-side runs with LIGGGHTS 3.8 and YADE 2023 on the reference cases.

The peers' harness (``peers/`` in the checkout, a copy of ``shared/peers``)
runs each code on FT at three amplitudes, RC at 5 and 20 Hz and PP (one
cavity), with the same materials, time step and protocol (settle, then one
warm-up and three counted cycles), and writes ``summary.json`` per run.
:func:`compare` runs the same cases in granudamp and returns a Markdown table
of energy per cycle and wall time from each code.  A peer that is not
installed is skipped with a notice.

Known differences of the set-ups (not tuned away): the peers' containers are
triangle meshes (RC a 48-gon, PP 3-degree segments) where granudamp's walls
are exact cylinders; the initial positions differ (granudamp fills by its own
rules); YADE uses R* = R/2 at plane walls and a different rolling law; see
``peers/README.md``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from .case import load_case
from .engine import simulate


class PeerError(RuntimeError):
    """The harness could not be found or run."""


# case name -> (embedded case, overrides); dt, protocol and excitation as the harness
PEER_CASES = {
    "FT_A0.001": ("floor_tile", ["motion.amplitude_m=0.001", "simulation.dt_s=2.1687e-06"]),
    "FT_A0.01": ("floor_tile", ["motion.amplitude_m=0.01", "simulation.dt_s=2.1687e-06"]),
    "FT_A0.1": ("floor_tile", ["motion.amplitude_m=0.1", "simulation.dt_s=2.1687e-06"]),
    "RC_f5": ("ring_cable", ["motion.frequency_hz=5", "simulation.dt_s=4.3290e-06",
                             "filling.settle_min_s=0.5", "filling.settle_max_s=0.5"]),
    "RC_f20": ("ring_cable", ["motion.frequency_hz=20", "simulation.dt_s=4.3103e-06",
                              "filling.settle_min_s=0.5", "filling.settle_max_s=0.5"]),
    "PP": ("pipe_clamp", ["container.radial_wall_m=0.0", "filling.fill_rate=", "filling.full_count=",
                          "filling.count=305", "filling.cavities=[2]", "simulation.dt_s=2.1668e-07"]),
}
PROTOCOL = ["simulation.warmup_cycles=1", "simulation.counted_cycles=3"]
FT_SETTLE = ["filling.settle_min_s=0.1", "filling.settle_max_s=0.1"]


def find_harness(peers_dir: Path | None = None) -> Path:
    """The harness folder: the given one, ``peers/`` of the checkout, or ``../shared/peers``."""
    here = Path(__file__).resolve().parents[2]
    for cand in ([Path(peers_dir)] if peers_dir else []) + [here / "peers", Path.cwd() / "peers",
                                                             here.parent / "shared" / "peers"]:
        if (cand / "run.py").exists():
            return cand
    raise PeerError("--peers: the peers' harness (run.py) was not found; pass --peers-dir")


def granudamp_case(name: str):
    """The granudamp case matching a harness case."""
    base, extra = PEER_CASES[name]
    settle = FT_SETTLE if base == "floor_tile" else (["filling.settle_min_s=0.1", "filling.settle_max_s=0.1"]
                                                    if base == "pipe_clamp" else [])
    return load_case(base, extra + settle + PROTOCOL)


def run_peer(harness: Path, case: str, code: str, results: Path, timeout_s: int = 1800) -> dict | None:
    """Run one case in one peer code through the harness; its summary, or None if not installed."""
    exe = {"liggghts": "/usr/bin/liggghts", "yade": "/usr/bin/yade"}[code]
    if not (Path(exe).exists() or shutil.which(code)):
        return None
    env = dict(os.environ, PEERS_RESULTS=str(results), OMP_NUM_THREADS="1")
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, str(harness / "run.py"), case, code, "--timeout", str(timeout_s)],
                          env=env, capture_output=True, text=True, cwd=harness)
    wall = time.perf_counter() - t0
    summary = results / f"{case}_{code}" / "summary.json"
    if proc.returncode != 0 or not summary.exists():
        return {"status": f"failed (exit {proc.returncode})", "wall_s": wall}
    data = json.loads(summary.read_text())
    data.setdefault("wall_s", wall)
    data["status"] = "ok" if data.get("rc", 0) == 0 and "E_per_cycle" in data else f"failed (rc {data.get('rc')})"
    return data


def compare(peers_dir: Path | None, work: Path, progress=None, cases=None) -> str:
    """Run every reference case in granudamp, LIGGGHTS and YADE; a Markdown table."""
    harness = find_harness(peers_dir)
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    rows = []
    for name in cases or PEER_CASES:
        t0 = time.perf_counter()
        g = simulate(granudamp_case(name)).summary
        g_wall = time.perf_counter() - t0
        w_g = sum(g["work_per_cycle_J"]) / len(g["work_per_cycle_J"])
        row = {"case": name, "granudamp_J": w_g, "granudamp_dissipated_J": g["energy_per_cycle_J"],
               "granudamp_wall_s": g_wall}
        if progress:
            progress(f"peers: {name} granudamp")
        for code in ("liggghts", "yade"):
            s = run_peer(harness, name, code, work)
            row[f"{code}_J"] = s.get("E_per_cycle") if s else None
            row[f"{code}_wall_s"] = s.get("wall_s") if s else None
            row[f"{code}_status"] = "not installed" if s is None else s.get("status", "ok")
            if progress:
                progress(f"peers: {name} {code}: {row[f'{code}_status']}")
        rows.append(row)
    (work / "peers.json").write_text(json.dumps(rows, indent=2) + "\n")
    return table_md(rows)


def table_md(rows: list[dict]) -> str:
    """The side-by-side table (work done by the container per counted cycle)."""
    def f(x, fmt="{:.4g}"):
        return "-" if x is None else fmt.format(x)

    lines = ["## Peers side by side", "",
             "Energy per cycle = work done by the container per counted cycle (1 warm-up + 3 counted), "
             "same materials and time step; wall time of the whole run, one core each.", "",
             "| case | granudamp (J) | LIGGGHTS (J) | diff | YADE (J) | diff | wall granudamp (s) | "
             "wall LIGGGHTS (s) | wall YADE (s) | speed vs LIGGGHTS |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        def diff(code):
            p = r.get(f"{code}_J")
            return "-" if not p else f"{100 * (r['granudamp_J'] - p) / p:+.1f} %"
        lw = r.get("liggghts_wall_s")
        speed = f"{lw / r['granudamp_wall_s']:.2f}x" if lw else "-"
        notes = [f"{c}: {r[c + '_status']}" for c in ("liggghts", "yade") if r.get(c + "_status") not in ("ok", None)]
        lines.append(f"| {r['case']} | {f(r['granudamp_J'])} | {f(r.get('liggghts_J'))} | {diff('liggghts')} | "
                     f"{f(r.get('yade_J'))} | {diff('yade')} | {f(r['granudamp_wall_s'], '{:.1f}')} | "
                     f"{f(lw, '{:.1f}')} | {f(r.get('yade_wall_s'), '{:.1f}')} | {speed}"
                     + (f" ({'; '.join(notes)})" if notes else "") + " |")
    return "\n".join(lines)
