"""Rebuild the seeds' studies section of docs/studies.md from the stored rows under docs/data/studies/.

``python3 docs/make_studies.py`` reads each embedded study's full-size rows
(``docs/data/studies/<study>/rows/*.parquet``, written by
``granudamp sweep <study> --out docs/data/studies/<study>``), judges each seed
claim of :data:`CLAIMS` against them (agree, differ, or untested where the
points it reads are not all stored: a slice of a grid run first is judged),
and rewrites the text between the ``<!-- studies:scoreboard -->`` and ``<!-- studies:claims -->`` /
``<!-- studies:tables -->`` / ``<!-- studies:progress -->`` /
``<!-- studies:embedded -->`` markers: the
scoreboard, one line per claim (what the seed shows, what granudamp gives,
the verdict and the reason where known), one table per study of its stored
points, and what is left of every embedded study with the planner's CPU
hours for it (:func:`granudamp.studies.design.points_left`), and the list of
embedded studies with their full and quick sizes.  The figures go to
``docs/figures/studies/<study>/`` (``granudamp.studies.plots.plot_study``).
``--check`` writes nothing and fails if the page is out of date;
``--data DIR --page FILE`` point it elsewhere (the tests).
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import math
import os
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent
DATA = ROOT / "data" / "studies"
#: LIGGGHTS's rows at the decisive points of the claims that differ (benchmarks/peer_claims.py), one folder per study
PEER_DATA = ROOT / "data" / "peer_studies"
#: the verdicts, in the order the scoreboard counts them
VERDICTS = ("agree", "differ: both codes", "differ: granudamp alone", "differ: exact argument",
            "differ: RMS reading only", "seed inconsistent", "differ: no second code yet", "untested")
PAGE = ROOT / "studies.md"
FIGURES = ROOT / "figures" / "studies"


@dataclass(frozen=True)
class Claim:
    """One seed claim: on study ``study``, ``metric`` along ``axis`` does ``kind``.

    ``kind``:

    - ``"argmax"`` / ``"argmin"``: the optimum is at the grid point nearest
      ``value``, or within ``value = (lo, hi)``; otherwise the text says how far
      that point is from the optimum;
    - ``"rises"`` / ``"falls"``: from the first to the last value, by more than
      ``tol`` of the larger end (the page gives the change as a percentage of
      the first value, or as a factor when it is 2 or more); ``"flat"``: within
      ``tol``;
    - ``"peak_inside"``: the largest value is at neither end of the axis;
    - ``"trough"``: the value at the grid point nearest ``value`` is below both
      its neighbours;
    - ``"below"``: every value under ``value``; ``"within"``: every value in
      ``value = (lo, hi)``; ``"near"``: every value within ``tol`` (relative) of
      ``value``.

    ``at = (axis, value)`` judges only the points with that value; ``where =
    (axis, lo, hi)`` only those from ``lo`` to ``hi``; ``by = (axis, values)``
    judges the claim in each of those slices (``None``: every stored value) and
    agrees only where it holds in all of them.
    """

    study: str
    seed: str
    shows: str
    axis: str
    metric: str
    kind: str
    value: float | tuple | None = None
    tol: float = 0.1
    at: tuple | None = None
    where: tuple | None = None
    by: tuple | None = None
    reason: str = ""             # why they differ, where known
    note: str = ""               # what else the rows show, whatever the verdict
    #: where no second code can run it (the coupled cable): the seed's claim read on a measure an exact balance
    #: backs, (metric, kind, value): the particles' energy per cycle (the ledger closes to 1e-5), or the cable's motion
    reading: tuple = ()
    inconsistent: str = ""       # where the seed contradicts itself: the passage that says otherwise
    #: the same study with its contacts softened by a checked scale (its soften check stored beside its rows): it
    #: judges the claim where ``study``'s rows at full stiffness are incomplete, beside their paired difference
    softened: str = ""
    #: the same claim on another study that reads the seed another way (the other direction of shaking): judged
    #: beside, in the reason column, never counted
    alternative: tuple = ()      # (study, how it differs, in words)

    @property
    def sliced_axes(self) -> list[str]:
        """The axes its ``at``, ``where`` and ``by`` slice on."""
        return [s[0] for s in (self.at, self.where, self.by) if s]


HZ = "motion.frequency_hz"
FILL = "filling.fill_rate"
E = "energy_per_cycle_J"
R_MASS = "radius_at_constant_mass"
E_PP = "contact.particle_particle.restitution"
MU_PP = "contact.particle_particle.friction"
ABOVE_1HZ = (HZ, [2.0, 5.0, 10.0, 20.0])
PP_FILLS = (FILL, [0.2, 0.6, 0.8])
RADIUS, UNITS, SHAKER_PEAK = "particles.radius_m", "container.n_cavities", "peak_acceleration_g"
SHAKER_UNITS = ("at 85 % the multi unit's response jumps to the branch where the bed flies at 434 Hz on the way up "
                "(19.9 g); the single unit stays on the branch where it lifts off (5.05 g). The single unit holds 16 % "
                "more spheres at the same fill rate (no inner walls). At 60 % the multi unit is 3 % better, inside "
                "the maps' 2 SE. The harmonic balance gives the jump; the coupled DEM, from rest, cannot follow a "
                "sweep (docs/coupling.md)")

CLAIMS = [
    # [thesis] ch. 2: the ring damper alone (Table 2.3), efficiency η = energy per cycle / peak kinetic energy
    Claim("ring_amplitude_frequency", "[thesis] Fig. 2.8", "η is highest at small amplitude and high frequency "
          "(judged: at 20 Hz η falls with the amplitude)", "motion.amplitude_m", "efficiency", "falls", at=(HZ, 20.0)),
    Claim("ring_amplitude_frequency", "[thesis] §2.3.1, §2.3.6", "above 1 Hz η falls as the amplitude grows (2, 5, "
          "10 Hz; 20 Hz is the line above)", "motion.amplitude_m", "efficiency", "falls", by=(HZ, [2.0, 5.0, 10.0]),
          reason="at 2 Hz and 50 mm the peak acceleration is 0.8 g and the spheres do not lift off (η 4e-5); from "
                 "100 mm on η falls, 0.84 to 0.28"),
    Claim("ring_amplitude_frequency", "[thesis] §2.3.1", "at 0.5 Hz η is almost 0 at every amplitude (§2.3.6 says it "
          "rises, as at 1 Hz; judged: below 0.01)", "motion.amplitude_m", "efficiency", "below", 0.01, at=(HZ, 0.5)),
    Claim("ring_amplitude_frequency", "[thesis] §2.3.1, §2.3.6", "at 1 Hz η rises with the amplitude (judged up to "
          "the 400 mm where the same section puts its peak, the next line)",
          "motion.amplitude_m", "efficiency", "rises", at=(HZ, 1.0), where=("motion.amplitude_m", 0.05, 0.4)),
    Claim("ring_amplitude_frequency", "[thesis] §2.3.1", "at 1 Hz η peaks at A = 400 mm", "motion.amplitude_m",
          "efficiency", "argmax", 0.4, at=(HZ, 1.0)),
    Claim("ring_amplitude_frequency", "[thesis] §2.3.1", "collisions take 60-90 % of the dissipation (Fig. 2.10; "
          "judged at 20 Hz)", "motion.amplitude_m", "collision_share", "within", (0.6, 0.9), at=(HZ, 20.0),
          reason="YADE's share is its contact law's normal damping over the law's whole dissipation, on the peers' "
                 "RC from the same starts: friction and tangential damping take most of it in both codes (the "
                 "rolling law's plastic work, which YADE does not track, would lower YADE's share further); at "
                 "0.5 m YADE's two starts differ widely, hence its standard error there"),
    Claim("ring_amplitude_frequency", "[thesis] §2.3.6", "at A = 50 mm the optimum frequency is 10 Hz",
          HZ, "efficiency", "argmax", 10.0, at=("motion.amplitude_m", 0.05)),
    Claim("ring_amplitude_frequency", "[thesis] §2.3.6", "at A = 500 mm the optimum frequency is 1 Hz",
          HZ, "efficiency", "argmax", 1.0, at=("motion.amplitude_m", 0.5),
          reason="η is flat at 500 mm (0.26-0.32 from 1 to 20 Hz), so the optimum moves with differences of that "
                 "size"),
    # §2.3.2 lists five optima (0.147, 0.220, 0.220, 0.294, 0.294) for four frequencies: the ranges hold either way
    Claim("ring_particle_count", "[thesis] §2.3.2", "at 2 Hz the optimal fill is 0.147-0.220 (40-60 spheres)",
          "filling.count", "efficiency", "argmax", (40, 60), at=(HZ, 2.0)),
    Claim("ring_particle_count", "[thesis] §2.3.2", "at 5 Hz the optimal fill is 0.220 (60 spheres)",
          "filling.count", "efficiency", "argmax", 60, at=(HZ, 5.0),
          reason="a gap of a few % is inside what one run says: at 5 Hz, granudamp's runs of the base case from three "
                 "starts, on the mesh and the annulus, span 199-231 J per cycle (docs/validation.md)"),
    Claim("ring_particle_count", "[thesis] §2.3.2", "at 10 Hz the optimal fill is 0.220-0.294 (60-80 spheres)",
          "filling.count", "efficiency", "argmax", (60, 80), at=(HZ, 10.0)),
    Claim("ring_particle_count", "[thesis] §2.3.2", "at 20 Hz the optimal fill is 0.294 (80 spheres)",
          "filling.count", "efficiency", "argmax", 80, at=(HZ, 20.0)),
    Claim("ring_particle_count", "[thesis] §2.3.2", "the higher the frequency, the larger the optimal fill (2-20 Hz)",
          HZ, "optimal_count", "rises", where=(HZ, 2.0, 20.0)),
    Claim("ring_particle_count", "[thesis] §2.3.2", "at fill 0.441 (120 spheres) η peaks at 10 Hz", HZ, "efficiency",
          "argmax", 10.0, at=("filling.count", 120)),
    Claim("ring_radius_constant_mass", "[thesis] §2.3.3", "above 2 Hz η is highest at a diameter ratio of 0.45 "
          "(R 10 mm)", R_MASS, "efficiency", "argmax", 0.01, by=(HZ, [5.0, 10.0, 20.0])),
    Claim("ring_radius_constant_mass", "[thesis] §2.3.3", "above 2 Hz η has a trough at a diameter ratio of 0.54 "
          "(R 12 mm, the spheres block)", R_MASS, "efficiency", "trough", 0.012, by=(HZ, [5.0, 10.0, 20.0])),
    Claim("ring_radius_constant_mass", "[thesis] §2.3.3", "at low frequency (2 Hz) η falls as the diameter grows",
          R_MASS, "efficiency", "falls", at=(HZ, 2.0)),
    Claim("ring_restitution", "[thesis] §2.3.6", "η falls as the restitution rises, at every frequency", E_PP,
          "efficiency", "falls", by=ABOVE_1HZ,
          reason="at 2 Hz (1.6 g) the collision share falls from 0.51 to 0 over the axis while η stays: friction "
                 "takes the dissipation over"),
    Claim("ring_restitution", "[thesis] §2.3.4", "at a restitution of 1 η is almost 0 at every frequency (judged: "
          "below a tenth of its value at 0.001)", E_PP, "efficiency", "falls", tol=0.9, by=ABOVE_1HZ,
          reason="friction (μ 0.5) still dissipates at e = 1; LIGGGHTS on the same starts keeps 0.81 of its e = 0.2 "
                 "value at 5 Hz, granudamp 0.83 (docs/validation.md, the ring's trends in both codes)"),
    Claim("ring_friction", "[thesis] §2.3.5", "η is highest at friction 0, at every frequency", MU_PP, "efficiency",
          "argmax", 0.0, by=ABOVE_1HZ,
          reason="without friction the bed locks into going round the annulus once a cycle and hardly collides; "
                 "LIGGGHTS on the same starts does the same and loses 57 % of its μ 0.5 dissipation at 5 Hz "
                 "(docs/validation.md, the ring's trends in both codes)"),
    Claim("ring_friction", "[thesis] §2.3.5", "from friction 0.25 (0.2 here, Table 2.3) to 1 η barely changes "
          "(judged: within 15 %)", MU_PP, "efficiency", "flat", tol=0.15, where=(MU_PP, 0.2, 1.0), by=ABOVE_1HZ,
          reason="LIGGGHTS falls too at 5 Hz, 15 % from μ 0.2 to 1 (granudamp on the same mesh 19 %; "
                 "docs/validation.md)"),
    Claim("ring_friction", "[thesis] §2.3.5", "the collision share of the dissipation falls as friction rises",
          MU_PP, "collision_share", "falls", by=ABOVE_1HZ),
    # [seed003]: the pipe clamp ("total energy dissipated" over a run of fixed length)
    Claim("pipe_clamp_fill_rate_horizontal", "[seed003] §3.4.1", "the energy dissipated peaks at a fill rate of "
          "60 % (shaken horizontally across the pipe, as the seed's §3.5.1 and §4 describe)",
          FILL, E, "argmax", 0.6, alternative=("pipe_clamp_fill_rate", "shaken vertically"),
          note="the seed's 100 % (2030 spheres) is 90 % of the 2246 that pour into these cavities (docs/case-file.md):"
               " here its bed still has room for 216 more"),
    Claim("pipe_clamp_size", "[seed003] §3.4.2", "at each fill, the energy falls as the spheres grow",
          "particles.radius_m", E, "falls", by=("fill_ratio_by_count", None), softened="pipe_clamp_size_soft",
          reason="at fill 0.3471 the rows at full stiffness rise too, from radius 1.25 to 2 mm; the scale changes "
                 "most the beds of a few hundred large spheres (the paired change above), so the twin's verdict "
                 "rests on the smaller spheres, where no full-stiffness row exists"),
    Claim("pipe_clamp_density", "[seed003] §3.4.3", "at each fill, denser spheres dissipate more",
          "particles.material.density_kg_m3", E, "rises", by=PP_FILLS),
    Claim("pipe_clamp_restitution", "[seed003] §3.4.4", "at each fill, the energy falls as the restitution rises",
          E_PP, E, "falls", by=PP_FILLS,
          reason="the collisions' share of the dissipation (collision_share in the table) falls as the restitution "
                 "rises, at each fill, and friction takes over the difference: the total hardly changes"),
    Claim("pipe_clamp_friction", "[seed003] §3.4.5", "the energy rises with friction (judged at each of the study's "
          "fills)", MU_PP, E, "rises", by=PP_FILLS),
    Claim("pipe_clamp_cavities_horizontal", "[seed003] §3.4.6", "at each fill, the energy peaks with 4 cavities "
          "(shaken horizontally across the pipe)", "container.n_cavities", E, "argmax", 4, by=PP_FILLS,
          alternative=("pipe_clamp_cavities", "shaken vertically"),
          inconsistent="granudamp's energy is highest with 6 cavities at each fill, as the seed's own conclusion 3 has "
                 "it (the energy increases with the number of cavities)"),
    Claim("pipe_clamp_excitation", "[seed003] §3.5.1", "the energy dissipated in a given time rises with the frequency "
          "(judged at 2 mm: energy per cycle x f)", HZ, "power_W", "rises", at=("motion.amplitude_m", 0.002)),
    Claim("pipe_clamp_excitation", "[seed003] §3.5.2", "the energy dissipated rises with the amplitude (judged at "
          "50 Hz)", "motion.amplitude_m", E, "rises", at=(HZ, 50.0)),
    # [seed002]: the aircraft pipe clamp (fill rate = fraction of the poured capacity)
    Claim("aircraft_amplitude_fill_rate", "[seed002] Figs. 6-7", "at A = 1 mm the optimal fill rate of 3 mm spheres "
          "is 90-100 % of the poured capacity", FILL, E, "argmax", (0.9, 1.0), at=("motion.amplitude_m", 0.001)),
    Claim("aircraft_amplitude_fill_rate", "[seed002] Fig. 7(b)", "the optimal fill rate falls as the amplitude grows",
          "motion.amplitude_m", "optimal_fill_rate", "falls"),
    Claim("aircraft_amplitude_fill_rate", "[seed002] Fig. 7(a)", "at every fill rate, the energy rises with the "
          "amplitude", "motion.amplitude_m", E, "rises", by=(FILL, None)),
    Claim("aircraft_fill_rate_size", "[seed002] Fig. 6", "at A = 1 mm the optimal fill rate of 1 mm spheres is "
          "85-100 %", FILL, E, "argmax", (0.85, 1.0), at=("particles.radius_m", 0.0005)),
    Claim("aircraft_fill_rate_size", "[seed002] Fig. 6", "at A = 1 mm the optimal fill rate of 2 mm spheres is "
          "75-97 %", FILL, E, "argmax", (0.75, 0.97), at=("particles.radius_m", 0.001)),
    Claim("aircraft_fill_rate_size", "[seed002] Fig. 6", "at A = 1 mm the optimal fill rate of 3 mm spheres is "
          "90-100 %", FILL, E, "argmax", (0.9, 1.0), at=("particles.radius_m", 0.0015)),
    # [seed002]'s shaker test (Fig. 9): the pipe's peak acceleration over the sweep, from the clamp's maps by harmonic
    # balance (benchmarks/shaker_002.py); the test's optimum is the least peak acceleration
    *(Claim("shaker_002", "[seed002] Fig. 9", f"in the shaker test the best fill rate of {d} mm spheres is {best} % "
            "(single and multi unit)", FILL, SHAKER_PEAK, "argmin", best / 100, at=(RADIUS, d / 2e3),
            by=(UNITS, [2, 6])) for d, best in ((1, 94.9), (2, 94.9), (3, 97.9))),
    Claim("shaker_002", "[seed002] Fig. 9", "1 and 2 mm spheres reduce the vibration more than 3 mm (the least peak "
          "over the fill rates)", RADIUS, "best_peak_acceleration_g", "argmax", 0.0015, by=(UNITS, [2, 6])),
    *(Claim("shaker_002", "[seed002] Fig. 9", f"{d} mm spheres: the multi unit reduces the vibration more than the "
            "single unit away from the optimal fill rate (60 and 85 %)", FILL, "multi_over_single_peak", "below",
            1.0, at=(RADIUS, d / 2e3), where=(FILL, 0.6, 0.85), reason=SHAKER_UNITS if d == 3 else "")
      for d in (1, 2, 3)),
    # [seed004]: the shaft damper, Table 4 (the trend of the total energy consumed, TEC)
    Claim("shaft_rotation", "[seed004] Table 4", "the damping peaks at 90 rpm", "motion.rotation_rpm", E, "argmax",
          90.0, reason="the seed's mechanism, spheres held to the wall by the centrifugal force, sets in near "
                       "ω²r/g = 1 at the sphere centres (r 55 mm): 0.50 at 90 rpm, 0.89 at 120, 1.38 at 150; "
                       "granudamp's energy falls only after 120 rpm"),
    Claim("shaft_mass_ratio", "[seed004] Table 4", "the damping peaks at a mass ratio of 5 %", "filling.mass_ratio", E,
          "argmax", 0.05),
    Claim("shaft_amplitude", "[seed004] Table 4", "the damping basically keeps constant with the amplitude "
          "(judged: within 15 %)", "motion.amplitude_m", E, "flat", tol=0.15),
    Claim("shaft_radius", "[seed004] Table 4", "the damping decreases slightly as the spheres grow",
          "particles.radius_m", E, "falls", tol=0.02),
    Claim("shaft_frequency", "[seed004] Table 4", "the damping increases slightly with the frequency (judged: energy "
          "per cycle x f)", HZ, "power_W", "rises", tol=0.02),
    Claim("shaft_frequency", "[seed004] Fig. 12", "the same over the 3-8 Hz of its Fig. 12", HZ, "power_W", "rises",
          tol=0.02, where=(HZ, 3.0, 8.0)),
    Claim("shaft_length", "[seed004] Table 4", "the damping first increases and then decreases with the cavity length",
          "container.length_m", E, "peak_inside",
          inconsistent="the seed's own text on its Fig. 18 says the TEC rises with the length and levels off, as here "
                 "(0.151, 0.147, 0.156 J from 55 to 75 mm)"),
    # [seed001]: the cable with the ring damper at midspan (normalized response: RMS with / without damper)
    Claim("cable_fill_ratio", "[seed001] Fig. 7(a)", "the response is lowest at a fill ratio of 0.294-0.441 (80-120 "
          "spheres)", "filling.count", "normalized_response", "argmin", (80, 120)),
    Claim("cable_restitution", "[seed001] Fig. 7(c)", "the response is lowest (best damping) at a restitution of about "
          "0.8", E_PP, "normalized_response", "argmin", 0.8, reading=(E, "argmax", 0.8),
          reason="the restitution changes the impact spikes the RMS acceleration counts more than the cable's "
                 "motion: see the two lines below"),
    Claim("cable_restitution", "[seed001] Fig. 7(c)", "the same, read by the midspan displacement (not the seed's "
          "reading)", E_PP, "displacement_normalized_response", "argmin", 0.8),
    Claim("cable_restitution", "[seed001] Fig. 7(c)", "the same, read by the low-pass acceleration (not the seed's "
          "reading)", E_PP, "lowpass_normalized_response", "argmin", 0.8),
    Claim("cable_friction", "[seed001] Fig. 7(d)", "the response is lowest at friction 0", MU_PP,
          "normalized_response", "argmin", 0.0,
          note="μ 0 dissipates the least (energy per cycle in the table below) and is the worst by the two "
               "readings below: its RMS acceleration is the lowest because it makes fewer impact spikes"),
    Claim("cable_friction", "[seed001] Fig. 7(d)", "the same, read by the midspan displacement (not the seed's "
          "reading)", MU_PP, "displacement_normalized_response", "argmin", 0.0, reading=(E, "argmax", 0.0)),
    Claim("cable_friction", "[seed001] Fig. 7(d)", "the same, read by the low-pass acceleration (not the seed's "
          "reading)", MU_PP, "lowpass_normalized_response", "argmin", 0.0, reading=(E, "argmax", 0.0)),
    Claim("cable_friction", "[seed001] Fig. 7(d)", "from friction 0 to 1 the response lies between 0.68 and 0.84",
          MU_PP, "normalized_response", "within", (0.68, 0.84),
          reading=("displacement_normalized_response", "within", (0.68, 0.84)),
          reason="only μ 0.2 is outside, by its high-frequency part: its low-pass response is the best of the five"),
    Claim("cable_radius_ratio", "[seed001] Fig. 7(b)", "smaller spheres at the same fill damp more: 0.70, 0.71, 0.73 "
          "at λ 0.727, 0.818, 0.909 (R 16-20 mm)", R_MASS, "normalized_response", "rises", tol=0.02,
          where=(R_MASS, 0.016, 0.02)),
    Claim("cable_radius_ratio", "[seed001] Fig. 7(b)", "the response is worst at λ 0.545-0.636 (R 12-14 mm), where "
          "the spheres clog", R_MASS, "normalized_response", "argmax", (0.012, 0.014),
          reading=(E, "argmin", (0.012, 0.014))),
    Claim("cable_amplitude", "[seed001] Fig. 5(b)", "the normalized response hardly changes from 50 to 500 mm",
          "load.amplitude", "normalized_response", "flat", tol=0.15),
    Claim("cable_frequency", "[seed001] Fig. 5(a)", "the response falls as the frequency rises",
          "load.frequency_hz", "normalized_response", "falls",
          reading=("displacement_normalized_response", "falls", None),
          reason="the response peaks at 12 Hz, 0.2 Hz from the 7th mode of the cable with the container (12.21 Hz, "
                 "`Structure.natural_frequencies_hz`)"),
    Claim("cable_frequency", "[thesis] §2.4.2", "at 20 Hz the normalized response reaches 0.725 (judged: within 10 %)",
          "load.frequency_hz", "normalized_response", "near", 0.725, at=("load.frequency_hz", 20.0)),
    Claim("cable_frequency", "[seed001] conclusion 1", "the damper halves the response (RMS acceleration); "
          "judged at 20 Hz, 100 mm: below 0.55", "load.frequency_hz", "normalized_response", "below", 0.55,
          at=("load.frequency_hz", 20.0),
          inconsistent="the seed's own Fig. 7(b) gives 0.73 and the thesis 0.725 for this same configuration"),
    Claim("cable_time_1hz", "[seed001] Fig. 4", "at 1 Hz the response falls below 0.7 after 1 s (0.40 at 4.2 s); "
          "whole run here, both tensions", "structure.tension_n", "normalized_response", "below", 0.7,
          reading=("displacement_normalized_response", "below", 0.7),
          reason="no second code runs the coupled cable; at 1 Hz the midspan accelerates at about 1 g and the "
                 "spheres barely lift off (docs/coupling.md): the cable's own motion, which its exact string modes "
                 "carry, stays within 3 % of the bare cable's (the reading beside)"),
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
    """Per amplitude, the fill rate of the largest energy per cycle ([seed002] Fig. 7(b))."""
    best = ok.loc[ok.groupby("motion.amplitude_m")["energy_per_cycle_J"].idxmax()]
    return best.assign(optimal_fill_rate=best["filling.fill_rate"])


def _optimal_count(ok):
    """Per frequency, the sphere count of the largest efficiency ([thesis] §2.3.2)."""
    best = ok.loc[ok.groupby(HZ)["efficiency"].idxmax()]
    return best.assign(optimal_count=best["filling.count"])


def _power(ok):
    """Energy dissipated per second (W): per cycle times the frequency, the seeds' total over a fixed time."""
    return ok.assign(power_W=ok["energy_per_cycle_J"] * ok[HZ])


