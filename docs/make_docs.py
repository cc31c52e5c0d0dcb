"""Rebuild the tables of docs/*.md that come from runs or from the embedded files.

    python3 docs/make_docs.py                       # rewrite the tables from docs/data/
    python3 docs/make_docs.py --check               # exit 1 if a page is out of date (the tests run this)
    python3 docs/make_docs.py --peers validation/peers.json   # store a new peers comparison first

A table lives between ``<!-- table:NAME -->`` and ``<!-- /table:NAME -->`` in a
page; each NAME has a builder below that reads only stored data, so the
pages never hold a figure copied by hand.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent
DATA = ROOT / "data"


def table_cases() -> str:
    """The embedded cases, from their TOML files."""
    from granudamp.case.load import embedded_cases

    rows = ["| name | code | damper |", "|---|---|---|"]
    for name, path in sorted(embedded_cases().items()):
        d = tomllib.loads(path.read_text())
        rows.append(f"| `{name}` | {d.get('code', '')} | {d.get('description', '')} |")
    return "\n".join(rows)


def table_peers() -> str:
    """granudamp, LIGGGHTS and YADE side by side, from docs/data/peers.json."""
    from granudamp.verify.peers import table_md

    return table_md(json.loads((DATA / "peers.json").read_text()), walls=False)


def _cable_trials(folder: Path):
    """The stored trials of a cable example, with each trial's mean count and dissipation from its runs."""
    import pandas as pd

    trials = pd.read_csv(folder / "trials.csv")
    runs = pd.read_parquet(folder / "results.parquet")
    by_trial = runs.groupby("trial")
    trials["n_particles"] = trials["trial"].map(by_trial["n_particles"].mean())
    trials["dissipated_J"] = trials["trial"].map(by_trial["energy_per_cycle_J"].mean())   # the whole run
    trials["mass_kg"] = trials["trial"].map(by_trial["particle_mass_kg"].mean())
    return trials, runs


def table_optimize_trials(folder: Path) -> str:
    """A cable example's trials, best first, from its folder of docs/data/."""
    trials, _ = _cable_trials(folder)
    ok = trials[trials["feasible"]].sort_values("normalized_response_mean", kind="stable")
    rows = ["| trial | R (mm) | λ = 2R / 44 mm | fill ratio | spheres | mass (kg) | dissipated (kJ) "
            "| normalized response (mean ± s.e., 2 seeds) |", "|---|---|---|---|---|---|---|---|"]
    for _, r in ok.iterrows():
        R = r["particles.radius_m"]
        rows.append(f"| {int(r['trial'])} | {R * 1e3:.1f} | {2 * R / 0.044:.2f} | {r['fill_ratio_by_count']:.3f} | "
                    f"{r['n_particles']:.0f} | {r['mass_kg']:.1f} | {r['dissipated_J'] / 1e3:.1f} | "
                    f"{r['normalized_response_mean']:.3f} ± {r['normalized_response_sem']:.1g} |")
    for _, r in trials[~trials["feasible"]].iterrows():
        reason = str(r["reason"]).split(";")[0]
        rows.append(f"| {int(r['trial'])} | {r['particles.radius_m'] * 1e3:.1f} | | "
                    f"{r['fill_ratio_by_count']:.3f} | | | | {r['state']}, not run: {reason} |")
    return "\n".join(rows)


def table_optimize_run(folder: Path) -> str:
    """What a cable example took and found, from its folder of docs/data/."""
    trials, runs = _cable_trials(folder)
    best = json.loads((folder / "best.json").read_text())["best"]
    cpu = json.loads((folder / "cpu.json").read_text())
    s = best["normalized_response"]
    p = best["params"]
    close = best.get("indistinguishable_trials", [])
    rows = ["| | |", "|---|---|",
            f"| trials | {len(trials)}: {int(trials['feasible'].sum())} run, "
            f"{int((~trials['feasible']).sum())} infeasible (not run); {len(runs)} runs |",
            f"| CPU time | {cpu['cpu_s'] / 60:.0f} min for the whole search (driver and one worker, "
            f"`nice -n 10`); wall {cpu['wall_s'] / 60:.0f} min on the shared machine |",
            f"| best design | trial {best['trial']}: R = {p['particles.radius_m'] * 1e3:.1f} mm, fill ratio "
            f"{p['fill_ratio_by_count']:.3f} |",
            f"| its normalized response | {s['mean']:.4f} ± {s['sem']:.1g} (standard error, {s['n']} seeds; "
            f"std {s['std']:.1g}) |",
            f"| within two standard errors of it | trials {', '.join(str(t) for t in close)} |"]
    return "\n".join(rows)


def table_mesh_speed() -> str:
    """RC on the peers' mesh, granudamp against LIGGGHTS, from docs/data/mesh_speed.json."""
    d = json.loads((DATA / "mesh_speed.json").read_text())["runs"]
    ref = d["liggghts_mesh"]
    rows = ["| code | walls | dt (s) | excitation steps | excitation loop (s) | particle-steps/s | vs LIGGGHTS "
            "| E per cycle (J) | vs LIGGGHTS |", "|---|---|---|---|---|---|---|---|---|"]
    for key, code, walls in (("liggghts_mesh", "LIGGGHTS 3.8", "576-triangle mesh"),
                             ("granudamp_mesh", "granudamp", "576-triangle mesh (same file)"),
                             ("granudamp_annulus", "granudamp", "exact annulus")):
        r = d[key]
        speed = r["excitation_particle_steps_per_s"] / ref["excitation_particle_steps_per_s"]
        de = r["energy_per_cycle_J"] / ref["energy_per_cycle_J"] - 1.0
        rows.append(f"| {code} | {walls} | {r['dt_s']:.5g} | {r['steps_excitation']} | {r['loop_wall_s']:.2f} "
                    f"| {r['excitation_particle_steps_per_s']:.3g} | {speed:.2f}x | {r['energy_per_cycle_J']:.4g} "
                    f"| {100 * de:+.1f} % |")
    return "\n".join(rows)


