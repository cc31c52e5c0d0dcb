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
    assert f"Scoreboard: 1 of the seeds' {n} claims agree, 1 differ, {n - 2} untested" in text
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
    rows = [{"key": f"k{i}", r_axis: p[r_axis], hz: p[hz], "status": "ok", "efficiency": ys[p[r_axis]]}
            for i, p in enumerate(grid) if p[hz] >= 2.0]
    df = pd.DataFrame(rows)
    claims = [c for c in ms.CLAIMS if c.study == "ring_radius_constant_mass"]
    assert [ms.judge(c, df, meta, grid)[0] for c in claims] == ["agree", "agree", "agree"]
    assert ms.judge(claims[0], df, meta)[0] == "untested"            # without the grid: the whole study
    short = df[~((df[hz] == 20.0) & (df[r_axis] == 0.014))]
    verdict, text = ms.judge(claims[0], short, meta, grid)
    assert (verdict, text) == ("untested", "17 of the 18 points it reads stored (23 of 36 in the study)")
    assert ms.judge(claims[2], short, meta, grid)[0] == "agree"      # 2 Hz is all there
    assert ms.study_design({"source": "no_such_study", "n_points": 3}) is None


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
    assert ms.judge(claim("rises", by=(hz, None)), df, meta)[0] == "agree"            # every stored frequency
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


def test_make_studies_page_is_up_to_date():
    res = subprocess.run([sys.executable, str(ROOT / "docs" / "make_studies.py"), "--check"], capture_output=True,
                         text=True)
    assert res.returncode == 0, res.stderr
