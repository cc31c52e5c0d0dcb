"""The command line as a user runs it: outputs, exit codes, messages."""

import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

FAST = ["--set", "motion.frequency_hz=10", "--set", "motion.amplitude_m=0.02",
        "--set", "simulation.counted_cycles=1", "--set", "filling.settle_max_s=0.03"]


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "granudamp", *args], capture_output=True, text=True,
                          cwd=cwd, timeout=600)


def test_cases_lists_every_embedded_case():
    out = run("cases")
    assert out.returncode == 0
    lines = out.stdout.strip().splitlines()
    assert len(lines) == 12
    assert any(line.startswith("floor_tile") and " FT " in line for line in lines)


@pytest.fixture(scope="module")
def ft_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "ft"
    res = run("run", "FT", "--out", str(out), "--quiet", *FAST,
              "--set", "output.snapshots_per_cycle=4")
    return res, out


def test_run_writes_summary_timeseries_plots_and_vtk(ft_run):
    res, out = ft_run
    assert res.returncode == 0, res.stderr
    assert "energy per cycle (J)" in res.stdout
    assert "n/a (one counted cycle)" in res.stdout   # no spread over a single counted cycle
    assert (out / "report.html").read_text().startswith("<!doctype html>")   # written by default
    s = json.loads((out / "summary.json").read_text())
    assert s["case"] == "floor_tile" and s["status"] == "ok" and s["energy_per_cycle_J"] > 0
    with h5py.File(out / "timeseries.h5") as h5:
        n = h5["time_s"].shape[0]
        assert n == 2 * 200 + 1  # one warm-up and one counted cycle, 200 samples each, plus t = 0
        assert h5["container/force_from_particles_n"].shape == (n, 3)
        assert h5["energy/dissipated_total"][-1] > 0
        assert {"normal_damping_pp", "friction_pw", "work_in", "kinetic"} <= set(h5["energy"])
        assert json.loads(h5.attrs["case"])["name"] == "floor_tile"
        # the container moves as A sin(2 pi f t) along y
        t = h5["time_s"][:]
        y = h5["container/displacement_m"][:, 1]
        assert np.allclose(y, 0.02 * np.sin(2 * np.pi * 10 * t), atol=1e-12)
    for name in ("energy.png", "damping_force.png", "hysteresis.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    pvd = (out / "vtk" / "series.pvd").read_text()
    assert pvd.count("particles_") == 9 and pvd.count("container_") == 9
    assert not list(out.parent.glob(".ft.*"))  # no staging folders left


def test_same_command_twice_gives_identical_numbers(ft_run, tmp_path):
    res, out = ft_run
    res2 = run("run", "FT", "--out", str(tmp_path / "again"), "--quiet", "--no-plots", *FAST,
               "--set", "output.snapshots_per_cycle=4")
    a = json.loads((out / "summary.json").read_text())
    b = json.loads((tmp_path / "again" / "summary.json").read_text())
    assert res2.returncode == 0
    for key in ("energy_per_cycle_J", "dissipated_by_mechanism_J", "energy_balance_residual"):
        assert a[key] == b[key]


@pytest.mark.parametrize("args,message", [
    (["--set", "particles.radius_m=-1"], "particles.radius_m: Input should be greater than 0"),
    (["--set", "contact.particle_wall.restitution=1.5"], "contact.particle_wall.restitution:"),
    (["--set", "contact.particle_particle.friction=-1"], "contact.particle_particle.friction:"),
    (["--set", "particles.size=3"], "particles.size: unknown key"),
    (["--set", "filling.count=400"], "filling: 400 spheres fill"),
    (["--set", "simulation.dt_s=0.01"], "simulation.dt_s: 0.01 s is above the stability estimate"),
    (["--set", "nokey"], "--set nokey: expected dotted.key=value"),
    (["no_such_case"], "case: no file or embedded case named 'no_such_case'"),
])
def test_bad_input_exit_2_one_line_no_output(args, message, tmp_path):
    out = tmp_path / "o"
    case = [] if args and not args[0].startswith("--") else ["FT"]
    res = run("run", *case, *args, "--out", str(out))
    assert res.returncode == 2
    err = res.stderr.strip()
    assert err.startswith("granudamp: error: " + message), err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert not out.exists()


def test_unknown_option_exit_2():
    res = run("run", "--bogus")
    assert res.returncode == 2 and "Traceback" not in res.stderr


def test_a_container_faster_than_its_spheres_is_refused_before_running(tmp_path):
    # Given a recorded motion with a violent jump: the walls would jump past the spheres
    t = np.arange(0, 0.2, 1e-4)
    acc = np.zeros_like(t)
    acc[1000] = 5e8  # 25 km/s for a moment
    csv = tmp_path / "jolt.csv"
    np.savetxt(csv, np.c_[t, acc], delimiter=",", header="time_s,acc", comments="")
    res = run("run", "FT", "--out", str(tmp_path / "o"), "--quiet", "--set", "motion.type='recorded'",
              "--set", "motion.amplitude_m=", "--set", "motion.frequency_hz=",
              "--set", f"motion.recorded_csv='{csv}'", "--set", "motion.remove_drift=false")
    assert res.returncode == 2, res.stderr
    assert res.stderr.strip().splitlines()[-1].startswith("granudamp: error: motion: the container would move")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("case,overrides,where", [
    ("FT", ["simulation.gravity_m_s2=[0, 0, -1e9]", "filling.settle_max_s=0.02"], "while settling"),
    (str(Path(__file__).parents[1] / "structures" / "data" / "sdof_locked.toml"),
     ["load.type='harmonic_force'", "load.initial_displacement_m=", "load.amplitude=1e9", "load.frequency_hz=5"],
     "sphere 0 moved more than its radius"),
])
def test_blow_up_exits_3_and_keeps_what_was_written(tmp_path, case, overrides, where):
    # Given a case that blows up while settling (1e8 g) or on its structure (a 1 GN load)
    out = tmp_path / "o"
    sets = [x for o in overrides for x in ("--set", o)]
    res = run("run", case, "--out", str(out), "--quiet", "--no-plots", *sets)
    # Then: exit 3, one line naming step, time and sphere with advice, and the failure record
    assert res.returncode == 3, res.stderr
    err = res.stderr.strip().splitlines()[-1]
    assert "blew up at step" in err and where in err and "Traceback" not in res.stderr
    s = json.loads((out / "summary.json").read_text())
    assert s["status"] == "failed" and "blew up" in s["error"]
    with h5py.File(out / "timeseries.h5") as h5:
        assert 0 < h5["time_s"].shape[0] == s["samples_written"]


TINY_RC = ["--set", "filling.count=12", "--set", "motion.frequency_hz=10", "--set", "simulation.warmup_cycles=1",
           "--set", "simulation.counted_cycles=2", "--set", "simulation.samples_per_cycle=50",
           "--set", "filling.settle_max_s=0.02", "--set", "filling.settle_min_s=0.0"]


def test_convergence_adds_dt_half_and_the_richardson_value(tmp_path):
    out = tmp_path / "c"
    res = run("run", "RC", "--out", str(out), "--quiet", "--no-plots", "--convergence", *TINY_RC)
    assert res.returncode == 0, res.stderr
    s = json.loads((out / "summary.json").read_text())
    c = s["convergence"]
    assert c["dt_s"][1] == pytest.approx(c["dt_s"][0] / 2, rel=1e-12)
    assert c["energy_per_cycle_J"][0] == s["energy_per_cycle_J"]
    e1, e2 = c["energy_per_cycle_J"]
    assert c["richardson_energy_per_cycle_J"] == pytest.approx(e2 + (e2 - e1) / (2 ** c["order"] - 1))
    assert c["difference_se_J"] > 0 and isinstance(c["resolved"], bool)
    assert "Richardson" in res.stdout


def test_convergence_refuses_a_coupled_case():
    res = run("run", "cable_ring_damper", "--convergence", "--quiet")
    assert res.returncode == 2 and res.stderr.startswith("granudamp: error: structure:")


@pytest.mark.parametrize("value, says", [("-1", "is negative"), ("two", "not a whole number")])
def test_threads_must_be_a_count(value, says):
    res = run("run", "FT", "--threads", value, "--dry-run")
    assert res.returncode == 2 and says in res.stderr.strip().splitlines()[-1]


def test_simulation_threads_is_checked_with_the_case():
    res = run("run", "FT", "--set", "simulation.threads=-2", "--dry-run")
    last = res.stderr.strip().splitlines()[-1]
    assert res.returncode == 2 and last.startswith("granudamp: error: simulation.threads")


@pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="one core: every run is serial anyway")
@pytest.mark.parametrize("args,says", [
    (["RC", "--threads", "2"], "granudamp: note: --threads 2: the run is serial: 100 spheres are under the 500"),
    (["FT", "--set", "simulation.threads=2"], "granudamp: note: simulation.threads 2: the run is serial"),
    (["RC", "--threads", "1"], None),
    (["RC"], None),                                      # the default (every core) says nothing
])
def test_threads_asked_for_a_bed_under_the_threshold_say_the_run_is_serial(args, says, tmp_path):
    res = run("run", *args, "--dry-run", "--out", str(tmp_path / "o"))
    assert res.returncode == 0, res.stderr
    notes = [line for line in res.stderr.splitlines() if "note:" in line]
    assert notes == ([] if says is None else [notes[0]]) and (says is None or notes[0].startswith(says)), notes


