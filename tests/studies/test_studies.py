"""Study files, their resolution, the resumable runner (local processes and Dask), the CLI."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import granudamp
from granudamp import studies
from granudamp.cli import main as sweep_main

TINY_SET = ('set = { "filling.count" = 8, "simulation.warmup_cycles" = 0, "simulation.counted_cycles" = 1, '
            '"simulation.samples_per_cycle" = 20, "filling.settle_max_s" = 0.01, "filling.settle_min_s" = 0.0 }')


def write_study(folder: Path, axes: str, name="tiny", extra="", set_line=TINY_SET) -> Path:
    p = folder / f"{name}.toml"
    p.write_text(f'name = "{name}"\nbase = "ring_cable"\n{extra}\n{set_line}\n{axes}\n')
    return p


GRID = """
[[axes]]
key = "motion.frequency_hz"
values = [20.0, 30.0, 40.0]
[[axes]]
key = "motion.amplitude_m"
values = [0.01, 0.02]
"""

METRIC_COLS = ["energy_per_cycle_J", "efficiency", "collision_share", "c_eq_n_s_m", "mu_eq",
               "equivalent_mass_kg", "n_particles"]


# --------------------------------------------------------------------------- schema and resolution

def test_grid_zip_and_latin_hypercube(tmp_path):
    s = studies.load_study(write_study(tmp_path, GRID))
    assert len(s.points()) == 6
    assert {tuple(p["params"].values()) for p in s.points()} == {
        (f, a) for f in (20.0, 30.0, 40.0) for a in (0.01, 0.02)}
    z = studies.load_study(write_study(tmp_path, """combine = "zip"
[[axes]]
key = "motion.frequency_hz"
range = { start = 20.0, stop = 40.0, num = 3 }
[[axes]]
key = "motion.amplitude_m"
values = [0.01, 0.02, 0.03]
""", name="z"))
    assert [p["params"]["motion.amplitude_m"] for p in z.points()] == [0.01, 0.02, 0.03]
    assert [p["params"]["motion.frequency_hz"] for p in z.points()] == [20.0, 30.0, 40.0]
    lhs = """combine = "lhs"
points = 7
seed = 3
[[axes]]
key = "motion.frequency_hz"
samples = { low = 10.0, high = 40.0 }
[[axes]]
key = "filling.count"
samples = { low = 4, high = 12, integer = true }
"""
    a = studies.load_study(write_study(tmp_path, lhs, name="l1"))
    b = studies.load_study(write_study(tmp_path, lhs, name="l2"))
    fa = np.array([p["params"]["motion.frequency_hz"] for p in a.points()])
    assert len(fa) == 7 and np.all((fa >= 10) & (fa <= 40))
    # one sample per stratum, reproducible with the seed
    assert sorted(np.floor((fa - 10) / 30 * 7).astype(int)) == list(range(7))
    assert [p["key"] for p in a.points()] == [p["key"] for p in b.points()]
    assert all(isinstance(p["case"]["filling"]["count"], int) for p in a.points())


def test_points_resolve_to_full_cases_with_stable_distinct_keys(tmp_path):
    s1 = studies.load_study(write_study(tmp_path, GRID))
    s2 = studies.load_study(write_study(tmp_path, GRID, name="again"))
    keys = [p["key"] for p in s1.points()]
    assert len(set(keys)) == 6 and keys == [p["key"] for p in s2.points()]
    case = s1.points()[0]["case"]
    assert case["motion"]["frequency_hz"] == 20.0 and case["filling"]["count"] == 8
    assert case["simulation"]["dt_fraction"] == 0.2            # defaults filled in


def test_radius_at_constant_mass_gives_thesis_counts(tmp_path):
    p = tmp_path / "radius.toml"
    p.write_text('name = "radius"\nbase = "RC"\n[[axes]]\nkey = "radius_at_constant_mass"\n'
                 'values = [0.010, 0.012, 0.014, 0.016, 0.018, 0.020]\n')
    s = studies.load_study(p)
    counts = [p["case"]["filling"]["count"] for p in s.points()]
    # [thesis] Table 2.3 example 3: 800, 463, 292, 195, 137, 100
    assert counts == [800, 463, 292, 195, 137, 100]
    assert [p["case"]["particles"]["radius_m"] for p in s.points()] == [0.010, 0.012, 0.014, 0.016, 0.018, 0.020]


def test_fill_ratio_by_count_and_amount_keys_replace_each_other(tmp_path):
    s = studies.load_study(write_study(tmp_path, """
