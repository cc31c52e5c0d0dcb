"""The docs' tables are rebuilt from stored data, never copied by hand: they are up to date."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_docs_tables_match_the_stored_data():
    res = subprocess.run([sys.executable, str(ROOT / "docs" / "make_docs.py"), "--check"], capture_output=True,
                         text=True)
    assert res.returncode == 0, res.stderr


def test_readme_is_short_and_points_into_docs():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) < 150
    for page in ("case-file", "outputs", "physics", "coupling", "studies", "optimize", "validation", "performance",
                 "analytic", "developing"):
        assert f"docs/{page}.md" in text and (ROOT / "docs" / f"{page}.md").exists(), page


def _make_studies():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_studies", ROOT / "docs" / "make_studies.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["make_studies"] = mod
    spec.loader.exec_module(mod)
    return mod


def _store(folder, study, axis, values, metric, ys, n_points=None):
    import json

    from granudamp.studies.table import write_row

    folder.mkdir(parents=True)
    (folder / "study.json").write_text(json.dumps({"study": study, "axes": [axis], "metrics": [metric],
                                                   "n_points": n_points or len(values), "reference": "test"}))
    for i, (x, y) in enumerate(zip(values, ys)):
        write_row(folder, {"key": f"k{i}", "index": i, "status": "ok", axis: x, metric: y, "steady": i != 1})


def test_make_studies_judges_a_small_stored_study(tmp_path):
    ms = _make_studies()
    data = tmp_path / "studies"
    # the seed: the shaft's damping decreases slightly as the spheres grow; stored: it does (agree)
    _store(data / "shaft_radius", "shaft_radius", "particles.radius_m", [0.005, 0.007, 0.009], "energy_per_cycle_J",
           [0.9, 0.7, 0.5])
    # the seed: the shaft's damping peaks at a mass ratio of 5 %; stored: at 2.5 % (differ)
    _store(data / "shaft_mass_ratio", "shaft_mass_ratio", "filling.mass_ratio", [0.025, 0.05, 0.1],
           "energy_per_cycle_J", [3.0, 2.0, 1.0])
    # half a study stored: untested
    _store(data / "shaft_amplitude", "shaft_amplitude", "motion.amplitude_m", [0.001, 0.003], "energy_per_cycle_J",
           [1.0, 2.0], n_points=5)
    page = tmp_path / "studies.md"
    page.write_text("# x\n<!-- studies:scoreboard -->\n<!-- /studies:scoreboard -->\n<!-- studies:claims -->\n"
                    "<!-- /studies:claims -->\n<!-- studies:tables -->\n<!-- /studies:tables -->\n")
    args = ["--data", str(data), "--page", str(page), "--figures", str(tmp_path / "fig")]
    assert ms.main(args + ["--check"]) == 1                  # stale before the first build
    assert ms.main(args) == 0
    assert ms.main(args + ["--check"]) == 0
    text = page.read_text()
    n = len(ms.CLAIMS)
    assert f"Scoreboard: of the seeds' {n} claims, 1 agree, 1 differ: no second code yet, {n - 2} untested" in text
    assert "0.9 at 0.005 to 0.5 at 0.009 (-44 %); 2 of 3 steady" in text
    assert "optimum at 0.025 (3); 33 % below it at 0.05" in text
    assert "2 of 5 points stored" in text
    assert "### `shaft_radius` (test): 3 of 3 points" in text
    figure = "energy_per_cycle_J_vs_particles-radius_m"
    assert f"![{figure}](fig/shaft_radius/{figure}.png)" in text


def test_a_claim_is_judged_when_the_points_it_reads_are_stored():
    """A slice of a grid (``granudamp sweep --only``) is enough for the claims that read only it."""
    import pandas as pd

    ms = _make_studies()
    meta = {"source": "ring_radius_constant_mass", "quick": False, "n_points": 36}
    grid = ms.study_design(meta)
    assert len(grid) == 36
    r_axis, hz = "radius_at_constant_mass", "motion.frequency_hz"
    # 2-20 Hz stored (24 points), 0.5 and 1 Hz not: eta highest at R 10 mm, trough at 12 mm, falling at 2 Hz
    ys = {0.010: 3.0, 0.012: 1.0, 0.014: 2.0, 0.016: 1.9, 0.018: 1.8, 0.020: 1.7}
    falling = {0.010: 3.0, 0.012: 2.8, 0.014: 2.5, 0.016: 2.2, 0.018: 2.0, 0.020: 1.7}     # at 2 Hz, point by point
    rows = [{"key": f"k{i}", r_axis: p[r_axis], hz: p[hz], "status": "ok",
             "efficiency": (falling if p[hz] == 2.0 else ys)[p[r_axis]]} for i, p in enumerate(grid) if p[hz] >= 2.0]
    df = pd.DataFrame(rows)
    claims = [c for c in ms.CLAIMS if c.study == "ring_radius_constant_mass"]
    assert [ms.judge(c, df, meta, grid)[0] for c in claims] == ["agree", "agree", "agree"]
    assert ms.judge(claims[0], df, meta)[0] == "untested"            # without the grid: the whole study
    short = df[~((df[hz] == 20.0) & (df[r_axis] == 0.014))]
    verdict, text = ms.judge(claims[0], short, meta, grid)
    assert (verdict, text) == ("untested", "17 of the 18 points it reads stored (23 of 36 in the study)")
    assert ms.judge(claims[2], short, meta, grid)[0] == "agree"      # 2 Hz is all there
    assert ms.study_design({"source": "no_such_study", "n_points": 3}) is None


def test_the_shaker_tests_claims_are_judged_on_the_sizes_solved():
    """[seed002]'s shaker test: rows from no sweep, their grid in study.json; the claims read only their size."""
    import pandas as pd

    ms = _make_studies()
    r, u, f = "particles.radius_m", "container.n_cavities", "filling.fill_rate"
    design = [{r: rad, u: units, f: fill} for rad in (0.0005, 0.001, 0.0015) for units in (6, 2)
              for fill in (0.6, 0.85, 0.95, 1.0)]
    meta = {"source": None, "design": design, "n_points": 24}
    assert ms.study_design(meta) == design
    # 3 mm only: best at 100 % in both clamps; the multi unit 20 % lower at 60 and 85 %
    peak = {(6, 0.6): 40.0, (6, 0.85): 36.0, (6, 0.95): 34.0, (6, 1.0): 33.0,
            (2, 0.6): 50.0, (2, 0.85): 45.0, (2, 0.95): 35.0, (2, 1.0): 33.5}
    df = pd.DataFrame([{"index": i, "status": "ok", **p, "peak_acceleration_g": peak[(p[u], p[f])]}
                       for i, p in enumerate(design) if p[r] == 0.0015])
    claims = {c.shows: c for c in ms.CLAIMS if c.study == "shaker_002"}
    verdict = {shows: ms.judge(c, df, meta, ms.study_design(meta)) for shows, c in claims.items()}
    three = [s for s in claims if s.startswith("in the shaker test the best fill rate of 3 mm")][0]
    assert verdict[three][0] == "agree"                   # 97.9 %: the nearest fill rate, 100 %, is the least
    multi = [s for s in claims if s.startswith("3 mm spheres: the multi unit")][0]
    assert verdict[multi] == ("agree", "0.8 at 0.6, 0.8 at 0.85")
    for s in claims:
        if "3 mm" not in s or s.startswith("1 and 2 mm"):
            assert verdict[s][0] == "untested", s           # 1 and 2 mm not solved
    worse = df.assign(peak_acceleration_g=[p * (1.3 if (c == 6 and x == 0.6) else 1.0) for p, c, x in
                                           zip(df["peak_acceleration_g"], df[u], df[f])])
    assert ms.judge(claims[multi], worse, meta, design)[0] == "differ"      # 52 > 50 g at 60 %