@pytest.mark.parametrize("sets,message", [
    (["filling.seed=-1"], "filling.seed: Input should be greater than or equal to 0"),
    (["particles.radius_m=", "particles.distribution={kind = 'normal', min_radius_m = 0.004, max_radius_m = 0.006, "
      "mean_radius_m = 0.02, std_radius_m = 0.0001}", "filling.layout='random'", "filling.count=20"],
     "particles.distribution: mean_radius_m 0.02 is outside"),
    # the rest were found only by building the case
    (["filling.grid_counts=[2, 2, 1]"], "filling.grid_counts: [2, 2, 1] holds 4 spheres, fewer than the 100"),
    (["filling.grid_counts=[4, 25, 1]"], "filling.grid_counts: a [4, 25, 1] grid of radius 0.01 m spheres does "
                                         "not fit"),
    (["particles.radii_m=[0.01]", "particles.counts=[10]", "filling.count=10"],
     "filling: the counts come from particles.counts; remove filling.count"),
    (["filling.layout='file'", "filling.positions_path='/nonexistent/positions.txt'"],
     "filling.positions_path: /nonexistent/positions.txt is not a file"),
])
def test_dry_run_refuses_what_the_run_could_not_do(sets, message, tmp_path, capsys):
    # formerly "the case is valid", then a ValueError (seed) or a sampling loop that never ended (distribution)
    from granudamp.cli import main

    out = tmp_path / "o"
    argv = ["run", "FT", "--dry-run", "--out", str(out)]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) == 2
    cap = capsys.readouterr()
    assert one_error(cap.err).startswith(message), cap.err
    assert "the case is valid" not in cap.out and not out.exists()