def _best_peak(ok):
    """Per sphere size and clamp, the least peak acceleration over the fill rates ([seed002] Fig. 9)."""
    best = ok.loc[ok.groupby([RADIUS, UNITS])[SHAKER_PEAK].idxmin()]
    return best.assign(best_peak_acceleration_g=best[SHAKER_PEAK])


def _multi_over_single(ok):
    """Per fill rate, the multi unit's peak acceleration over the single unit's (below 1: the multi unit is better)."""
    p = ok.pivot_table(index=FILL, columns=UNITS, values=SHAKER_PEAK)
    if 6 not in p or 2 not in p:
        return ok.iloc[0:0]
    return (p[6] / p[2]).dropna().rename("multi_over_single_peak").reset_index()


#: Metrics derived from a study's rows (one row per value of the claim's axis).
DERIVED = {"optimal_fill_rate": _optimal_fill_rate, "optimal_count": _optimal_count, "power_W": _power,
           "best_peak_acceleration_g": _best_peak, "multi_over_single_peak": _multi_over_single}


def _change_text(lo: float, hi: float) -> str:
    """From ``lo`` to ``hi`` as a reader counts it: a percentage of ``lo``, or the factor when it is 2 or more."""
    if lo == 0 or lo * hi < 0:
        return f"{_fmt(hi - lo)} in all"
    r = hi / lo
    return f"x{r:.3g}" if r >= 2.0 or r <= 0.5 else f"{100 * (r - 1):+.0f} %"