[[axes]]
key = "fill_ratio_by_count"
values = [0.367]
"""))
    case = s.points()[0]["case"]
    assert case["filling"]["count"] == 100 and case["filling"]["fill_ratio"] is None
    s = studies.load_study(write_study(tmp_path, """
[[axes]]
key = "filling.fill_ratio"
values = [0.2]
""", name="fr"))
    assert s.points()[0]["case"]["filling"]["count"] is None


def test_also_keys_take_the_axis_value_or_their_own(tmp_path):
    # [seed003] Fig. 13: particle-wall friction 0.02 above particle-particle; restitution follows as it is
    s = studies.load_study(write_study(tmp_path, """
[[axes]]
key = "contact.particle_particle.friction"
values = [0.15, 0.55]
also = [{ key = "contact.particle_wall.friction", values = [0.17, 0.57] }]
[[axes]]
key = "contact.particle_particle.restitution"
values = [0.3, 0.6]
also = ["contact.particle_wall.restitution"]
"""))
    got = {(c["particle_particle"]["friction"], c["particle_wall"]["friction"], c["particle_particle"]["restitution"],
            c["particle_wall"]["restitution"]) for c in (p["case"]["contact"] for p in s.points())}
    assert got == {(0.15, 0.17, 0.3, 0.3), (0.15, 0.17, 0.6, 0.6), (0.55, 0.57, 0.3, 0.3), (0.55, 0.57, 0.6, 0.6)}
    assert len({p["key"] for p in s.points()}) == 4


def test_quick_section_replaces_axes_and_merges_set(tmp_path):
    p = write_study(tmp_path, GRID + """
