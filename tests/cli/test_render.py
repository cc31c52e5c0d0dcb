"""``granudamp render`` and ``granudamp report`` as a user runs them."""

import json
import subprocess
import sys

import pytest
from PIL import Image

TINY = ["--set", "motion.frequency_hz=10", "--set", "motion.amplitude_m=0.02", "--set", "filling.count=30",
        "--set", "filling.grid_counts=[15, 2, 1]", "--set", "simulation.samples_per_cycle=40",
        "--set", "filling.settle_max_s=0.02", "--set", "output.snapshots_per_cycle=4"]


def run(*args):
    return subprocess.run([sys.executable, "-m", "granudamp", *args], capture_output=True, text=True, timeout=600)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("render") / "ft"
    res = run("run", "FT", "--out", str(out), "--quiet", "--no-plots", "--no-report", *TINY)
    assert res.returncode == 0, res.stderr
    assert not (out / "report.html").exists()   # --no-report
    return out


def test_render_writes_frames_and_animations(tiny_run):
    res = run("render", str(tiny_run), "--field", "contact_force", "--every", "2", "--slab", "all")
    assert res.returncode == 0, res.stderr
    out = tiny_run / "render"
    meta = json.loads((out / "render.json").read_text())
    assert meta["field"] == "contact_force" and meta["unit"] == "N"
    assert meta["frames"] == [0, 2, 4, 6, 8]   # 9 snapshots: t = 0 and 4 per cycle over 2 cycles
    for view in ("3d", "section"):
        assert sorted(p.name for p in out.glob(f"{view}_0*.png")) == [f"{view}_{k:05d}.png" for k in meta["frames"]]
        gif = Image.open(out / f"{view}.gif")
        assert gif.n_frames == len(meta["frames"])
    assert meta["views"]["section"]["slab_m"] > 0.5
    # the report embeds them
    res = run("report", str(tiny_run))
    assert res.returncode == 0, res.stderr
    html = (tiny_run / "report.html").read_text()
    assert "from render/ (granudamp render)" in html and html.count("data:image/gif;base64,") == 2


def test_render_of_a_run_without_snapshots_is_one_line_exit_2(tmp_path):
    out = tmp_path / "plain"
    res = run("run", "FT", "--out", str(out), "--quiet", "--no-plots", "--no-report",
              *[a if a != "output.snapshots_per_cycle=4" else "output.snapshots_per_cycle=0" for a in TINY])
    assert res.returncode == 0, res.stderr
    res = run("render", str(out))
    assert res.returncode == 2 and res.stderr.startswith("granudamp: error: dir:") and "snapshots" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("args,message", [
    (["--field", "colour"], "field: 'colour' is not one of"),
    (["--every", "0"], "--every: must be 1 to 1000000"),
    (["--slab", "thick"], "--slab: a thickness in m or 'all'"),
    (["--slab", "-1"], "--slab: a thickness must be a finite number > 0 m, not -1"),
    (["--slab", "nan"], "--slab: a thickness must be a finite number > 0 m, not nan"),
    # formerly "zero-size array to reduction operation ..."
    (["--section-offset", "100"], "--section-offset: 100 m is outside the container, which spans -0.011 to 0.011 m "
                                  "along z"),
    (["--section-axis", "x", "--section-offset", "-0.3"], "--section-offset: -0.3 m is outside the container, "
                                                          "which spans -0.25 to 0.25 m along x"),
])
def test_render_bad_options(tiny_run, args, message):
    res = run("render", str(tiny_run), *args)
    assert res.returncode == 2 and message in res.stderr and "Traceback" not in res.stderr, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1, res.stderr


def test_report_of_a_folder_that_is_none_of_ours(tmp_path):
    res = run("report", str(tmp_path))
    assert res.returncode == 2
    assert res.stderr.strip() == (f"granudamp: error: dir: {tmp_path} is not a run, study, validate, optimize, "
                                  f"sensitivity or predict folder of granudamp (no summary.json, study.json, "
                                  f"validation.json, optimize.json, sensitivity.json, predict.json)")
    res = run("report", str(tmp_path / "missing"))
    assert res.returncode == 2 and "is not a folder" in res.stderr


@pytest.mark.parametrize("args,option", [
    (["--width", "100000000"], "--width"), (["--width", "10"], "--width"), (["--fps", "1e9"], "--fps"),
    (["--vmin", "5", "--vmax", "1"], "--vmin"), (["--vmin", "nan"], "--vmin"), (["--vmax", "inf"], "--vmax"),
    (["--azimuth", "nan"], "--azimuth"), (["--elevation", "400"], "--elevation"),
])
def test_render_numeric_options_have_a_range(tmp_path, capsys, args, option):
    # checked before the folder is read: no run needed, no MemoryError for a huge frame
    from granudamp.cli import main

    assert main(["render", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith(f"granudamp: error: {option}:"), err


def test_render_out_to_a_folder_of_user_files_is_refused_not_written_beside(tiny_run, tmp_path):
    mine = tmp_path / "pictures"
    mine.mkdir()
    (mine / "holiday.png").write_bytes(b"not granudamp's")
    res = run("render", str(tiny_run), "--out", str(mine), "--no-animation")
    assert res.returncode == 2 and res.stderr.startswith("granudamp: error: --out:"), res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and "did not write" in res.stderr
    assert (mine / "holiday.png").read_bytes() == b"not granudamp's"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pictures"]       # no pictures-1/


def test_report_of_a_run_made_with_no_report_keeps_the_users_report_html(tiny_run, tmp_path):
    import shutil

    from granudamp.io.safety import MANIFEST, listed_files

    folder = tmp_path / "ft"
    shutil.copytree(tiny_run, folder, ignore=shutil.ignore_patterns("report.html"))
    manifest = json.loads((folder / MANIFEST).read_text())   # as the run wrote it: --no-report, no page listed
    manifest["files"] = [f for f in manifest["files"] if f != "report.html"]
    (folder / MANIFEST).write_text(json.dumps(manifest))
    (folder / "report.html").write_bytes(b"<h1>my notes on this run</h1>")
    res = run("report", str(folder))
    assert res.returncode == 2 and res.stderr.startswith("granudamp: error: dir:"), res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.stderr
    assert (folder / "report.html").read_bytes() == b"<h1>my notes on this run</h1>"
    # the page goes elsewhere, or replaces the user's with --overwrite (then it is granudamp's)
    assert run("report", str(folder), "--out", str(tmp_path / "page.html")).returncode == 0
    assert run("report", str(folder), "--overwrite").returncode == 0
    assert "report.html" in listed_files(folder)
    assert run("report", str(folder)).returncode == 0