def _same(col, value):
    return (col - value).abs() < 1e-12


def study_design(meta) -> list[dict] | None:
    """The parameter combinations of a stored study's grid (axis key -> value), or None when unknown.

    Read from the study it names (``source`` in ``study.json``: an embedded name or a
    TOML path), or from its ``design`` where the rows come from no study (the shaker test's,
    solved on maps); None when that cannot be loaded, and then a claim is judged only on
    a complete study.
    """
    from granudamp.core.errors import CaseError
    from granudamp.studies import load_study

    if meta and meta.get("design"):     # rows not made by a sweep (the shaker test's, from its maps): the grid stored
        return [dict(p) for p in meta["design"]]
    if not meta or not meta.get("source"):
        return None
    try:
        return load_study(meta["source"], quick=bool(meta.get("quick"))).design()
    except (CaseError, OSError):
        return None


def _reads(claim: Claim, params: dict) -> bool:
    """Whether a claim's judgement reads the point with these axis values (its at, where and by)."""
    def near(a, b):
        return abs(float(a) - float(b)) < 1e-12
    if claim.at is not None and not near(params[claim.at[0]], claim.at[1]):
        return False
    if claim.where is not None:
        axis, lo, hi = claim.where
        if not lo - 1e-12 <= params[axis] <= hi + 1e-12:
            return False
    if claim.by is not None and claim.by[1] is not None:
        return any(near(params[claim.by[0]], v) for v in claim.by[1])
    return True