[quick]
set = { "simulation.samples_per_cycle" = 10 }
axes = [{ key = "motion.frequency_hz", values = [25.0] }]
""")
    q = studies.load_study(p, quick=True)
    assert len(q.points()) == 1 and q.name == "tiny_quick"
    assert q.points()[0]["case"]["simulation"]["samples_per_cycle"] == 10
    assert q.points()[0]["case"]["filling"]["count"] == 8


@pytest.mark.parametrize("name", sorted(studies.embedded_studies()))
def test_embedded_studies_load_in_both_sizes(name):
    quick = studies.load_study(name, quick=True)
    full = studies.load_study(name)
    assert 1 <= len(quick.points()) <= len(full.points())


@pytest.mark.parametrize("axes, message", [
    ('[[axes]]\nkey = "motion.amplitud_m"\nvalues = [0.1]', "motion.amplitud_m: unknown key"),
    ('[[axes]]\nkey = "motion.amplitude_m"\nvalues = ["big"]', "motion.amplitude_m:"),
    ('[[axes]]\nkey = "motion.amplitude_m"\nvalues = []', "motion.amplitude_m: empty axis"),
    ('[[axes]]\nkey = "filling.count"\nvalues = [3.5]', "filling.count:"),
    ('axes = []', "axes: a study needs at least one axis"),
    ('[[axes]]\nkey = "fill_ratio_by_count"\nvalues = ["x"]', "fill_ratio_by_count: expected a number"),
    ('[[axes]]\nkey = "motion.frequency_hz"\nvalues = [1.0]\n[[axes]]\nkey = "motion.frequency_hz"\nvalues = [2.0]',
     "axes: the same key appears twice"),
    ('[[axes]]\nkey = "contact.particle_particle.friction"\nvalues = [0.1, 0.2]\n'
     'also = [{ key = "contact.particle_wall.friction", values = [0.3] }]',
     "contact.particle_particle.friction: also contact.particle_wall.friction: 1 values for the axis's 2"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, axes, message):
    p = write_study(tmp_path, axes)
    rc = sweep_main(["sweep", str(p), "--out", str(tmp_path / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and err.startswith(f"granudamp: error: {message}")
    assert not (tmp_path / "out").exists()


def test_unknown_base_case_is_exit_2(tmp_path, capsys):
    p = tmp_path / "s.toml"
    p.write_text('name = "s"\nbase = "no_such_case"\n[[axes]]\nkey = "motion.frequency_hz"\nvalues = [1.0]\n')
    assert sweep_main(["sweep", str(p), "--quiet"]) == 2
    assert capsys.readouterr().err.startswith("granudamp: error: base: no file or embedded case named")


def test_unreachable_scheduler_is_exit_2_quickly(tmp_path, capsys):
    p = write_study(tmp_path, GRID)
    t0 = time.perf_counter()
    rc = sweep_main(["sweep", str(p), "--out", str(tmp_path / "out"), "--scheduler", "tcp://127.0.0.1:9",
                     "--connect-timeout", "1", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("granudamp: error: --scheduler: cannot reach tcp://127.0.0.1:9")
    assert err.count("\n") == 1
    assert time.perf_counter() - t0 < 10


# --------------------------------------------------------------------------- running

@pytest.fixture(scope="module")
def local_table(tmp_path_factory):
    folder = tmp_path_factory.mktemp("local")
    s = studies.load_study(write_study(folder, GRID))
    return s, studies.run_study(s, folder / "out", workers=2)


def test_local_runner_fills_the_table(local_table):
    s, df = local_table
    assert len(df) == 6 and set(df["key"]) == {p["key"] for p in s.points()}
    assert (df["status"] == "ok").all()
    assert (df["granudamp_version"] == granudamp.__version__).all()
    assert (df["wall_s"] > 0).all() and (df["energy_per_cycle_J"] > 0).all()
    assert list(df["index"]) == list(range(6))


def test_dask_local_cluster_gives_the_same_table(local_table, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    s, df_local = local_table
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        df = studies.run_study(s, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert list(df["key"]) == list(df_local["key"])
    for col in METRIC_COLS + ["motion.frequency_hz", "motion.amplitude_m", "status"]:
        assert list(df[col]) == list(df_local[col]), col


def test_rerun_skips_finished_rows(local_table, tmp_path):
    s, _ = local_table
    out = tmp_path / "again"
    studies.run_study(s, out, workers=0)
    mtimes = {f.name: f.stat().st_mtime_ns for f in (out / "rows").iterdir()}
    ran = []
    studies.run_study(s, out, workers=2, on_row=lambda *a: ran.append(a))
    assert ran == []
    assert {f.name: f.stat().st_mtime_ns for f in (out / "rows").iterdir()} == mtimes


def test_rows_stored_under_another_key_rule_count_as_their_points(local_table, tmp_path):
    """A row whose stored key came from an older rule (a later key entering it unset) is still its point's."""
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    from granudamp.studies.design import case_key, points_left

    s, _ = local_table
    out = tmp_path / "older"
    studies.run_study(s, out, workers=0)
    for i, f in enumerate(sorted((out / "rows").iterdir())):    # as stored while positions_path entered keys
        t = pq.read_table(f).to_pylist()[0]
        case = json.loads(t["case_json"])
        case["filling"]["positions_path"] = None
        assert case_key(case) == t["key"]                        # unset later keys leave the key as it was
        t.update(key=f"{i:016x}", case_json=json.dumps(case, sort_keys=True))
        pq.write_table(pa.Table.from_pylist([t]), out / "rows" / f"{i:016x}.parquet")
        f.unlink()
    ran, started = [], []
    studies.run_study(s, out, workers=0, on_row=lambda *a: ran.append(a), on_start=lambda *a: started.append(a))
    assert ran == [] and started == [(0, len(s.points()))]
    assert points_left(s, out) == ([], 0.0)