def table_contact_cost() -> str:
    """Cost of a sphere-step without contacts and of one touching contact, from docs/data/contact_cost.json."""
    d = json.loads((DATA / "contact_cost.json").read_text())
    m = d["machine"]
    return "\n".join([
        f"Measured {m['date']}, git `{d['commit']}`, one thread, CPU time; "
        f"`NUMBA_NUM_THREADS=1 python3 benchmarks/contact_cost.py`.", "",
        "| bed | spheres | touching pairs | touching walls | listed pairs | contacts per sphere | ns per sphere-step "
        "| ns per touching contact | share of the time in contacts |", "|---|---|---|---|---|---|---|---|---|",
        f"| dense box bed at rest | {d['n']} | {d['pairs_touching']} | {d['walls_touching']} | {d['listed_pairs']} "
        f"| {d['contacts_per_sphere']:.2f} | {d['ns_per_sphere_step_bed']:.0f} | {d['ns_per_contact']:.0f} "
        f"| {100 * d['contact_share']:.0f} % |",
        f"| the same spheres apart, no gravity | {d['n']} | 0 | 0 | 0 | 0 | {d['ns_per_sphere_step_free']:.0f} | | |"])


def table_mesh_steady() -> str:
    """RC at 20 Hz over 10 cycles (the harness's --cycles 10): mesh, annulus, LIGGGHTS, YADE, from mesh_speed.json."""
    d = json.loads((DATA / "mesh_speed.json").read_text())["steady"]
    ref = d["liggghts_mesh"]["last4_work_J"]
    rows = ["| code | walls | start | cycle 2 (J) | work per cycle, last 4 of 10 cycles (J) | cycles 7-10 (J) "
            "| vs LIGGGHTS |", "|---|---|---|---|---|---|---|"]
    for key, code, walls, start in (("liggghts_mesh", "LIGGGHTS 3.8", "576-triangle mesh", "the peers' packing"),
                                    ("yade_mesh", "YADE 2023", "576-triangle mesh", "the peers' packing"),
                                    ("granudamp_mesh_peers_start", "granudamp", "576-triangle mesh (same file)",
                                     "the peers' packing"),
                                    ("granudamp_annulus_peers_start", "granudamp", "exact annulus",
                                     "the peers' packing"),
                                    ("granudamp_mesh", "granudamp", "576-triangle mesh (same file)",
                                     "its own random fill"),
                                    ("granudamp_annulus", "granudamp", "exact annulus", "its own random fill")):
        if key not in d:
            continue
        r = d[key]
        w = r["work_per_cycle_J"]
        second = w[1] if len(w) == 10 else w[0]      # the harness lists the warm-up cycle too
        last = ", ".join(f"{x:.0f}" for x in w[-4:])
        de = 100 * (r["last4_work_J"] / ref - 1)
        rows.append(f"| {code} | {walls} | {start} | {second:.0f} | {r['last4_work_J']:.4g} | {last} | {de:+.1f} % |")
    return "\n".join(rows)


def table_mesh_peers() -> str:
    """The peers' FT and PP meshes in granudamp against LIGGGHTS and YADE, from docs/data/mesh_peers.json."""
    d = json.loads((DATA / "mesh_peers.json").read_text())["cases"]
    rows = ["| case | granudamp, mesh (J) | granudamp, primitive (J) | LIGGGHTS, same STL (J) | YADE (J) "
            "| mesh vs LIGGGHTS | mesh vs primitive | mesh vs YADE |", "|---|---|---|---|---|---|---|---|"]
    for peer, r in d.items():
        m, p, lg, yd = r["mesh"]["work_J"], r["primitive"]["work_J"], r["liggghts"]["work_J"], r["yade"]["work_J"]
        rows.append(f"| {peer} (`{r['mesh_case']}`) | {m:.5g} | {p:.5g} | {lg:.5g} | {yd:.5g} "
                    f"| {100 * (m / lg - 1):+.1f} % | {100 * (m / p - 1):+.1f} % | {100 * (m / yd - 1):+.1f} % |")
    return "\n".join(rows)


def table_mesh_ft_late() -> str:
    """FT's mesh, box and LIGGGHTS over 11 cycles, early and late windows, from docs/data/mesh_peers.json."""
    d = json.loads((DATA / "mesh_peers.json").read_text())["ft_late"]
    sides = (("granudamp, mesh", "mesh_work_per_cycle_J"), ("granudamp, box", "box_work_per_cycle_J"),
             ("LIGGGHTS, same STL", "liggghts_work_per_cycle_J"))
    n = d["cycles"][1]
    rows = ["| cycles | " + " | ".join(f"{s} (J)" for s, _ in sides) + " | mesh vs LIGGGHTS | mesh vs box |",
            "|---|---|---|---|---|---|"]
    for a, b in ((2, 6), (7, n)):
        m = [sum(d[k][a - 1:b]) / (b - a + 1) for _, k in sides]
        rows.append(f"| {a}–{b} | " + " | ".join(f"{x:.4g}" for x in m)
                    + f" | {100 * (m[0] / m[2] - 1):+.1f} % | {100 * (m[0] / m[1] - 1):+.1f} % |")
    return "\n".join(rows)