def _missing(claim: Claim, df, meta, grid) -> str | None:
    """Why the points a claim reads are not all stored (None when they are).

    With the study's ``grid`` known, only the points the claim reads must be there, so a
    slice run first (``granudamp sweep --only``) is judged; without it, the whole study.
    """
    whole = None if len(df) >= meta["n_points"] else f"{len(df)} of {meta['n_points']} points stored"
    axes = list(grid[0]) if grid else []
    if not axes or any(a not in df for a in axes) or any(a not in axes for a in claim.sliced_axes):
        return whole
    stored = {tuple(round(float(r[a]), 12) for a in axes) for _, r in df[axes].iterrows()}
    wanted = [p for p in grid if _reads(claim, p)]
    have = sum(tuple(round(float(p[a]), 12) for a in axes) in stored for p in wanted)
    if have == len(wanted):
        return None
    if len(wanted) == meta["n_points"]:
        return f"{have} of {len(wanted)} points stored"
    return f"{have} of the {len(wanted)} points it reads stored ({len(df)} of {meta['n_points']} in the study)"


def _select(claim: Claim, df):
    """The rows of ``df`` on the claim's slice (``at``) and range (``where``)."""
    if claim.at is not None:
        df = df[_same(df[claim.at[0]], claim.at[1])]
    if claim.where is not None:
        axis, lo, hi = claim.where
        df = df[(df[axis] >= lo - 1e-12) & (df[axis] <= hi + 1e-12)]
    return df