def one_error(err: str) -> str:
    """The message of the one error line of ``err`` (after the estimate, if the case got that far)."""
    lines = err.strip().splitlines()
    assert len(lines) <= 2 and (len(lines) == 1 or " estimate: " in lines[0]), err
    assert lines[-1].startswith("granudamp: error: "), err
    return lines[-1][len("granudamp: error: "):]


@pytest.mark.parametrize("rows,message", [
    ("0.01 0.01\n", "positions.txt has 2 columns"),
    ("0.01 0.01 0.01\n", "positions.txt has 1 spheres, the case asks for 2"),
    ("x y z\n1 2 3\n", "positions.txt: not a table of numbers"),
    ("0 0 0\n0.001 0 0\n", "positions.txt rows 1 and 2: the spheres overlap"),
])
def test_dry_run_reads_the_positions_file(rows, message, tmp_path, capsys):
    # formerly "the case is valid" for any positions file, then the run refused it
    from granudamp.cli import main

    (tmp_path / "positions.txt").write_text(rows)
    argv = ["run", "FT", "--dry-run", "--out", str(tmp_path / "o"), "--set", "filling.layout='file'",
            "--set", f"filling.positions_path='{tmp_path / 'positions.txt'}'", "--set", "filling.count=2"]
    assert main(argv) == 2
    cap = capsys.readouterr()
    assert one_error(cap.err).startswith("filling.positions_path: " + message), cap.err
    assert "the case is valid" not in cap.out


