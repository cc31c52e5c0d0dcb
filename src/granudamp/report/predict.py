"""The report of a ``granudamp predict`` folder: the structure, load and map, the stepped sine, the modes, random.

It reads only what predict writes (``predict.json``, ``predict.png``,
``random.png``).
"""

from __future__ import annotations

from pathlib import Path

from .. import __version__
from .html import fmt, image_uri, read_json, render

_FIGURES = {"predict.png": "stepped sine, up and down, against the bare structure",
            "random.png": "random base acceleration: the attachment's acceleration PSD"}


def predict_page(folder) -> str:
    """The HTML report of a ``predict`` folder."""
    folder = Path(folder)
    d = read_json(folder / "predict.json")
    lo, hi = d["band_hz"]
    xl, xh = d["map_amplitudes_m"]
    inputs = [("case", d["case"]), ("structure", f"{d['structure']}, the damper at DOF {d['attach_dof']}"),
              ("container mass", f"{fmt(d['container_mass_kg'])} kg"),
              ("damper map", f"{d['map']}: {fmt(xl, 3)}–{fmt(xh, 3)} m at "
                             f"{', '.join(fmt(f, 4) for f in d['map_frequencies_hz'])} Hz"),
              ("band", f"{fmt(lo, 5)}–{fmt(hi, 5)} Hz")]
    sine = modes = random = None
    if "up_m" in d:
        load = d["load"]
        inputs.append(("load", f"base acceleration {fmt(load['base_acceleration_m_s2'])} m/s²"
                       if load["type"] == "base_harmonic" else f"{load['type']}: {fmt(load['force_n'])} N at "
                                                              f"DOF {load['dof']}"))
        jumps = d["jumps_up_hz"] + d["jumps_down_hz"]
        sine = [("frequencies", f"{len(d['frequency_hz'])}, solved in {fmt(d['solve_s'], 3)} s"),
                ("attachment peak, bare", f"{fmt(d['peak_bare_m'])} m"),
                ("attachment peak, with the damper", f"{fmt(d['peak_m'])} m"),
                ("peak reduction (bare over damped)", fmt(d["peak_reduction"], 4)),
                ("jumps", ", ".join(f"{fmt(j, 5)} Hz" for j in jumps) if jumps else "none")]
        modes = [[m["mode"], fmt(m["frequency_hz"], 5), fmt(m["structure_damping_ratio"], 3), fmt(m["peak_hz"], 5),
                  fmt(m["bare_peak_m"], 4), fmt(m["peak_m"], 4), fmt(m["added_damping_ratio"], 3),
                  fmt(m["equivalent_damping_ratio"], 3)] for m in d["modes"]]
    if "random" in d:
        r = d["random"]
        random = [("base acceleration, RMS over the band", f"{fmt(r['input_rms_m_s2'], 4)} m/s²"),
                  ("attachment acceleration RMS, bare", f"{fmt(r['bare_rms_acceleration_m_s2'], 4)} m/s²"),
                  ("attachment acceleration RMS, with the damper", f"{fmt(r['rms_acceleration_m_s2'], 4)} m/s²"),
                  ("attachment displacement RMS, bare / with the damper",
                   f"{fmt(r['bare_rms_m'], 4)} / {fmt(r['rms_m'], 4)} m"),
                  ("damper linearised at (√2 × RMS)", f"{fmt(r['linearised_at_m'], 4)} m"),
                  ("iterations, time", f"{r['iterations']}, {fmt(r['solve_s'], 3)} s")]
    figures = [(cap, image_uri(folder / name)) for name, cap in _FIGURES.items() if (folder / name).is_file()]
    sections = [("input", "Input")] + ([("sine", "Stepped sine")] if sine else []) \
        + ([("random", "Random")] if random else []) + [("figures", "Figures")]
    return render("predict", title=f"granudamp predict: {d['case']}", version=__version__, folder=str(folder),
                  subtitle="the structure's response with the damper, by harmonic balance on its apparent-mass map",
                  sections=sections, inputs=inputs, sine=sine, modes=modes, random=random, figures=figures)