def table_mesh_rc_ensemble() -> str:
    """RC's late energy per cycle from the peers' lattice and moved copies, from docs/data/mesh_rc_ensemble.json."""
    d = json.loads((DATA / "mesh_rc_ensemble.json").read_text())
    codes = ("liggghts", "granudamp_mesh", "granudamp_annulus")

    def planes(r) -> str:     # distinct sphere x values in granudamp's snapshots (mesh run): 11 = the layers hold
        v = r["granudamp_mesh"].get("distinct_x_per_snapshot") or []
        return "–" if not v else (f"{min(v)}" if min(v) == max(v) else f"{min(v)}–{max(v)}")

    rows = ["| start | each sphere moved by (mm) | LIGGGHTS 3.8, mesh (J) | granudamp, same mesh (J) "
            "| granudamp, exact annulus (J) | distinct x in granudamp's snapshots (mesh) |",
            "|---|---|---|---|---|---|"]
    for r in d["runs"]:
        name = "the peers' lattice" if r["start"] == 0 else f"moved copy {r['start']}"
        rows.append(f"| {name} | {1e3 * r['moved_m']:g} | " + " | ".join(f"{r[c]['last4_work_J']:.0f}" for c in codes)
                    + f" | {planes(r)} |")
    fine = d["fine_mesh_lattice"]
    rows.append(f"| the peers' lattice, on their finer mesh ({fine['triangles']} triangles) | 0 "
                f"| {fine['liggghts']['last4_work_J']:.0f} | {fine['granudamp_mesh']['last4_work_J']:.0f} | "
                f"| {planes(fine)} |")
    m = d["moved_starts"]
    n = sum(1 for r in d["runs"] if r["start"])
    rows.append(f"| **mean of the {n} moved copies** ± SE | | "
                + " | ".join(f"**{m[c]['mean_J']:.0f}** ± {m[c]['se_J']:.0f}" for c in codes) + " | |")
    lb = d["last_bit"]
    rows.append(f"| moved copy {lb['start']}, sphere {lb['sphere']}'s x changed by {lb['x_change_m']:.2g} m "
                f"(its last bit) | | | {lb['granudamp_mesh']['last4_work_J']:.0f} | | {planes(lb)} |")
    rows.append("| vs LIGGGHTS ± SE | | | " + " | ".join(
        f"{100 * m[c]['vs_liggghts']:+.1f} % ± {100 * m[c]['vs_liggghts_se']:.1f} %" for c in codes[1:]) + " | |")
    return "\n".join(rows)


def table_ring_trends_peers() -> str:
    """RC's friction and restitution trends at 5 Hz in both codes, from docs/data/ring_trends_peers.json."""
    d = json.loads((DATA / "ring_trends_peers.json").read_text())
    codes = ("liggghts", "granudamp_mesh", "granudamp_annulus")

    def speed(e, mu, code, key):         # the bed's mean speed around the ring (either way), mean over the starts
        v = [abs(r[code][key]) for r in d["runs"] if (r["restitution"], r["friction"]) == (e, mu)]
        return f"{sum(v) / len(v):.2f}"

    rows = ["| restitution | friction | LIGGGHTS 3.8, mesh (J) | granudamp, same mesh (J) "
            "| granudamp, exact annulus (J) | vs (0.2, 0.5): LIGGGHTS / mesh / annulus "
            "| speed around the ring (m/s): LIGGGHTS at the end / mesh / annulus, last 4 cycles |",
            "|---|---|---|---|---|---|---|"]
    for v in d["variants"]:
        e, mu = v["restitution"], v["friction"]
        rows.append(f"| {e:g} | {mu:g} | "
                    + " | ".join(f"{v[c]['mean_J']:.1f} ± {v[c]['se_J']:.1f}" for c in codes)
                    + " | " + " / ".join(f"{v[c]['vs_base']:.3f}" for c in codes)
                    + f" | {speed(e, mu, 'liggghts', 'final_mean_azimuthal_speed_m_s')} / "
                    + " / ".join(speed(e, mu, c, "last4_mean_azimuthal_speed_m_s") for c in codes[1:]) + " |")
    return "\n".join(rows)