def test_progress_scales_the_planner_by_the_pace_of_the_stored_points(tmp_path):
    import json

    from granudamp.studies import load_study
    from granudamp.studies.design import points_left
    from granudamp.studies.table import write_row

    ms = _make_studies()
    study = load_study("shaft_amplitude")
    first = study.points()[0]
    axis = "motion.amplitude_m"
    _, planned = points_left(study, tmp_path / "none", only={axis: [first["params"][axis]]})
    folder = tmp_path / "shaft_amplitude"
    folder.mkdir()
    (folder / "study.json").write_text(json.dumps({"study": "shaft_amplitude", "n_points": 5}))
    write_row(folder, {"key": first["key"], "index": 0, "status": "ok", axis: first["params"][axis],
                       "wall_s": planned / 4})
    assert ms._stored_pace(study, folder) == pytest.approx(0.25)
    _, left = points_left(study, folder)
    line = next(x for x in ms.progress_section(tmp_path).splitlines() if x.startswith("| `shaft_amplitude`"))
    assert line.endswith(f"| 5 | 1 | 4 | {left / 3600:.2g} | {left / 4 / 3600:.2g} (x0.25) |")
    assert ms._stored_pace(load_study("shaft_radius"), tmp_path / "shaft_radius") is None


def test_claim_kinds_slices_and_ranges():
    import pandas as pd

    ms = _make_studies()
    meta = {"n_points": 9}
    # three frequencies x three counts; at 5 Hz the middle count is best, at 20 Hz the last
    rows = [{"motion.frequency_hz": f, "filling.count": n, "status": "ok", "efficiency": y}
            for f, ys in ((2.0, [1.0, 0.5, 2.0]), (5.0, [1.0, 3.0, 2.0]), (20.0, [1.0, 2.0, 3.0]))
            for n, y in zip((20, 40, 60), ys)]
    df = pd.DataFrame(rows)

    def claim(kind, value=None, **kw):
        return ms.Claim("s", "seed", "shows", "filling.count", "efficiency", kind, value, **kw)

    hz = "motion.frequency_hz"
    assert ms.judge(claim("argmax", 40, at=(hz, 5.0)), df, meta) == ("agree", "optimum at 40 (3)")
    flat = df.assign(efficiency=[1.0, 1.01, 1.0] * 3)          # a flat line says how flat
    assert ms.judge(claim("argmax", 40, at=(hz, 5.0)), flat, meta) == ("agree", "optimum at 40 (1.01); all within 1 %")
    verdict, text = ms.judge(claim("argmax", 40, by=(hz, [5.0, 20.0])), df, meta)
    assert verdict == "differ" and text.startswith("holds at 1 of 2: at 5: optimum at 40 (3)")
    assert "at 20: optimum at 60 (3); 33 % below it at 40 (not)" in text
    # every stored frequency: it rises end to end at each, but at 2 Hz it first falls, 1 to 0.5, beyond the 10 %
    verdict, text = ms.judge(claim("rises", by=(hz, None)), df, meta)
    assert verdict == "differ" and "at 2: 1 at 20 to 2 at 60 (x2); not point by point: falls from 1 at 20 to 0.5 " \
        "at 40, beyond the 10 % tolerance (not)" in text
    assert ms.judge(claim("rises", by=(hz, [5.0, 20.0]), tol=0.35), df, meta)[0] == "agree"  # 3 to 2: within 35 % of 3
    assert ms.judge(claim("rises", by=(hz, None), where=("filling.count", 20, 40)), df, meta)[0] == "differ"
    assert ms.judge(claim("peak_inside", at=(hz, 5.0)), df, meta)[0] == "agree"
    assert ms.judge(claim("peak_inside", at=(hz, 20.0)), df, meta)[0] == "differ"
    assert ms.judge(claim("trough", 40, at=(hz, 2.0)), df, meta) == ("agree", "1 at 20, 0.5 at 40, 2 at 60")
    assert ms.judge(claim("trough", 20, at=(hz, 2.0)), df, meta)[0] == "differ"       # an end is no trough
    assert ms.judge(claim("within", (0.9, 3.1), at=(hz, 20.0)), df, meta)[0] == "agree"
    assert ms.judge(claim("within", (0.9, 2.5), at=(hz, 20.0)), df, meta)[0] == "differ"
    assert ms.judge(claim("near", 2.0, tol=0.5, at=(hz, 5.0)), df, meta)[0] == "agree"
    assert ms.judge(claim("near", 2.0, tol=0.4, at=(hz, 5.0)), df, meta)[0] == "differ"
    assert ms.judge(claim("falls", by=(hz, [2.0])), df.iloc[:5], meta) == ("untested", "5 of 9 points stored")
    # derived metrics: the optimal count per frequency rises with it; power = energy per cycle x frequency
    opt = ms.Claim("s", "seed", "shows", hz, "optimal_count", "rises")
    assert ms.judge(opt, df, meta) == ("differ", "60 at 2 to 60 at 20 (+0 %)")       # 60, 40, 60
    assert ms.judge(ms.Claim("s", "seed", "shows", hz, "optimal_count", "argmin", 5.0), df, meta)[0] == "agree"
    power = ms.DERIVED["power_W"](df.assign(energy_per_cycle_J=1.0))
    assert list(power["power_W"]) == [2.0] * 3 + [5.0] * 3 + [20.0] * 3