def test_only_runs_a_slice_whose_rows_the_whole_study_then_skips(local_table, tmp_path, capsys):
    """``--only`` runs the named axis values; the rest of the grid runs later, nothing twice."""
    s, df_all = local_table
    out = tmp_path / "slice"
    p = Path(s.source)
    assert sweep_main(["sweep", str(p), "--out", str(out), "--workers", "0", "--quiet", "--no-plots",
                       "--no-report", "--only", "motion.frequency_hz=30,40", "--only", "motion.amplitude_m=0.02"]) == 0
    capsys.readouterr()
    first = studies.read_results(out)
    assert sorted(zip(first["motion.frequency_hz"], first["motion.amplitude_m"])) == [(30.0, 0.02), (40.0, 0.02)]
    assert sweep_main(["sweep", str(p), "--out", str(out), "--dry-run"]) == 0
    assert "4 of 6 point(s) to run" in capsys.readouterr().out
    ran = []
    df = studies.run_study(studies.load_study(p), out, workers=0, on_row=lambda *a: ran.append(a))
    assert len(ran) == 4 and list(df["key"]) == list(df_all["key"])
    for col in METRIC_COLS:                      # a slice's rows are the whole study's, bitwise
        assert list(df[col]) == list(df_all[col]), col


@pytest.mark.parametrize("only, message", [
    ("motion.frequency_hz", "--only: 'motion.frequency_hz' is not KEY=VALUE[,VALUE...]"),
    ("motion.frequency=30", "--only: motion.frequency is not an axis of tiny (axes: motion.frequency_hz, "
                            "motion.amplitude_m)"),
    ("motion.frequency_hz=35", "--only motion.frequency_hz: 35 is not on the axis (values: 20, 30, 40)"),
])
def test_only_with_a_bad_selection_is_one_line_and_exit_2(tmp_path, capsys, only, message):
    p = write_study(tmp_path, GRID)
    rc = sweep_main(["sweep", str(p), "--out", str(tmp_path / "out"), "--quiet", "--only", only])
    err = capsys.readouterr().err
    assert rc == 2 and err == f"granudamp: error: {message}\n"
    assert not (tmp_path / "out").exists()


def test_a_run_that_raises_is_recorded_and_the_rest_complete(tmp_path, monkeypatch):
    # 400 spheres of R 20 mm do not fit the ring: load_study refuses the study up front
    axes = """
[[axes]]
key = "filling.count"
values = [6, 8, 400]
[[axes]]
key = "motion.frequency_hz"
values = [20.0, 30.0]
"""
    path = write_study(tmp_path, axes)
    with pytest.raises(studies.StudyError, match=r"^axes: the point filling.count = 400, motion.frequency_hz = "
                                                 r"20.0 cannot run: filling: 400 spheres fill"):
        studies.load_study(path)
    # a point that gets past that check anyway raises inside the worker: its row is stored as failed
    monkeypatch.setattr(sys.modules["granudamp.studies.design"], "check_points", lambda study: None)
    s = studies.load_study(path)
    df = studies.run_study(s, tmp_path / "out", workers=2)
    bad = df[df["status"] == "failed"]
    assert len(df) == 6 and len(bad) == 2
    assert set(bad["filling.count"]) == {400}
    assert bad["error"].str.contains("above random close packing").all()
    assert (df[df["status"] == "ok"]["energy_per_cycle_J"] > 0).all()
    # a rerun keeps the failed rows; --retry-failed runs them again, without duplicating rows
    assert (studies.run_study(s, tmp_path / "out", workers=2)["status"] == "failed").sum() == 2
    df = studies.run_study(s, tmp_path / "out", workers=0, retry_failed=True)
    assert len(df) == 6 and (df["status"] == "failed").sum() == 2
    assert df["key"].is_unique