def test_dry_run_of_a_good_positions_file_is_valid(tmp_path, capsys):
    from granudamp.cli import main

    (tmp_path / "positions.txt").write_text("0 0 0\n0.05 0 0\n")
    argv = ["run", "FT", "--dry-run", "--out", str(tmp_path / "o"), "--set", "filling.layout='file'",
            "--set", f"filling.positions_path='{tmp_path / 'positions.txt'}'", "--set", "filling.count=2"]
    assert main(argv) == 0, capsys.readouterr().err
    assert "the case is valid" in capsys.readouterr().out and not (tmp_path / "o").exists()


def test_dry_run_builds_without_pouring(monkeypatch, capsys, tmp_path):
    # a poured filling runs the compiled loop: the dry run checks its radii and count, and pours nothing
    from granudamp.case import build as build_module
    from granudamp.cli import main

    def no_pour(*a, **k):
        raise AssertionError("--dry-run poured")
    from granudamp.filling import poured

    monkeypatch.setattr(build_module, "pour_cached", no_pour)    # neither a pour nor a cached bed
    monkeypatch.setattr(poured, "pour", no_pour)
    monkeypatch.setattr(build_module, "poured_capacity", no_pour)
    base = ["run", "FT", "--dry-run", "--out", str(tmp_path / "o"), "--set", "filling.layout='poured'"]
    assert main(base) == 0, capsys.readouterr().err
    assert main([*base, "--set", "filling.fill_rate=0.5"]) == 0, capsys.readouterr().err   # needs the capacity
    capsys.readouterr()
    assert main([*base, "--set", "filling.count=300"]) == 2
    assert "above random close packing" in capsys.readouterr().err


@pytest.mark.parametrize("bad", ["nan", "inf"])
def test_a_recorded_motion_with_a_nan_is_bad_input(tmp_path, capsys, bad):
    # formerly the run started and blew up (exit 3)
    from granudamp.cli import main

    t = np.arange(0, 0.2, 1e-3)
    rows = [f"{x:.6g},{0.5 * np.sin(60 * x):.6g}" for x in t]
    rows[50] = f"{t[50]:.6g},{bad}"
    csv = tmp_path / "rec.csv"
    csv.write_text("time_s,acc\n" + "\n".join(rows) + "\n")
    argv = ["run", "FT", "--out", str(tmp_path / "o"), "--quiet", "--set", "motion.type='recorded'",
            "--set", "motion.amplitude_m=", "--set", "motion.frequency_hz=", "--set", f"motion.recorded_csv='{csv}'"]
    for extra in (["--dry-run"], []):
        assert main([*argv, *extra]) == 2
        assert one_error(capsys.readouterr().err) == "motion.recorded_csv: rec.csv data row 51: not a finite number " \
                                                     "(NaN or infinity)"
    assert not (tmp_path / "o").exists()


def test_a_second_run_on_the_same_out_is_refused_while_one_runs(tmp_path, capsys):
    # formerly two runs started at once on one --out both reported success
    from granudamp.cli import main
    from granudamp.io.safety import output_lock

    out = tmp_path / "o"
    with output_lock(out.resolve()):        # as a run in progress holds it
        assert main(["run", "FT", "--out", str(out), "--quiet"]) == 2
        err = capsys.readouterr().err
        assert err.strip() == (f"granudamp: error: --out: {out.resolve()} is being written by another granudamp "
                               f"command (process {os.getpid()}); wait for it to finish or choose another folder")
        assert main(["run", "FT", "--out", str(out), "--dry-run"]) == 2    # the dry run says it would not start
        capsys.readouterr()
    assert main(["run", "FT", "--out", str(out), "--dry-run"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == []               # the lock is gone with its holder


def test_the_lock_of_a_run_in_progress_refuses_another_process(tmp_path):
    import signal
    import time

    proc = subprocess.Popen([sys.executable, "-m", "granudamp", "run", "FT", "--out", "o", *FAST,
                             "--set", "simulation.counted_cycles=50"], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        lock = tmp_path / ".o.granudamp-lock"
        t0 = time.time()
        while not (lock.exists() and lock.read_text().strip()) and time.time() - t0 < 60 and proc.poll() is None:
            time.sleep(0.05)
        res = run("run", "FT", "--out", "o", "--quiet", cwd=tmp_path)
        assert res.returncode == 2 and f"another granudamp command (process {proc.pid})" in res.stderr, res.stderr
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=60)
    assert proc.returncode == 130 and not lock.exists()