def test_a_rise_is_judged_point_by_point_against_its_standard_error():
    import pandas as pd

    ms = _make_studies()
    meta = {"n_points": 4}
    claim = ms.Claim("s", "seed", "shows", "filling.count", "energy_per_cycle_J", "rises", tol=0.05)
    ys = [1.0, 2.0, 1.8, 3.0]          # a step back of 0.2, against a tolerance of 0.15
    df = pd.DataFrame({"filling.count": [20, 40, 60, 80], "status": "ok", "energy_per_cycle_J": ys,
                       "steady_energy_per_cycle_std_J": [0.01] * 4, "steady_cycles": [4] * 4})
    verdict, text = ms.judge(claim, df, meta)
    assert verdict == "differ" and text.endswith("not point by point: falls from 2 at 40 to 1.8 at 60, beyond the "
                                                 "5 % tolerance")
    # the same step inside the noise of its runs (each SE 0.4 / sqrt(4) = 0.2; 2 SE of the difference 0.57)
    noisy = df.assign(steady_energy_per_cycle_std_J=[0.4] * 4)
    assert ms.judge(claim, noisy, meta)[0] == "agree"
    assert ms.point_se(claim, noisy, [20, 40]) == [pytest.approx(0.2), pytest.approx(0.2)]
    # a flat claim holds at every point, not only at its ends
    flat = ms.Claim("s", "seed", "shows", "filling.count", "energy_per_cycle_J", "flat", tol=0.1)
    bump = df.assign(energy_per_cycle_J=[1.0, 1.5, 1.0, 1.0])
    assert ms.judge(flat, bump, meta) == ("differ", "1 at 20 to 1 at 80 (+0 %); not at every point: 1 to 1.5 (33 %)")