def judge(claim: Claim, df, meta, grid: list[dict] | None = None) -> tuple[str, str]:
    """(verdict, what granudamp gives) for one claim; untested when the points it reads are not all stored.

    ``grid`` is the study's design (:func:`study_design`); without it every point of the
    study must be stored.
    """
    if df is None:
        return "untested", "no full-size rows stored"
    why = _missing(claim, df, meta, grid)
    if why:
        return "untested", why
    for axis in claim.sliced_axes:
        if axis not in df:
            return "untested", f"no axis {axis}"
    sel = _select(claim, df)
    ok = sel[sel["status"] == "ok"] if "status" in sel else sel
    steady = ""
    if "steady" in ok:
        steady = f"; {int(ok['steady'].fillna(False).astype(bool).sum())} of {len(ok)} steady"
    if claim.by is None:
        verdict, text = _judge_slice(claim, ok)
        return verdict, text + ("" if verdict == "untested" else steady)
    axis, values = claim.by
    values = sorted(ok[axis].unique()) if values is None else values
    parts = [(v, *_judge_slice(claim, ok[_same(ok[axis], v)])) for v in values]
    if any(verdict == "untested" for _, verdict, _ in parts):
        return "untested", "; ".join(f"at {_fmt(v)}: {t}" for v, verdict, t in parts if verdict == "untested")
    held = sum(verdict == "agree" for _, verdict, _ in parts)
    text = f"holds at {held} of {len(parts)}"
    if len(parts) <= 4:
        text += ": " + "; ".join(f"at {_fmt(v)}: {t}{'' if verdict == 'agree' else ' (not)'}"
                                 for v, verdict, t in parts)
    elif held < len(parts):      # many slices: only those where it does not hold
        text += "; not at " + "; ".join(f"{_fmt(v)}: {t}" for v, verdict, t in parts if verdict != "agree")
    return ("agree" if held == len(parts) else "differ"), text + steady