def table_mesh_vs_primitive() -> str:
    """The same damper as a mesh and as its primitive, from docs/data/mesh_vs_primitive.json."""
    d = json.loads((DATA / "mesh_vs_primitive.json").read_text())
    rows = ["| pair | spheres | dt (s) | seeds x cycles | E mesh (J) | E primitive (J) | SE primitive "
            "| mesh vs primitive | allowed | result | loop mesh / primitive (s) |",
            "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (label, r), ok in zip(d["pairs"].items(), d["passed"]):
        m, a = r["mesh"], r["primitive"]
        de = m["energy_per_cycle_J"] / a["energy_per_cycle_J"] - 1.0
        rows.append(f"| {label} | {a['n_particles']} | {a['dt_s']:.4g} | {len(a['seeds'])} x {a['counted_cycles']} "
                    f"| {m['energy_per_cycle_J']:.4g} | {a['energy_per_cycle_J']:.4g} "
                    f"| {100 * r['primitive_se_J'] / a['energy_per_cycle_J']:.2g} % | {100 * de:+.2f} % "
                    f"| ±{100 * d['tolerance']:g} % | {'pass' if ok else 'FAIL'} "
                    f"| {m['loop_s']:.1f} / {a['loop_s']:.1f} |")
    return "\n".join(rows)


def _folder_tables(name: str) -> dict:
    folder = DATA / name
    return {name: lambda: table_optimize_trials(folder), f"{name}_run": lambda: table_optimize_run(folder)}



def _g(v, digits=4) -> str:
    return "-" if v is None else f"{v:.{digits}g}"


def table_thesis_3_1() -> str:
    """[thesis] Table 3.1 in every single-particle model, from docs/data/thesis_table_3_1.json."""
    rows = json.loads((DATA / "thesis_table_3_1.json").read_text())
    out = ["| case | f (Hz) | A (m) | d (m) | b (m) | e | μ | regime | thesis (J) | published (J) | "
           "corrected (J) | path (J) | exact (J) |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        thesis = "withheld" if r["thesis_J"] is None else f"{r['thesis_J']:.3f}"
        out.append(f"| {r['case']} | {r['frequency_hz']:g} | {r['amplitude_m']:g} | {r['diameter_m']:g} | "
                   f"{r['width_m']:g} | {r['restitution']:g} | {r['friction']:g} | "
                   f"{r['regime'].replace('_', ' ')} | {thesis} | {r['published_J']:.6g} | "
                   f"{r['corrected_J']:.6g} | {r['path_J']:.6g} | {r['exact_J']:.6g} |")
    return "\n".join(out)


def table_poured_capacity() -> str:
    """Poured capacity of each seed cavity, from docs/data/poured_capacity.json (docs/poured_capacity.py)."""
    rows = json.loads((DATA / "poured_capacity.json").read_text())
    out = ["| cavity | case | R (m) | capacity (spheres) | per cavity | fill ratio | particle mass (kg) |",
           "|---|---|---|---|---|---|---|"]
    for label, r in rows.items():
        per = ", ".join(str(c) for c in r["per_cavity"])
        out.append(f"| {label} | {r['case']} {' '.join(r['overrides'])} | {r['radius_m']:g} | {r['capacity']} | "
                   f"{per} | {r['fill_ratio']:.3f} | {r['particle_mass_kg']:.4g} |")
    return "\n".join(out)


SPM_CASES = [("FT_A0.001", "FT A 0.001 m, 1 Hz"), ("FT_A0.01", "FT A 0.01 m, 1 Hz"), ("FT_A0.1", "FT A 0.1 m, 1 Hz"),
             ("RC_A0.1_f0.5", "RC A 0.1 m, 0.5 Hz"), ("RC_A0.1_f2", "RC A 0.1 m, 2 Hz"),
             ("RC_A0.1_f20", "RC A 0.1 m, 20 Hz"), ("RC_A0.5_f0.5", "RC A 0.5 m, 0.5 Hz"),
             ("RC_A0.5_f2", "RC A 0.5 m, 2 Hz"), ("RC_A0.5_f20", "RC A 0.5 m, 20 Hz")]


def table_spm_compare() -> str:
    """DEM against every single-particle variant ([thesis] Tables 4.3-4.4), from docs/data/spm_compare.json."""
    data = json.loads((DATA / "spm_compare.json").read_text())
    cols = []
    for res in ("sliding", "rolling"):
        cols += [(f"published, {res}", f"published SPM, {res} Ff"),
                 (f"corrected, {res}", f"corrected SPM, {res} Ff"),
                 (f"path, {res}", f"published SPM (path friction), {res} Ff"),
                 (f"exact, {res}", f"exact SPM, {res} Ff")]
    out = ["| case | DEM | " + " | ".join(c[0] for c in cols) + " |", "|---" * (len(cols) + 2) + "|"]
    for tag, name in SPM_CASES:
        t = data[tag]
        cells = [_g(t["DEM (granudamp)"]["energy_per_cycle_J"])]
        for _, key in cols:
            hit = next((v for k, v in t.items() if k.startswith(key)), None)
            e = None if hit is None else hit["energy_per_cycle_J"]
            cells.append("0 (common)" if e == 0 and hit["regime"] == "common_motion" else _g(e))
        out.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def _pm(mean, se, digits=4) -> str:
    return f"{mean:.{digits}g} ± {se:.2g}" if se is not None else _g(mean, digits)


def _full_problem(name: str) -> dict:
    data = json.loads((DATA / "validate_full.json").read_text())
    return next(p for p in data["problems"] if p["name"] == name)["data"]


def table_mechanism_orders() -> str:
    """The order in dt of each mechanism alone, from docs/data/validate_full.json."""
    out = ["| mechanism | quantity | exact | at 0.4 / 0.2 / 0.1 T_R | error at 0.2 T_R | observed order |",
           "|---|---|---|---|---|---|"]
    for name, d in _full_problem("mechanism_orders").items():
        v, ex = d["values"], d["exact"]
        order = _g(d["order"], 3) if d["resolved"] else f"{_g(d['order'], 3)} (not resolved: changes below 2e-8)"
        out.append(f"| {name}: {d['what']} | {d['quantity']} | {ex:.6g} | "
                   f"{' / '.join(f'{x:.7g}' for x in v)} | {100 * (v[1] - ex) / ex:+.3g} % | {order} |")
    return "\n".join(out)


def table_damper_convergence() -> str:
    """Full mode's time-step check per case, from docs/data/validate_full.json."""
    out = ["| case | cycles × seeds | E at dt (J) | at dt/2 | at dt/4 | change dt → dt/2 | allowed | order | "
           "dt → 0 (J) | result |", "|---|---|---|---|---|---|---|---|---|---|"]
    for label, d in _full_problem("damper_closure").items():
        st = d["steps"]
        cells = [_pm(s["mean_J"], s["se_J"]) for s in st] + ["-"] * (3 - len(st))
        e2 = st[1]["mean_J"]
        change = f"{100 * d['difference_J'] / e2:+.2g} % ± {100 * d['difference_se_J'] / e2:.2g} %"
        if len(st) < 3:
            order = "-"
        elif d["order_resolved"]:
            order = _pm(d["order"], d["order_se"], 2)
        else:
            order = "not resolved"
        out.append(f"| {label} | {st[1]['cycles'] // len(d['seeds'])} × {len(d['seeds'])} | " + " | ".join(cells)
                   + f" | {change} | {100 * d['allowed']:.2g} % | {order} | {d['extrapolated_J']:.4g} "
                   f"(p = {d['extrapolation_order']:.2g}) | {'pass' if d['passed'] else 'FAIL'} |")
    return "\n".join(out)


def table_ft_dt_series() -> str:
    """FT at 0.2, 0.1, 0.05 T_R in two protocols, from docs/data/ft_dt_series.json."""
    from granudamp.analysis.metrics import mean_standard_error

    data = json.loads((DATA / "ft_dt_series.json").read_text())
    out = ["| cycles | step / T_R | dissipated (J/cycle) | work in (J/cycle) | normal damping | friction | "
           "rolling | tangential damping | residual |", "|---|---|---|---|---|---|---|---|---|"]
    for name in ("early", "late"):
        p = data["protocols"].get(name)
        if p is None:
            continue
        warm = next(int(o.split("=")[1]) for o in p["overrides"] if o.startswith("simulation.warmup_cycles"))
        for r in p["runs"]:
            n = len(r["dissipated_J"])
            m, se, _ = mean_standard_error(r["dissipated_J"])
            mw, sew, _ = mean_standard_error(r["work_J"])
            b = r["by_mechanism_J"]
            out.append(f"| {warm + 1}–{warm + n} | {r['dt_fraction']:g} | {_pm(m, se, 5)} | {_pm(mw, sew, 5)} | "
                       f"{b['normal_damping']:.4g} | {b['friction']:.4g} | {b['rolling']:.4g} | "
                       f"{b['tangential_damping']:.3g} | {r['residual']:.2g} |")
    return "\n".join(out)


def table_ft_long_peer() -> str:
    """FT per cycle over 18 cycles, granudamp and LIGGGHTS, from docs/data/ft_long_peer.json."""
    d = json.loads((DATA / "ft_long_peer.json").read_text())
    g, lg = d["granudamp_work_J"], d["liggghts_work_J"]    # the work done by the container, as the peers table
    n = len(lg)
    out = ["| cycles | granudamp (J/cycle) | LIGGGHTS (J/cycle) | difference |", "|---|---|---|---|"]
    for a, b in ((2, 6), (7, n), (2, n)):
        mg = sum(g[a - 1:b]) / (b - a + 1)
        ml = sum(lg[a - 1:b]) / (b - a + 1)
        out.append(f"| {a}–{b} | {mg:.4g} | {ml:.4g} | {100 * (mg / ml - 1):+.2g} % |")
    mg = sum(g[n:]) / len(g[n:])
    out.append(f"| {n + 1}–{len(g)} | {mg:.4g} | (not run) | |")
    out += ["", "Work per cycle, granudamp: " + ", ".join(f"{x:.3f}" for x in g) + " J; LIGGGHTS: "
            + ", ".join(f"{x:.3f}" for x in lg) + " J (cycle 1 includes the start-up transient)."]
    return "\n".join(out)


#: The project's speed targets, granudamp / LIGGGHTS on one core each: excitation per case (issue 25) ...
TARGETS = {"FT": 5.0, "PP": 5.0, "RC": 20.0, "PPD": 3.0}
#: ... and settling (issue 12: 4x; the dense bed PPD, issue 25: 3x)
SETTLE_TARGETS = {"FT": 4.0, "PP": 4.0, "RC": 4.0, "PPD": 3.0}


def table_bench_speed() -> str:
    """granudamp against LIGGGHTS per case and phase, from docs/data/bench_speed.json."""
    d = json.loads((DATA / "bench_speed.json").read_text())
    m = d["machine"]
    out = [f"Measured {m['date']}, git `{d.get('commit', '?')}`, {m['nproc']} cores ({m['cpu']}), Python "
           f"{m['python']}" + (f"; load average {m['load_before'][0]:.2f} before, {m['load_after'][0]:.2f} after"
                               if m.get("load_before") and m.get("load_after") else "")
           + "; `python3 benchmarks/bench_speed.py --liggghts --json docs/data/bench_speed.json`.", "",
           "| case | code | n | dt (s) | excitation particle-steps/s | settling particle-steps/s | "
           "excitation loop (s) | settling loop (s) | whole run (s) | E per cycle (J) |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in d["rows"]:
        out.append(f"| {r['case']} | {r['code']} | {r['n']} | {r['dt_s']:.5g} | {_g(r['excite_pps'], 3)} | "
                   f"{_g(r.get('settle_pps'), 3)} | {_g(r['excite_loop_s'], 3)} | {_g(r.get('settle_loop_s'), 3)} | "
                   f"{_g(r['wall_s'], 3)} | {_g(r['E_per_cycle_J'], 5)} |")
    out += ["", "| case | granudamp / LIGGGHTS, excitation | target | settling | target | "
            "LIGGGHTS / granudamp, whole run |", "|---|---|---|---|---|---|"]
    for o in d["ratios"]:
        t = TARGETS.get(o["case"])
        met = "" if t is None else (" (met)" if o["speed_ratio"] >= t else f" (missed by {t / o['speed_ratio']:.2g}x)")
        st, ts = o.get("settle_ratio"), SETTLE_TARGETS.get(o["case"])
        smet = "" if st is None or ts is None else (" (met)" if st >= ts else f" (missed by {ts / st:.2g}x)")
        out.append(f"| {o['case']} | **{o['speed_ratio']:.2f}**{met} | {_g(t, 3)} | {_g(st, 3)}{smet} | {_g(ts, 3)} | "
                   f"{o['wall_ratio']:.2f} |")
    return "\n".join(out)


def table_soften() -> str:
    """The soften checks stored under docs/data/soften/<case>/soften.json, one row per case and scale."""
    out = ["Each case's own `granudamp soften` check, `python3 -m granudamp soften CASE --seeds 3 --workers 1 --out "
           "docs/data/soften/<case>` at the case's own settings (`pipe_clamp` with `--scales 1,0.1,0.01,0.003,0.001`; "
           "`pipe_clamp_horizontal`: `pipe_clamp` shaken across the pipe, `--set motion.direction=[0.0,1.0,0.0] "
           "--scales 1,0.1,0.01,0.003`, the direction [seed003] describes; "
           "`floor_tile`, a grid that no seed changes, once per scale with `--cycles 8`); the rows and `soften.png` "
           "are beside each `soften.json`. Change and speed-up are against full stiffness, with two standard "
           "errors of the difference allowed beyond the 3 % tolerance.", "",
           "| case | scale | energy per cycle (J) ± SE | change | collision share ± SE | change | max δ/R | "
           "speed-up (CPU time) | verdict |", "|---|---|---|---|---|---|---|---|---|"]
    for f in sorted((DATA / "soften").glob("*/soften.json")):
        d = json.loads(f.read_text())
        verdict = {v["scale"]: v for v in d["verdicts"]}
        ref = d["scales"][0]
        for r in d["scales"]:
            v = verdict.get(r["scale"])
            ok = "reference" if v is None else ("**within**" if v["ok"] else f"refused: {v['why']}")
            de = "" if v is None else f"{100 * v['energy_change']:+.1f} %"
            ds = "" if v is None else f"{100 * v['share_change']:+.1f} %"
            out.append(f"| `{f.parent.name}` | {r['scale']:g} | "
                       f"{_pm(r['energy_per_cycle_J'], r['energy_per_cycle_se_J'])} | {de} | "
                       f"{_pm(r['collision_share'], r['collision_share_se'])} | {ds} | {r['max_overlap_ratio']:.3g} | "
                       f"{ref['cpu_s'] / r['cpu_s']:.3g}× | {ok} |")
        for v in d["verdicts"]:
            if v["scale"] not in {r["scale"] for r in d["scales"]}:      # its runs failed
                out.append(f"| `{f.parent.name}` | {v['scale']:g} | | | | | | | refused: {v['why']} |")
        out.append(f"| `{f.parent.name}` | | | | | | | | {d['conclusion']} |")
    return "\n".join(out)


def table_harmonic_check() -> str:
    """The harmonic balance on the map against two-way coupled DEM, from docs/data/harmonic_check/check.json."""
    f = DATA / "harmonic_check" / "check.json"
    if not f.is_file():
        return "No check stored yet (`python3 benchmarks/harmonic_check.py run CHECK`)."
    d = json.loads(f.read_text())
    out = ["`python3 benchmarks/harmonic_check.py run CHECK` runs each check's maps and its coupled stepped sine and "
           "stores them in docs/data/harmonic_check/<check>/; `compare` gives check.json from them. DEM: the "
           "steady attachment amplitude of the two-way coupled run (its last quarter), mean ± SE over the seeds, "
           "at the frequency where it is largest; predicted: the harmonic balance on the map at that frequency "
           "(the branch further from the DEM where there are two). Largest error: over every frequency of the "
           "stepped sine.", "",
           "| check | damper | load | DEM peak (Hz) | DEM amplitude (m) ± SE | predicted (m) | error | 2 SE / mean | "
           "predicted peak (Hz, m) | largest error | largest drift |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in d["checks"]:
        unit = "N" if r["load_kind"] != "base_harmonic" else "m/s² (base)"
        damper = f"`{r['mass_key']}` {r['mass']:g} ({1000 * r['particle_mass_kg']:.3g} g)"
        peak = next(p for p in r["points"] if p["frequency_hz"] == r["dem_peak_hz"])
        drift = f"{100 * max(p['max_drift'] for p in r['points']):.1f} %"
        if "failure" in r:           # no prediction inside the map: where, and why
            out.append(f"| `{r['check']}` | {damper} | {r['load']:g} {unit} | {r['dem_peak_hz']:g} | "
                       f"{r['dem_peak_m']:.4g} | – | {r['failure']} | | | | {drift} |")
            continue
        out.append(f"| `{r['check']}` | {damper} | {r['load']:g} {unit} | {r['dem_peak_hz']:g} | "
                   f"{_pm(r['dem_peak_m'], r['dem_peak_se_m'])} | {r['predicted_at_dem_peak_m']:.4g} | "
                   f"{100 * r['peak_error']:+.1f} % | {200 * peak['dem_se_m'] / peak['dem_m']:.1f} % | "
                   f"{r['predicted_peak_hz']:.4g}, {r['predicted_peak_m']:.4g} | {100 * r['max_abs_error']:.1f} % | "
                   f"{100 * max(p['max_drift'] for p in r['points']):.1f} % |")
    return "\n".join(out)


def _pm_mm(p: dict) -> str:
    """A coupled point's DEM amplitude in mm, ± its SE where there are several seeds."""
    return _pm(1e3 * p["dem_m"], None if p["dem_se_m"] is None else 1e3 * p["dem_se_m"])


def table_shaker_002() -> str:
    """[seed002]'s shaker test: each damper's peak by harmonic balance, and the coupled check, from shaker.json."""
    f = DATA / "shaker_002" / "shaker.json"
    if not f.is_file():
        return "No map stored yet (`python3 benchmarks/shaker_002.py map`)."
    d = json.loads(f.read_text())
    g, grid = d["base_acceleration_m_s2"], d["map_grid"]
    out = [f"`python3 benchmarks/shaker_002.py compare` gives it from the maps stored in docs/data/shaker_002/: "
           f"the pipe's steady response at 1 g base acceleration, {d['band_hz'][0]:g}-{d['band_hz'][1]:g} Hz, by "
           f"harmonic balance on each damper's map ({len(grid['amplitudes_m'])} amplitudes "
           f"{grid['amplitudes_m'][0]:g}-{grid['amplitudes_m'][-1]:g} m x {len(grid['frequencies_hz'])} frequencies, "
           f"{grid['seeds']} seeds, {grid['counted_cycles']} counted cycles a point after 2 warm-up cycles, "
           f"{grid['warmup_cycles']} from {1e6 * grid['warmup_from_amplitude_m']:g} µm up). Peak: the attachment's "
           "largest "
           "acceleration on the way up the band, as the test sweeps (the branch followed from 300 Hz, with its "
           "jumps); M'' ± 2 SE: the same with every M'' of the map moved by 2 standard errors (where the response "
           "folds, the jump and the peak move with it); the way down beside it.", "",
           "| spheres | clamp | fill rate | particles (g) | peak, up (g) | M'' ± 2 SE (g) | at (Hz) | amplitude (mm) | "
           "jumps up (Hz) | peak, down (g, Hz) | empty clamp (g, Hz) |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(d["dampers"], key=lambda r: (r["particles.radius_m"], -r["container.n_cavities"],
                                                   r["filling.fill_rate"])):
        clamp = {6: "multi unit (6 cavities)", 2: "single unit (2 cavities)"}.get(r["container.n_cavities"])
        head = (f"| {2e3 * r['particles.radius_m']:g} mm | {clamp} | {100 * r['filling.fill_rate']:g} % | "
                f"{1e3 * r['particle_mass_kg']:.3g} |")
        if "failure" in r:
            out.append(f"{head} – | | | | | | {r['failure']} |")
            continue
        edge = " (band edge)" if r["peak_at_band_edge"] else ""
        jumps = ", ".join(f"{j:.4g}" for j in r["jumps_up_hz"]) or "none"
        spread = (f"{r['peak_2se_m_s2'][0] / g:.3g}-{r['peak_2se_m_s2'][1] / g:.3g}" if r["peak_2se_m_s2"] else
                  "– (one run a point)" if max(r["runs_per_point"]) < 2 else "– (a moved map leaves its amplitudes)")
        out.append(f"{head} {r['peak_acceleration_m_s2'] / g:.3g} | {spread} | {r['peak_frequency_hz']:.4g}{edge} | "
                   f"{1e3 * r['peak_amplitude_m']:.3g} | {jumps} | {r['peak_down_m_s2'] / g:.3g}, "
                   f"{r['peak_down_frequency_hz']:.4g} | {r['bare_peak_acceleration_m_s2'] / g:.3g}, "
                   f"{r['bare_peak_frequency_hz']:.4g} |")
    if d.get("coupled"):
        out += ["", "Checked against the two-way coupled pipe carrying the same damper (each frequency from rest; DEM: "
                "the attachment's steady amplitude over the run's last quarter, mean ± SE over the seeds; predicted: "
                "the balance's smallest steady amplitude at that frequency, the branch a run from rest starts on; "
                "drift: the last quarter against the one before):", "",
                "| spheres | clamp | fill rate | Hz | DEM (mm) ± SE | predicted (mm) | error | drift |",
                "|---|---|---|---|---|---|---|---|"]
        for c in d["coupled"]:
            for p in c["points"]:
                both = (f" (branches {1e3 * p['predicted_up_m']:.3g} up, {1e3 * p['predicted_down_m']:.3g} down)"
                        if p.get("two_branches") else "")
                pred = (f"{1e3 * p['predicted_m']:.4g}{both} | {100 * p['error']:+.1f} %"
                        if "error" in p else f"– | {p.get('failure', 'outside the band')}")
                out.append(f"| {2e3 * c['particles.radius_m']:g} mm | {c['container.n_cavities']} cavities | "
                           f"{100 * c['filling.fill_rate']:g} % | {p['frequency_hz']:g} | "
                           f"{_pm_mm(p)} | {pred} | {100 * p['max_drift']:.1f} % |")
    w = d.get("warmup2")
    if w:
        dm = w["damper"]
        out += ["", f"The same check on the first map of {2e3 * dm['particles.radius_m']:g} mm spheres at "
                f"{100 * dm['filling.fill_rate']:g} % ({dm['container.n_cavities']} cavities), measured with 2 "
                f"warm-up cycles at every amplitude (the peak on the way up on it: "
                f"{w['peak']['peak_acceleration_m_s2'] / g:.3g} g at {w['peak']['peak_frequency_hz']:.4g} Hz):", "",
                "| Hz | DEM (mm) ± SE | predicted (mm) | error |", "|---|---|---|---|"]
        for c in w["coupled"]:
            for p in c["points"]:
                pred = f"{1e3 * p['predicted_m']:.4g} | {100 * p['error']:+.1f} %" if "error" in p else "– | –"
                out.append(f"| {p['frequency_hz']:g} | {_pm_mm(p)} | {pred} |")
    return "\n".join(out)


def table_bench_threads() -> str:
    """Scaling with the bed size, 1 and 2 threads, LIGGGHTS on 1 and 2 processes, from docs/data/bench_threads.json."""
    d = json.loads((DATA / "bench_threads.json").read_text())
    m = d["machine"]
    out = [f"Measured {m['date']}, git `{d.get('commit', '?')}`, {m['nproc']} cores ({m['cpu']}); "
           f"{d['steps']} steps per phase after {1e3 * d['settle_s']:g} ms of settling; "
           "`python3 benchmarks/bench_threads.py` (arguments in the file's docstring)"
           + (f"; Numba threading layer `{d['threading_layer']}`" if d.get("threading_layer") else "") + ".", "",
           "| spheres | bytes per sphere | code | rest (particle-steps/s) | shaken | 2 / 1 at rest | 2 / 1 shaken | "
           "bitwise 1 = 2 threads |", "|---|---|---|---|---|---|---|---|"]
    for r in d["rows"]:
        by = {(x["threads"], x["phase"]): x["pps"] for x in r["runs"]}
        for k in (1, 2):
            ratios = (f"{by[(2, 'rest')] / by[(1, 'rest')]:.2f} | {by[(2, 'shaken')] / by[(1, 'shaken')]:.2f}"
                      if k == 2 else " | ")
            out.append(f"| {r['n']} | {r['bytes_per_sphere']:.0f} | granudamp, {k} thread{'s' if k > 1 else ''} | "
                       f"{by[(k, 'rest')]:.3g} | {by[(k, 'shaken')]:.3g} | {ratios} | "
                       f"{'yes' if r['bitwise_same'] else 'NO'} |")
        lg = {x["procs"]: x for x in r.get("liggghts", []) if "rest" in x and "shaken" in x}
        for procs, x in sorted(lg.items()):
            one = lg.get(1)
            ratios = (f"{x['rest']['pps'] / one['rest']['pps']:.2f} | {x['shaken']['pps'] / one['shaken']['pps']:.2f}"
                      if procs == 2 and one else " | ")
            out.append(f"| {r['n']} | | LIGGGHTS, {procs} MPI process{'es' if procs > 1 else ''} | "
                       f"{x['rest']['pps']:.3g} | {x['shaken']['pps']:.3g} | {ratios} | |")
    lo = d.get("layer_overhead")
    if lo:
        out += ["", "Cost of one empty parallel call on 2 threads, by Numba threading layer (the threaded sweeps "
                "make two or three a step): " + "; ".join(
                    f"`{k}` {v['us_per_call']:.1f} us" if "us_per_call" in v else f"`{k}` not available"
                    for k, v in lo.items()) + "."]
    return "\n".join(out)


def _metric_table(names) -> str:
    """Rows of the metric registry (granudamp.analysis.registry) as a table, a bold row per group."""
    from granudamp.analysis import registry

    rows = ["| key | unit | better | objective | row | meaning |", "|---|---|---|---|---|---|"]
    group = None
    for name in names:
        m = registry.metric(name)
        if m.group != group:
            group = m.group
            rows.append(f"| **{group}** | | | | | |")
        rows.append(f"| `{name}` | {m.unit} | {m.better or ''} | {'yes' if m.objective else ''} | "
                    f"{'yes' if 'row' in m.outputs else ''} | {m.meaning.replace('|', chr(92) + '|')} |")
    return "\n".join(rows)


def _metric_names(output: str, runs=None, only_here: bool = False):
    """Registered names written to ``output``, of the runs ``runs`` (any of them), and with ``only_here``
    not written to the other output."""
    from granudamp.analysis import registry

    other = {"summary": "row", "row": "summary"}[output]
    return [n for n in registry.names(output=output)
            if (runs is None or set(registry.metric(n).runs) <= set(runs))
            and not (only_here and other in registry.metric(n).outputs)]


def table_summary_keys() -> str:
    """The keys of summary.json of a prescribed run, from the metric registry."""
    from granudamp.analysis import registry

    return _metric_table([n for n in registry.names(output="summary", runs="prescribed")])


def table_summary_coupled_keys() -> str:
    """The keys a coupled run adds to summary.json, from the metric registry."""
    return _metric_table(_metric_names("summary", runs=("coupled",)))


def table_row_keys() -> str:
    """The keys of a results row that summary.json does not have, from the metric registry."""
    return _metric_table([n for n in _metric_names("row", only_here=True) if n not in _metric_names("row", ("spm",))])


def table_spm_row_keys() -> str:
    """The keys of an exact single-particle row of its own, from the metric registry."""
    return _metric_table(_metric_names("row", runs=("spm",)))


def table_reproducibility() -> str:
    """Which short runs keep their bits on an emulated other machine, from docs/data/reproducibility.json."""
    d = json.loads((DATA / "reproducibility.json").read_text())
    b = d["build"]
    emus = list(d["emulations"])
    keys = list(d["emulations"][emus[0]]["same"])
    env = {e: ", ".join(f"`{k}={v}`" for k, v in d["emulations"][e]["env"].items()) or "(as is)" for e in emus}
    rows = [f"Measured on {b['cpu']} ({b['cpu_target']}; NumPy {b['numpy']}, Numba {b['numba']}, {b['glibc']}), "
            "`python3 benchmarks/reproducibility.py --json docs/data/reproducibility.json`; "
            "\"same\": the SHA-256 of every sample of the short run equals this machine's.", "",
            "| run | " + " | ".join(f"{e}: {env[e]}" for e in emus) + " |", "|---" * (len(emus) + 1) + "|"]
    for k in keys:
        rows.append(f"| {k} | " + " | ".join("same" if d["emulations"][e]["same"][k] else "**differs**"
                                             for e in emus) + " |")
    return "\n".join(rows)


def table_portable_cost() -> str:
    """Excitation loop time of portable mode against native, from docs/data/reproducibility.json."""
    d = json.loads((DATA / "reproducibility.json").read_text())
    rows = ["| case (3 cycles) | native loop (s) | portable loop (s) | portable / native | native particle-steps/s |",
            "|---|---|---|---|---|"]
    for case, r in d["cost"].items():
        rows.append(f"| {case} | {r['native']['loop_s']:.2f} | {r['portable']['loop_s']:.2f} "
                    f"| {r['portable_over_native']:.3f} | {r['native']['particle_steps_per_s']:.3g} |")
    la, lb = d["load_before"], d["load_after"]
    rows.append("")
    rows.append(f"Best of 3 runs each, one core; load average {la[0]:.1f} before and {lb[0]:.1f} after.")
    return "\n".join(rows)


TABLES = {"bench_speed": table_bench_speed, "reproducibility": table_reproducibility,
          "portable_cost": table_portable_cost,
          "bench_threads": table_bench_threads, "ft_long_peer": table_ft_long_peer,
          "cases": table_cases, "peers": table_peers, "thesis_3_1": table_thesis_3_1,
          "spm_compare": table_spm_compare, "mechanism_orders": table_mechanism_orders,
          "damper_convergence": table_damper_convergence, "ft_dt_series": table_ft_dt_series,
          "poured_capacity": table_poured_capacity,
          "mesh_speed": table_mesh_speed, "mesh_steady": table_mesh_steady,
          "mesh_peers": table_mesh_peers, "mesh_ft_late": table_mesh_ft_late, "contact_cost": table_contact_cost,
          "mesh_vs_primitive": table_mesh_vs_primitive, "mesh_rc_ensemble": table_mesh_rc_ensemble,
          "ring_trends_peers": table_ring_trends_peers, "summary_keys": table_summary_keys,
          "summary_coupled_keys": table_summary_coupled_keys, "row_keys": table_row_keys,
          "spm_row_keys": table_spm_row_keys, "soften": table_soften,
          "harmonic_check": table_harmonic_check,
          "shaker_002": table_shaker_002,
          **_folder_tables("optimize_cable"), **_folder_tables("optimize_cable_mass")}
MARK = re.compile(r"(<!-- table:(?P<name>[a-z0-9_]+) -->\n)(?P<body>.*?)(<!-- /table:(?P=name) -->)", re.S)


def render(text: str) -> str:
    """The page with every marked table rebuilt."""
    def sub(m):
        name = m.group("name")
        if name not in TABLES:
            raise SystemExit(f"make_docs: no builder for table {name!r}")
        return m.group(1) + TABLES[name]().rstrip() + "\n" + m.group(4)
    return MARK.sub(sub, text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="fail if a page is out of date; write nothing")
    ap.add_argument("--peers", type=Path, help="store this peers.json (granudamp validate --peers) first")
    a = ap.parse_args(argv)
    if a.peers:
        shutil.copyfile(a.peers, DATA / "peers.json")
    stale = []
    for page in sorted(ROOT.glob("*.md")):
        text = page.read_text()
        new = render(text)
        if new != text:
            stale.append(page.name)
            if not a.check:
                page.write_text(new)
    if a.check and stale:
        print(f"make_docs: out of date: {', '.join(stale)} (run python3 docs/make_docs.py)", file=sys.stderr)
        return 1
    if not a.check:
        print(f"make_docs: {len(stale)} page(s) rewritten")
    return 0


if __name__ == "__main__":
    sys.exit(main())