def test_a_differing_claim_is_attributed_by_the_peer_at_its_decisive_points():
    import pandas as pd

    ms = _make_studies()
    hz, mu = "motion.frequency_hz", "contact.particle_particle.friction"
    claim = ms.Claim("s", "seed", "eta is highest at friction 0", mu, "efficiency", "argmax", 0.0, by=(hz, [2.0, 5.0]))
    # granudamp: optimum at 0 at 2 Hz (agrees there), at 0.5 at 5 Hz (differs)
    ours = pd.DataFrame([{hz: f, mu: m, "status": "ok", "efficiency": y}
                         for f, ys in ((2.0, [3.0, 1.0, 0.5]), (5.0, [1.0, 2.0, 1.5]))
                         for m, y in zip((0, 0.5, 1), ys)])
    assert ms.judge(claim, ours, {"n_points": 6})[0] == "differ"

    def peer(rows):
        return pd.DataFrame([{"code": "liggghts", "start": k, hz: f, mu: m, "efficiency": y + 0.01 * k}
                             for f, m, y in rows for k in (1, 2, 3)])
    # the peer at 5 Hz, at the seed's optimum and granudamp's: it finds granudamp's
    both = ms.judge_peer(claim, peer([(5.0, 0.0, 1.0), (5.0, 0.5, 2.0)]), ours)
    assert both == ("differ", "at 5: 1.02 ± 0.0058 at 0, 2.02 ± 0.0058 at 0.5 (3 starts)")
    assert ms.attribute(claim, "differ", both) == "differ: both codes"
    alone = ms.judge_peer(claim, peer([(5.0, 0.0, 2.5), (5.0, 0.5, 2.0)]), ours)
    assert alone[0] == "agree" and ms.attribute(claim, "differ", alone) == "differ: granudamp alone"
    # a peer only where granudamp agrees with the seed decides nothing
    assert ms.judge_peer(claim, peer([(2.0, 0.0, 1.0), (2.0, 0.5, 2.0)]), ours) is None
    assert ms.attribute(claim, "differ", None) == "differ: no second code yet"
    assert ms.attribute(claim, "agree", both) == "agree"
    # no second code: the claim re-read on the energy per cycle backs granudamp, or the seed
    cable = ms.Claim("s", "seed", "shows", mu, "normalized_response", "argmin", 0.0,
                     reading=("energy_per_cycle_J", "argmax", 0.0))
    rows = pd.DataFrame({mu: [0.0, 0.5], "status": "ok", "normalized_response": [0.8, 0.7],
                         "energy_per_cycle_J": [1.0, 3.0]})
    assert ms.judge(cable, rows, {"n_points": 2})[0] == "differ"
    reading = ms.reread(cable, rows, {"n_points": 2}, None)
    assert reading == ("differ", "by `energy_per_cycle_J`: optimum at 0.5 (3); 67 % below it at 0")
    assert ms.attribute(cable, "differ", None, reading) == "differ: exact argument"
    seed_holds = ms.reread(cable, rows.assign(energy_per_cycle_J=[3.0, 1.0]), {"n_points": 2}, None)
    assert ms.attribute(cable, "differ", None, seed_holds) == "differ: RMS reading only"
    torn = ms.Claim("s", "seed", "shows", mu, "efficiency", "argmax", 0.0, inconsistent="its Fig. 2 says not")
    assert ms.attribute(torn, "differ", both) == "seed inconsistent"