def _judge_slice(claim: Claim, ok) -> tuple[str, str]:
    """(verdict, text) of one claim on the ok rows of one slice."""
    if claim.metric in DERIVED and len(ok):
        ok = DERIVED[claim.metric](ok)
    need = 1 if claim.kind in ("below", "within", "near") else 3 if claim.kind in ("trough", "peak_inside") else 2
    if claim.metric not in ok or len(ok) < need or ok[claim.metric].isna().any():
        return "untested", f"{len(ok)} ok point(s) with {claim.metric}"
    g = ok.groupby(claim.axis)[claim.metric].mean().sort_index()
    xs, ys = list(g.index), list(g.values)
    if claim.kind in ("argmax", "argmin", "peak_inside"):
        extreme = min(ys) if claim.kind == "argmin" else max(ys)
        best = xs[ys.index(extreme)]
        span = (max(ys) - min(ys)) / max(abs(max(ys)), abs(min(ys)), 1e-300)
        text = f"optimum at {_fmt(best)} ({_fmt(extreme)})"
        if claim.kind == "peak_inside":
            return ("agree" if best not in (xs[0], xs[-1]) else "differ"), text
        lo, hi = claim.value if isinstance(claim.value, tuple) else (claim.value, claim.value)
        inside = [k for k in range(len(xs)) if lo <= xs[k] <= hi] or \
            [min(range(len(xs)), key=lambda k: abs(xs[k] - 0.5 * (lo + hi)))]
        near = max(inside, key=lambda k: ys[k]) if claim.kind == "argmax" else min(inside, key=lambda k: ys[k])
        gap = abs(ys[near] - extreme) / max(abs(extreme), 1e-300)
        if xs[near] != best:
            text += f"; {100 * gap:.0f} % {'below' if claim.kind == 'argmax' else 'above'} it at {_fmt(xs[near])}"
        if span < 0.05:          # a flat line: say so, the optimum then rests on differences that small
            text += f"; all within {100 * span:.1g} %"
        return ("agree" if xs[near] == best else "differ"), text
    if claim.kind == "trough":
        k = min(range(len(xs)), key=lambda i: abs(xs[i] - claim.value))
        left, right = ys[k - 1] if k > 0 else None, ys[k + 1] if k + 1 < len(ys) else None
        text = ", ".join(f"{_fmt(ys[i])} at {_fmt(xs[i])}" for i in range(max(0, k - 1), min(len(xs), k + 2)))
        holds = left is not None and right is not None and ys[k] < left and ys[k] < right
        return ("agree" if holds else "differ"), text
    if claim.kind in ("below", "within", "near"):
        text = ", ".join(f"{_fmt(y)} at {_fmt(x)}" for x, y in zip(xs, ys))
        if claim.kind == "below":
            holds = max(ys) < claim.value
        elif claim.kind == "within":
            holds = claim.value[0] <= min(ys) and max(ys) <= claim.value[1]
        else:
            holds = all(abs(y - claim.value) <= claim.tol * abs(claim.value) for y in ys)
        return ("agree" if holds else "differ"), text
    lo, hi = ys[0], ys[-1]
    change = (hi - lo) / max(abs(lo), abs(hi), 1e-300)      # the verdict's measure: of the larger end
    text = f"{_fmt(lo)} at {_fmt(xs[0])} to {_fmt(hi)} at {_fmt(xs[-1])} ({_change_text(lo, hi)})"
    if claim.kind in ("rises", "falls"):
        ends = change > claim.tol if claim.kind == "rises" else change < -claim.tol
        against = _against(claim, ok, xs, ys)
        if ends and against:
            return "differ", text + f"; not point by point: {against}"
        return ("agree" if ends else "differ"), text
    if claim.kind == "flat":
        spread = (max(ys) - min(ys)) / max(abs(max(ys)), abs(min(ys)), 1e-300)
        if abs(change) <= claim.tol < spread:
            return "differ", text + f"; not at every point: {_fmt(min(ys))} to {_fmt(max(ys))} ({100 * spread:.0f} %)"
        return ("agree" if abs(change) <= claim.tol else "differ"), text
    raise ValueError(f"{claim.study}: unknown claim kind {claim.kind!r}")


#: metrics whose per-run standard error follows from the spread of the counted cycles' energy
_ENERGY_METRICS = ("energy_per_cycle_J", "efficiency", "power_W")


def point_se(claim: Claim, ok, xs) -> list | None:
    """The standard error of the claim's metric at each axis value ``xs``, or None where no row says it.

    Several rows at a value (starts, seeds): their standard error of the mean. One row: for the
    energy metrics, the counted cycles' spread over the square root of their count, scaled to
    the metric.
    """
    se = []
    for x in xs:
        g = ok[_same(ok[claim.axis], x)]
        v = g[claim.metric].to_numpy(float)
        if len(v) > 1:
            se.append(float(v.std(ddof=1) / math.sqrt(len(v))))
        elif claim.metric in _ENERGY_METRICS and {"steady_energy_per_cycle_std_J", "steady_cycles"} <= set(g) \
                and g["steady_cycles"].notna().all() and float(g["energy_per_cycle_J"].iloc[0]) != 0:
            rel = float(g["steady_energy_per_cycle_std_J"].iloc[0]) / math.sqrt(float(g["steady_cycles"].iloc[0])) \
                / abs(float(g["energy_per_cycle_J"].iloc[0]))
            se.append(abs(float(v[0])) * rel)
        else:
            return None
    return se


def _against(claim: Claim, ok, xs, ys) -> str:
    """Where a rising (falling) line goes the other way between neighbours by more than the noise allows, or "".

    The allowance: two standard errors of the difference (:func:`point_se`), and at least the
    claim's own tolerance of the largest value, the change its ends must exceed.
    """
    sign = 1.0 if claim.kind == "rises" else -1.0
    se = point_se(claim, ok, xs)
    top = max(abs(y) for y in ys)
    worst, where = 0.0, ""
    for i in range(len(ys) - 1):
        back = -sign * (ys[i + 1] - ys[i])
        noise_abs = 2 * math.hypot(se[i], se[i + 1]) if se is not None else 0.0
        allow = max(noise_abs, claim.tol * top)
        if back > allow and back - allow > worst:
            worst = back - allow
            noise = "2 SE" if noise_abs > claim.tol * top else f"the {100 * claim.tol:.0f} % tolerance"
            where = (f"{'falls' if sign > 0 else 'rises'} from {_fmt(ys[i])} at {_fmt(xs[i])} to {_fmt(ys[i + 1])} "
                     f"at {_fmt(xs[i + 1])}, beyond {noise}")
    return where


def read_peer(study: str, peers: Path = PEER_DATA):
    """The peer's stored rows of a study, or None: every ``peers/<study>/<source>.csv`` (the axes, the metrics,
    ``code``, ``start``), one per script that made them, together."""
    import pandas as pd

    files = sorted((peers / study).glob("*.csv"))
    return pd.concat([pd.read_csv(f).assign(source=f.stem) for f in files], ignore_index=True) if files else None


def judge_peer(claim: Claim, peer, ours=None) -> tuple[str, str] | None:
    """(verdict, what the peer gives) on the peer's rows of the claim, read as granudamp's are; None where none.

    The peer runs only the decisive points (the seed's optimum and granudamp's, on one or two of
    the claim's slices), so the claim is judged on the slices it has, over the points it has,
    each the mean over its starts, with its standard error.  With granudamp's rows ``ours``, a
    slice counts only where granudamp, on the peer's own points there, differs from the seed too:
    the peer's agreement elsewhere decides nothing.  Each source file's peer code (LIGGGHTS; YADE
    for the collision share, which LIGGGHTS does not break down) is judged on the rows that have
    the claim's metric; that source's rows of ``code`` granudamp (the same starts in granudamp)
    are shown beside, never judged.
    """
    if peer is None or claim.axis not in peer or claim.metric not in peer and claim.metric not in DERIVED:
        return None
    if "code" not in peer:
        peer = peer.assign(code="liggghts")
    if "source" not in peer:
        peer = peer.assign(source="rows")
    if claim.metric in peer:
        peer = peer[peer[claim.metric].notna()]
    parts = []
    for (source, code), rows in peer[peer["code"] != "granudamp"].groupby(["source", "code"], sort=True):
        same = peer[(peer["source"] == source) & (peer["code"] == "granudamp")]
        got = _judge_peer_code(claim, rows, same, ours)
        parts += [(v, verdict, text if code == "liggghts" else f"{code.upper()}: {text}") for v, verdict, text in got]
    if not parts:
        return None
    held = all(verdict == "agree" for _, verdict, _ in parts)
    return ("agree" if held else "differ"), "; ".join(t for _, _, t in parts)