def test_killed_runner_resumes_with_nothing_lost_or_repeated(tmp_path):
    axes = """
[[axes]]
key = "motion.frequency_hz"
values = [20.0, 22.0, 24.0, 26.0, 28.0, 30.0]
"""
    # runs long enough (a few tenths of a second) that the runner is caught part-way
    slower = TINY_SET.replace('"filling.count" = 8', '"filling.count" = 20').replace(
        '"simulation.counted_cycles" = 1', '"simulation.counted_cycles" = 3')
    p = write_study(tmp_path, axes, set_line=slower)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "granudamp", "sweep", str(p), "--out", str(out),
           "--workers", "1", "--no-plots", "--quiet"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rows = out / "rows"
    t0 = time.time()
    try:
        while time.time() - t0 < 60:
            if rows.exists() and len(list(rows.glob("*.parquet"))) >= 1:
                break
            if proc.poll() is not None:
                break
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)   # the runner and its worker, mid-study
        proc.wait()
    before = {f.name: f.stat().st_mtime_ns for f in rows.glob("*.parquet")}
    assert 1 <= len(before) < 6
    rc = subprocess.run(cmd, timeout=120, check=False).returncode
    assert rc == 0
    df = studies.read_results(out)
    s = studies.load_study(p)
    assert len(df) == 6 and sorted(df["key"]) == sorted(p_["key"] for p_ in s.points())
    assert df["key"].is_unique and (df["status"] == "ok").all()
    after = {f.name: f.stat().st_mtime_ns for f in rows.glob("*.parquet")}
    assert all(after[k] == v for k, v in before.items())     # nothing run twice
    import pandas as pd
    consolidated = pd.read_parquet(out / "results.parquet")
    assert len(consolidated) == 6 and consolidated["key"].is_unique


@pytest.mark.parametrize("workers", ["0", "2"])
def test_an_interrupted_sweep_stores_no_point_as_failed_and_exits_130(tmp_path, workers):
    # Given a sweep in this process (--workers 0) or on worker processes, caught part-way
    axes = """
[[axes]]
key = "motion.frequency_hz"
values = [20.0, 22.0, 24.0, 26.0, 28.0, 30.0, 32.0, 34.0]
"""
    slower = TINY_SET.replace('"filling.count" = 8', '"filling.count" = 30').replace(
        '"simulation.counted_cycles" = 1', '"simulation.counted_cycles" = 6')
    p = write_study(tmp_path, axes, set_line=slower)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "granudamp", "sweep", str(p), "--out", str(out), "--workers", workers,
           "--no-plots", "--quiet"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    rows = out / "rows"
    t0 = time.time()
    # (up to 4 minutes: a worker that finds no cached kernels compiles them first, about a minute)
    while time.time() - t0 < 240 and proc.poll() is None and not (rows.exists() and list(rows.glob("*.parquet"))):
        time.sleep(0.02)
    time.sleep(0.3)                            # in the middle of the next point
    # When Ctrl-C arrives (as a terminal sends it to the whole process group)
    os.kill(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    # Then: exit 130 in one line, the finished points stored, none stored as failed
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1].startswith("granudamp: error: interrupted") and "Traceback" not in err
    df = studies.read_results(out)
    assert 1 <= len(df) < 8 and (df["status"] == "ok").all(), df[["status", "error"]]
    # and the same command finishes the study
    assert subprocess.run(cmd, timeout=300).returncode == 0
    assert len(studies.read_results(out)) == 8