def test_a_share_claim_goes_to_the_code_that_breaks_the_dissipation_down():
    """LIGGGHTS's rows have no collision share: YADE's decide that claim, each code judged on its own rows."""
    import pandas as pd

    ms = _make_studies()
    hz, amp = "motion.frequency_hz", "motion.amplitude_m"
    claim = ms.Claim("s", "seed", "collisions take 60-90 %", amp, "collision_share", "within", (0.6, 0.9),
                     at=(hz, 20.0))
    ours = pd.DataFrame({hz: 20.0, amp: [0.1, 0.5], "status": "ok", "collision_share": [0.4, 0.43]})
    assert ms.judge(claim, ours, {"n_points": 2})[0] == "differ"
    lig = pd.DataFrame({"code": "liggghts", "source": "ring", "start": 1, hz: 20.0, amp: [0.1, 0.5],
                        "efficiency": [1.0, 0.3], "collision_share": float("nan")})
    assert ms.judge_peer(claim, lig, ours) is None                  # LIGGGHTS gives no share: no verdict
    yade = pd.DataFrame({"code": ["yade"] * 2 + ["granudamp"] * 2, "source": "ring_yade", "start": 1,
                         hz: 20.0, amp: [0.1, 0.5] * 2, "collision_share": [0.3, 0.35, 0.41, 0.44]})
    got = ms.judge_peer(claim, pd.concat([lig, yade], ignore_index=True), ours)
    assert got[0] == "differ" and got[1].startswith("YADE: ")
    assert "granudamp from the same starts: 0.41 at 0.1, 0.44 at 0.5" in got[1]
    assert ms.attribute(claim, "differ", got) == "differ: both codes"