def _judge_peer_code(claim: Claim, peer, same_starts, ours) -> list[tuple]:
    """(slice value, verdict, text) for each decisive slice of one peer code's rows (:func:`judge_peer`)."""
    if any(axis not in peer for axis in claim.sliced_axes):
        return []
    sel = _select(claim, peer)
    same_starts = _select(claim, same_starts)
    slices = [(None, sel)]
    if claim.by is not None:
        axis, values = claim.by
        have = sorted(sel[axis].unique())
        slices = [(v, sel[_same(sel[axis], v)]) for v in have if values is None or any(abs(v - w) < 1e-12
                                                                                       for w in values)]

    mine = None
    if ours is not None:
        mine = _select(claim, ours[ours["status"] == "ok"] if "status" in ours else ours)
    parts = []
    for v, part in slices:
        if part[claim.axis].nunique() < 2 and claim.kind not in SINGLE_POINT_KINDS:
            continue
        verdict, text = _judge_slice(claim, _mean_over_starts(part))
        if verdict == "untested":
            continue
        if mine is not None:
            # decisive only where granudamp, on the peer's own points of this slice, differs from the seed too
            ours_here = mine if v is None else mine[_same(mine[claim.by[0]], v)]
            theirs = part[claim.axis].to_numpy(float)
            on_points = ours_here[[bool(np.any(np.abs(theirs - x) < 1e-12)) for x in ours_here[claim.axis]]]
            if _judge_slice(claim, on_points)[0] != "differ":
                continue
        here = f"{'' if v is None else f'at {_fmt(v)}: '}{_points_text(claim, part)}"
        ours_same = same_starts if v is None else same_starts[_same(same_starts[claim.by[0]], v)] \
            if len(same_starts) else same_starts
        if len(ours_same) and claim.metric in ours_same:
            here += f"; granudamp from the same starts: {_points_text(claim, ours_same)}"
        parts.append((v, verdict, here))
    return parts


def reread(claim: Claim, df, meta, grid) -> tuple[str, str] | None:
    """The claim judged on its ``reading`` (another metric of granudamp's own rows), or None where it has none."""
    if not claim.reading:
        return None
    metric, kind, value = claim.reading
    verdict, text = judge(dataclasses.replace(claim, metric=metric, kind=kind, value=value, reading=()), df, meta, grid)
    return verdict, f"by `{metric}`: {text}"


#: columns of a peer's rows that are not the study's axes
_PEER_COLUMNS = {"code", "source", "start", "cycles", "cycles_run", "wall_s", "energy_per_cycle_J", "efficiency",
                 "collision_share", "n_particles"}
#: claim kinds a single point can judge (the others compare points)
SINGLE_POINT_KINDS = ("below", "within", "near")


def _mean_over_starts(rows):
    """One row per point (the study's axis values): the mean of its starts, as a full-size row is one run."""
    axes = [c for c in rows.columns if c not in _PEER_COLUMNS]
    return rows.groupby(axes, as_index=False, dropna=False).mean(numeric_only=True)   # a source may lack an axis


def _points_text(claim: Claim, rows) -> str:
    """``mean ± SE at x`` for each point of the claim's axis, over its starts (a derived metric: of the means)."""
    if claim.metric in DERIVED:
        d = DERIVED[claim.metric](_mean_over_starts(rows)).sort_values(claim.axis)
        return ", ".join(f"{_fmt(y)} at {_fmt(x)}" for x, y in zip(d[claim.axis], d[claim.metric]))
    metric = claim.metric
    xs = sorted(rows[claim.axis].unique())
    se = point_se(claim, rows, xs)
    means = [float(rows[_same(rows[claim.axis], x)][metric].mean()) for x in xs]
    starts = int(rows.groupby(claim.axis).size().min())
    return ", ".join(f"{_fmt(m)}" + (f" ± {se[i]:.2g}" if se is not None else "") + f" at {_fmt(x)}"
                     for i, (x, m) in enumerate(zip(xs, means))) + f" ({starts} start{'s' if starts != 1 else ''})"


def attribute(claim: Claim, verdict: str, peer_result, reading=None) -> str:
    """The verdict a designer reads: granudamp's, and where it differs from the seed, what backs whom.

    A second code at the claim's decisive points decides it (both codes, or granudamp alone); with
    no second code (the coupled cable), the claim re-read on a measure an exact balance backs: if
    the seed's claim holds there, only the seed's RMS reading differs; if not, the exact argument
    backs granudamp.
    """
    if verdict != "differ":
        return verdict
    if claim.inconsistent:
        return "seed inconsistent"
    if peer_result is not None:
        return "differ: granudamp alone" if peer_result[0] == "agree" else "differ: both codes"
    if reading is not None and reading[0] in ("agree", "differ"):
        return "differ: RMS reading only" if reading[0] == "agree" else "differ: exact argument"
    return "differ: no second code yet"


def stiffness_scales(df) -> list[float]:
    """The contact stiffness scales of a study's rows (``case_json``), smallest first; [1.0] where none is set."""
    import json as _json

    if df is None or "case_json" not in df:
        return [1.0]
    return sorted({float(_json.loads(j).get("contact", {}).get("stiffness_scale", 1.0)) for j in df["case_json"]})


def softened_note(df, study: str) -> str:
    """'contacts ×s (`study`, ...): ' for a study whose contacts are softened, '' at full stiffness: never silent."""
    scales = stiffness_scales(df)
    if scales == [1.0]:
        return ""
    return f"contacts ×{'/'.join(f'{s:g}' for s in scales)} (`{study}`, its soften check beside it): "


def softened_text(claim: Claim, full, soft) -> str:
    """Where a claim is judged on its softened study: the scale, and what it changes on the points both have."""
    axes = [claim.axis] + [s[0] for s in (claim.at, claim.where, claim.by) if s]
    ok = (lambda d: d[d["status"] == "ok"] if "status" in d else d)
    both = ok(full)[axes + [claim.metric]].merge(ok(soft)[axes + [claim.metric]], on=axes, suffixes=("", "_soft"))
    text = softened_note(soft, claim.softened).removesuffix(": ")
    if len(both):
        change = 100.0 * (both[f"{claim.metric}_soft"] / both[claim.metric] - 1.0)
        text += (f"; on the {len(both)} points stored at full stiffness the scale changes it by "
                 f"{change.min():+.1f} to {change.max():+.1f} % (median {change.median():+.1f} %)")
    return text