def test_sweep_and_plot_commands_write_figures(tmp_path, capsys):
    p = write_study(tmp_path, GRID.replace("[20.0, 30.0, 40.0]", "[20.0, 30.0]"))
    out = tmp_path / "cli"
    assert sweep_main(["sweep", str(p), "--out", str(out), "--workers", "0", "--quiet"]) == 0
    assert "4 ok, 0 failed" in capsys.readouterr().out
    figs = sorted((out / "figures").glob("*.png"))
    assert any("map" in f.name for f in figs) and any("_by_" in f.name for f in figs)
    assert all(f.stat().st_size > 10_000 for f in figs)
    for f in figs:
        f.unlink()
    assert sweep_main(["plot", str(out)]) == 0
    assert len(list((out / "figures").glob("*.png"))) == len(figs)
    assert sweep_main(["plot", str(tmp_path / "nothing")]) == 2
    # an unknown metric is named, with the known ones (formerly "has no finished runs to plot")
    capsys.readouterr()
    assert sweep_main(["plot", str(out), "--metric", "efficency"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("granudamp: error: --metric: 'efficency' is not a metric of this study's rows (known: "
                          "n_particles, ") and ", energy_per_cycle_J, " in err, err
    assert err.strip().endswith("did you mean 'efficiency'?"), err
    assert len(err.strip().splitlines()) == 1
    assert sweep_main(["plot", str(out), "--metric", "efficiency"]) == 0


def test_a_folder_of_another_study_is_refused(tmp_path, capsys):
    p = write_study(tmp_path, GRID.replace("[20.0, 30.0, 40.0]", "[20.0]"))
    out = tmp_path / "out"
    assert sweep_main(["sweep", str(p), "--out", str(out), "--workers", "0", "--quiet", "--no-plots"]) == 0
    q = write_study(tmp_path, GRID, name="other")
    capsys.readouterr()
    assert sweep_main(["sweep", str(q), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("granudamp: error: --out: ") and "'tiny'" in err and err.count("\n") == 1


def test_simulation_threads_is_not_part_of_a_points_key():
    from granudamp.case.load import load_case
    from granudamp.studies.design import case_key

    plain = load_case("floor_tile").model_dump(mode="json")
    threaded = load_case("floor_tile", ["simulation.threads=2"]).model_dump(mode="json")
    assert threaded["simulation"]["threads"] == 2
    assert case_key(plain) == case_key(threaded)
    finer = load_case("floor_tile", ["simulation.dt_fraction=0.1"]).model_dump(mode="json")
    assert case_key(plain) != case_key(finer)


def test_seed_002_fill_rates_are_of_the_poured_capacity_and_plan_at_100_percent():
    """The seed's fill rate is a fraction of what pours in; setting the poured layout drops full_count."""
    from granudamp.case.load import validate_case
    from granudamp.case.plan import plan

    s = studies.load_study("aircraft_amplitude_fill_rate")
    pts = s.points()
    assert len(pts) == 72
    for p in pts:
        f = p["case"]["filling"]
        assert f["layout"] == "poured" and f.get("full_count") is None
    full = [p for p in pts if p["params"]["filling.fill_rate"] == 1.0]
    assert full and plan(validate_case(full[0]["case"])).n_particles > 0


def test_every_stored_seed_study_row_is_still_a_point_of_its_study():
    """The rows in docs/data/studies resume: a case key added later must not change the stored points' keys."""
    from granudamp.studies.design import embedded_studies, stored_keys
    from granudamp.studies.table import read_rows

    data = Path(__file__).resolve().parents[2] / "docs" / "data" / "studies"
    for folder in sorted(p for p in data.iterdir() if p.is_dir()):
        rows = read_rows(folder)
        if not len(rows) or folder.name not in embedded_studies():
            continue
        keys = {p["key"] for p in studies.load_study(folder.name).points()}
        assert len(stored_keys(rows) & keys) == len(rows), folder.name


def test_an_embedded_study_name_wins_over_a_folder_of_that_name(tmp_path, monkeypatch):
    # `granudamp sweep ring_friction --out ring_friction`, resumed from the same folder: the folder is the
    # study's results, never a study file (it was "study: ring_friction is a folder, not a TOML file")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ring_friction").mkdir()
    assert studies.load_study("ring_friction", quick=True).spec.name == "ring_friction"