def test_an_incomplete_study_is_judged_on_its_softened_twin_with_the_paired_change(tmp_path):
    """Where the full-stiffness rows are incomplete, the checked softened study judges, with what the scale changes."""
    import json

    import pandas as pd

    ms = _make_studies()
    r, fill = "particles.radius_m", "fill_ratio_by_count"
    claim = ms.Claim("full", "seed", "falls with size", r, "energy_per_cycle_J", "falls", by=(fill, None),
                     softened="soft")
    soft_case = json.dumps({"contact": {"stiffness_scale": 0.003}})
    full = pd.DataFrame({fill: 0.2, r: [0.001, 0.002], "status": "ok", "energy_per_cycle_J": [2.0, 1.0],
                         "case_json": "{}"})
    soft = pd.DataFrame({fill: 0.2, r: [0.0005, 0.001, 0.002], "status": "ok",
                         "energy_per_cycle_J": [3.0, 1.9, 1.05], "case_json": soft_case})
    text = ms.softened_text(claim, full, soft)
    assert text == ("contacts ×0.003 (`soft`, its soften check beside it); on the 2 points stored at full "
                    "stiffness the scale changes it by -5.0 to +5.0 % (median +0.0 %)")


def test_make_studies_page_is_up_to_date():
    res = subprocess.run([sys.executable, str(ROOT / "docs" / "make_studies.py"), "--check"], capture_output=True,
                         text=True)
    assert res.returncode == 0, res.stderr


def test_the_harmonic_balance_check_is_what_its_stored_maps_and_rows_give():
    """docs/data/harmonic_check/check.json (the table of docs/coupling.md) is recomputed from the stored data."""
    import json

    mod = _benchmark("harmonic_check")
    stored = json.loads((ROOT / "docs" / "data" / "harmonic_check" / "check.json").read_text())
    assert stored["checks"], "no check stored"
    fresh = mod.compare()
    assert _same_json(stored, json.loads(json.dumps(fresh)))


def _benchmark(name: str):
    """The module benchmarks/<name>.py."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _same_json(a, b) -> bool:
    """Equal JSON data, floats to 1e-9 (the solver's last bits may differ between CPUs)."""
    import math

    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same_json(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(_same_json(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-15) or (math.isnan(a) and math.isnan(b))
    return a == b


def test_the_shaker_test_is_what_its_stored_maps_give():
    """docs/data/shaker_002/shaker.json and the scoreboard's rows of [seed002]'s shaker test, from the stored maps."""
    import json

    import pandas as pd

    mod = _benchmark("shaker_002")
    stored = json.loads((ROOT / "docs" / "data" / "shaker_002" / "shaker.json").read_text())
    assert stored["dampers"], "no damper stored"
    fresh = json.loads(json.dumps(mod.compare()))
    assert _same_json(stored, fresh)
    rows, meta = mod.scoreboard_rows(fresh["dampers"])
    folder = ROOT / "docs" / "data" / "studies" / "shaker_002"
    assert json.loads((folder / "study.json").read_text()) == json.loads(json.dumps(meta))
    kept = pd.read_parquet(folder / "rows" / "predicted.parquet")
    pd.testing.assert_frame_equal(kept, rows, check_exact=False, rtol=1e-9)