def alternative_text(claim: Claim, data: Path, peers: Path = PEER_DATA) -> str:
    """The claim judged on its ``alternative`` study (another reading of the seed), with the second code's rows
    there where they are stored; '' where it has none."""
    if not claim.alternative:
        return ""
    study, how = claim.alternative
    df, meta = read_study(data / study)
    if df is None:
        return ""
    alt = dataclasses.replace(claim, study=study, alternative=())
    verdict, gives = judge(alt, df, meta, study_design(meta))
    text = f"{how} (`{study}`): {verdict}, {softened_note(df, study)}{gives}"
    peer = judge_peer(alt, read_peer(study, peers), df) if verdict == "differ" else None
    if peer is not None:
        text += f"; LIGGGHTS from the same starts there: {peer[1]} ({attribute(alt, verdict, peer)})"
    return text


def claims_section(data: Path, peers: Path = PEER_DATA) -> tuple[str, str]:
    """(scoreboard, attribution table) as Markdown."""
    cache, lines, count = {}, [], dict.fromkeys(VERDICTS, 0)
    lines += ["| study | seed | the seed shows | granudamp gives (full size) | LIGGGHTS (or YADE, where named) gives "
              "from the same starts, or the exact argument | verdict | reason, where known |",
              "|---|---|---|---|---|---|---|"]
    for c in CLAIMS:
        if c.study not in cache:
            df, meta = read_study(data / c.study)
            cache[c.study] = (df, meta, study_design(meta) if df is not None else None, read_peer(c.study, peers))
        df, meta, grid, peer = cache[c.study]
        verdict, gives = judge(c, df, meta, grid)
        gives = softened_note(df, c.study) + gives
        ours = df                        # the rows the verdict stands on: the peer's slices are read beside them
        if verdict == "untested" and c.softened:
            soft = read_study(data / c.softened)
            if soft[0] is not None:
                v, g = judge(dataclasses.replace(c, study=c.softened), soft[0], soft[1], study_design(soft[1]))
                if v != "untested":
                    verdict, gives, ours = v, f"{softened_text(c, df, soft[0])}: {g}", soft[0]
        peer_result = judge_peer(c, peer, ours) if verdict == "differ" else None
        reading = reread(c, df, meta, grid) if verdict == "differ" and peer_result is None else None
        final = attribute(c, verdict, peer_result, reading)
        count[final] += 1
        second = peer_result[1] if peer_result is not None else "–"
        if reading is not None:
            second = f"no LIGGGHTS counterpart (coupled); {reading[1]}"
        reason = "; ".join(t for t in (c.reason if verdict == "differ" else "", c.inconsistent if verdict == "differ"
                                       else "", c.note, alternative_text(c, data, peers)) if t)
        lines.append(f"| `{c.study}` | {c.seed} | {c.shows} | {gives} | {second} | **{final}** | {reason} |")
    board = (f"**Scoreboard: of the seeds' {len(CLAIMS)} claims, " + ", ".join(
        f"{count[v]} {v}" for v in VERDICTS if count[v] or v in ("agree", "untested")) +
        "** (judged at full size from the rows in `docs/data/studies/`, the second code's in "
        "`docs/data/peer_studies/`).")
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


def _stored_pace(study, folder: Path) -> float | None:
    """Measured wall time over the planner's estimate, summed over a study's stored ok points (None if none)."""
    from granudamp.studies.design import point_cpu_s, row_keys

    df, _ = read_study(folder)
    if df is None or "wall_s" not in df:
        return None
    ok = df[df["status"] == "ok"]
    walls = {}
    for _, r in ok.iterrows():
        for k in row_keys(r["key"], r.get("case_json")):
            walls[k] = float(r["wall_s"])
    planned = measured = 0.0
    for p in study.points():
        if p["key"] in walls:
            planned += point_cpu_s(p)
            measured += walls[p["key"]]
    return measured / planned if planned > 0 else None


def progress_section(data: Path) -> str:
    """Every embedded study: points in its full grid, stored, left, and the CPU hours for the rest.

    Two estimates: the planner's (an upper bound: it counts every point to ``max_cycles``
    and leaves out pouring), and the planner's scaled by the pace of the study's stored
    points (their measured wall time over their planner estimate; it carries over as far
    as the points left are like the stored ones).
    """
    from granudamp.studies.design import embedded_studies, load_study, points_left

    out = ["| study | seed | points (full grid) | stored | left | CPU hours left (planner) "
           "| at the stored points' pace |", "|---|---|---|---|---|---|---|"]
    total_left, total_cpu, total_paced = 0, 0.0, 0.0
    for name in sorted(embedded_studies()):
        study = load_study(name)
        n = len(study.points())
        todo, cpu = points_left(study, data / name)
        total_left += len(todo)
        total_cpu += cpu
        if not todo:
            out.append(f"| `{name}` | {study.spec.reference} | {n} | {n} | 0 | – | – |")
            continue
        pace = _stored_pace(study, data / name)
        total_paced += cpu * (pace if pace is not None else 1.0)
        paced = f"{cpu * pace / 3600:.2g} (x{pace:.2g})" if pace is not None else "– (none stored)"
        out.append(f"| `{name}` | {study.spec.reference} | {n} | {n - len(todo)} | {len(todo)} "
                   f"| {cpu / 3600:.2g} | {paced} |")
    out.append(f"| **all** | | | | **{total_left}** | **{total_cpu / 3600:.3g}** | **{total_paced / 3600:.3g}** "
               "(the planner's where none is stored) |")
    return "\n".join(out)


def embedded_section() -> str:
    """Every embedded study: its seed, what it varies, its points at full size and with ``--quick``."""
    from granudamp.studies.design import embedded_studies, load_study

    out = ["| study | seed | what it varies | full points | quick points |", "|---|---|---|---|---|"]
    for name in sorted(embedded_studies()):
        full, quick = load_study(name), load_study(name, quick=True)
        out.append(f"| `{name}` | {full.spec.reference} | {full.spec.description} | {len(full.points())} "
                   f"| {len(quick.points())} |")
    return "\n".join(out)


MARK = re.compile(r"(<!-- studies:(?P<name>[a-z]+) -->\n)(?P<body>.*?)(<!-- /studies:(?P=name) -->)", re.S)


def render(text: str, data: Path, figures: Path | None, page_dir: Path = ROOT, draw: bool = True) -> str:
    board, claims = claims_section(data)
    parts = {"scoreboard": board, "claims": claims, "tables": None, "progress": progress_section(data),
             "embedded": embedded_section()}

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
