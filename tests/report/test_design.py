"""The pages of optimize and sensitivity folders (``granudamp report``, and written by the commands)."""

import json

import pandas as pd
import pytest

from granudamp.cli import main
from granudamp.report import folder_kind
from support import spm_spec


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    base = tmp_path_factory.mktemp("design")
    spec = base / "lumped.toml"
    spec.write_text(spm_spec("lumped_bed", trials=5, method="morris", samples=10, restitution=True))
    assert main(["optimize", str(spec), "--out", str(base / "opt"), "--quiet"]) == 0
    assert main(["sensitivity", str(spec), "--out", str(base / "sens"), "--quiet"]) == 0
    return base


def test_optimize_writes_its_page_with_the_best_design_and_every_trial(folders):
    out = folders / "opt"
    assert folder_kind(out) == "optimize"
    html = (out / "report.html").read_text()
    best = json.loads((out / "best.json").read_text())["best"]
    trials = pd.read_csv(out / "trials.csv")
    assert html.startswith("<!doctype html>") and "<title>granudamp optimize: lumped_bed</title>" in html
    assert f"<h3>trial {best['trial']}</h3>" in html and f"{best['energy_per_cycle_J']['mean']:.5g}" in html
    assert html.count("<tr") >= len(trials) and html.count('class="best"') == 1
    assert "best.toml" in html and "history" in html and html.count("data:image/png;base64,") >= 1


def test_sensitivity_writes_its_page_with_the_indices(folders):
    out = folders / "sens"
    assert folder_kind(out) == "sensitivity"
    html = (out / "report.html").read_text()
    table = pd.read_csv(out / "sensitivity.csv")
    assert "granudamp sensitivity: lumped_bed (morris)" in html and "μ*" in html
    for _, r in table.iterrows():
        assert f"{r['mu_star']:.4g}" in html
    assert "data:image/png;base64," in html and "warning" not in html.split("<main>")[1].split("Analysis")[0]


def test_report_command_rewrites_both_pages(folders, capsys):
    for name in ("opt", "sens"):
        page = folders / name / "report.html"
        page.unlink()
        assert main(["report", str(folders / name)]) == 0
        assert capsys.readouterr().out.strip() == str(page) and page.stat().st_size > 10_000


def test_a_folder_of_no_kind_names_the_six_kinds(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "not a run, study, validate, optimize, sensitivity or predict folder" in err and "predict.json" in err


def test_both_pages_in_the_browser_show_their_figures_and_fetch_nothing(folders):
    from browser import open_page

    for name, images in (("opt", 2), ("sens", 1)):
        page = open_page(folders / name / "report.html", expressions={
            "images": "[...document.images].map(i => i.complete && i.naturalWidth > 0)"})
        assert page.errors == [] and page.outside_requests == [], (name, page.errors, page.outside_requests)
        assert len(page.values["images"]) >= images and all(page.values["images"]), name
