"""``granudamp predict``: the harmonic balance with a stored map, against the exact response of a fixed M*."""

import json
import math

import numpy as np
import pandas as pd
import pytest

import granudamp
from granudamp.cli import main
from granudamp.structures.harmonic import damping_matrix

M_PRIME, M_SECOND = 0.3, 0.05        # a map that is the same everywhere: a point mass and M'' = c/w constant


def _map(path, freqs=(2.0, 4.0, 6.0, 8.0, 10.0), amps=(1e-7, 1e-4, 100.0), m_second=M_SECOND,
         m_prime=M_PRIME):
    rows = [{"frequency_hz": f, "amplitude_m": a, "m_prime_kg": m_prime, "m_second_kg": m_second}
            for f in freqs for a in amps]
    pd.DataFrame(rows).to_parquet(path, index=False)
    return path


def test_predict_with_a_fixed_apparent_mass_gives_the_exact_response(tmp_path, capsys):
    mp = _map(tmp_path / "apparent_mass.parquet")
    out = tmp_path / "pred"
    assert main(["predict", "shaft_rig", "--damper", str(tmp_path), "--band", "3,9", "--steps", "61",
                 "--out", str(out)]) == 0
    d = json.loads((out / "predict.json").read_text())
    case = granudamp.load_case("shaft_rig")
    s = case.structure.structure(case.base_dir)
    mc = case.container.mass_kg
    c = damping_matrix(s, mc)[0, 0]
    k, m, f0 = s.stiffness[0, 0], s.mass[0, 0] + mc, case.load.amplitude
    w = 2 * math.pi * np.array(d["frequency_hz"])
    exact = np.abs(f0 / (k - w * w * (m + M_PRIME) + 1j * w * c + 1j * w * w * M_SECOND))
    assert np.allclose(d["up_m"], exact, rtol=1e-9) and np.allclose(d["down_m"], exact, rtol=1e-9)
    assert np.allclose(d["bare_m"], np.abs(f0 / (k - w * w * m + 1j * w * c)), rtol=1e-9)
    # the solve's time is recorded (its targets are timed by benchmarks/bench_predict.py, never here)
    assert d["jumps_up_hz"] == [] and d["jumps_down_hz"] == [] and d["solve_s"] > 0.0
    assert (out / "predict.png").stat().st_size > 0
    assert "61 frequencies" in capsys.readouterr().out
    # a rerun replaces granudamp's own files
    assert main(["predict", "shaft_rig", "--damper", str(mp), "--band", "3,9", "--out", str(out)]) == 0


FREE_DECAY = """name = "decay"
[particles]
radius_m = 0.005
material = { density_kg_m3 = 7850.0, youngs_modulus_pa = 2.0e11, poisson_ratio = 0.3 }
[container]
type = "box"
size_m = [0.03, 0.03, 0.03]
mass_kg = 0.1
material = { density_kg_m3 = 7850.0, youngs_modulus_pa = 2.0e11, poisson_ratio = 0.3 }
[contact]
particle_particle = { restitution = 0.5, friction = 0.3 }
particle_wall = { restitution = 0.5, friction = 0.3 }
[filling]
count = 4
[structure]
type = "sdof"
mass_kg = 1.0
stiffness_n_m = 1000.0
duration_s = 1.0
[load]
type = "free_decay"
initial_displacement_m = 0.001
"""


@pytest.mark.parametrize("argv, match", [
    (["floor_tile"], "needs a coupled case"),
    (["shaft_rig", "--band", "1,9"], "leaves the map's frequencies"),
    (["DECAY"], "load.type"),
    (["shaft_rig", "--psd", "PSD"], "--psd"),
    (["shaft_rig", "--psd", "NOPE.csv"], "--psd"),
])
def test_predict_refuses_in_one_line(tmp_path, capsys, argv, match):
    _map(tmp_path / "apparent_mass.parquet")
    (tmp_path / "decay.toml").write_text(FREE_DECAY)
    # a PSD that does not cover the band (the map's frequencies, 2-10 Hz)
    (tmp_path / "psd.csv").write_text("frequency_hz,psd_g2_hz\n4,0.01\n20,0.01\n")
    subs = {"DECAY": str(tmp_path / "decay.toml"), "PSD": str(tmp_path / "psd.csv"),
            "NOPE.csv": str(tmp_path / "nope.csv")}
    argv = [subs.get(a, a) for a in argv]
    assert main(["predict", *argv, "--damper", str(tmp_path), "--out", str(tmp_path / "p")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and match in err[0]


def test_predict_refuses_a_response_beyond_the_maps_amplitudes(tmp_path, capsys):
    _map(tmp_path / "apparent_mass.parquet", amps=(1e-7, 1e-6))
    assert main(["predict", "shaft_rig", "--damper", str(tmp_path), "--band", "3,9", "--out",
                 str(tmp_path / "p")]) == 2
    assert "leaves the map's amplitudes" in capsys.readouterr().err


def test_predict_a_base_acceleration_and_a_random_base_psd(tmp_path, capsys):
    """pipe_cantilever (base_harmonic) with a fixed M*: the absolute transmissibility, and a PSD in g^2/Hz."""
    freqs = (20.0, 30.0, 40.0, 50.0)
    m_prime, m_second = 0.02, 2e-4     # light, and a light dashpot (0.04 N s/m at 33 Hz): the mode keeps its peak
    _map(tmp_path / "apparent_mass.parquet", freqs=freqs, amps=(1e-9, 1e-4, 10.0), m_second=m_second,
         m_prime=m_prime)
    (tmp_path / "psd.csv").write_text("frequency_hz,psd_g2_hz\n20,0.01\n30,0.04\n50,0.04\n")
    out = tmp_path / "pred"
    assert main(["predict", "pipe_cantilever", "--damper", str(tmp_path), "--band", "25,45", "--steps", "41",
                 "--psd", str(tmp_path / "psd.csv"), "--out", str(out)]) == 0
    d = json.loads((out / "predict.json").read_text())
    case = granudamp.load_case("pipe_cantilever")
    s = case.structure.structure(case.base_dir)
    mc, a_b = case.container.mass_kg, case.load.acceleration_m_s2
    c = damping_matrix(s, mc)
    m = s.mass.copy()
    m[s.attach_dof, s.attach_dof] += mc
    e = np.zeros(s.n_dof)
    e[s.attach_dof] = 1.0
    w = 2 * math.pi * np.array(d["frequency_hz"])
    # the exact response: the point mass and dashpot of M* are part of the structure, in relative coordinates
    mstar = m_prime - 1j * m_second
    exact = []
    for wk in w:
        dyn = s.stiffness - wk * wk * (m + mstar * np.outer(e, e)) + 1j * wk * c
        y = np.linalg.solve(dyn, -(m + mstar * np.outer(e, e)) @ s.base_influence * a_b)
        exact.append(abs(y[s.attach_dof] - a_b / wk ** 2))
    assert np.allclose(d["up_m"], exact, rtol=1e-8)
    assert d["load"] == {"type": "base_harmonic", "base_acceleration_m_s2": a_b}
    (mode,) = d["modes"]
    assert mode["mode"] == 1 and 25 < mode["peak_hz"] < 45 and mode["added_damping_ratio"] > 0
    r = d["random"]
    # the band 25-45 Hz of the table, a straight line in log-log from 20 to 30 Hz: S = 0.01 (f/20)^n
    n = math.log(4.0) / math.log(1.5)
    area = 0.01 * 20 / (n + 1) * ((30 / 20) ** (n + 1) - (25 / 20) ** (n + 1)) + 0.04 * (45 - 30)
    assert r["input_rms_m_s2"] == pytest.approx(9.80665 * math.sqrt(area), rel=1e-5)
    assert r["rms_acceleration_m_s2"] < r["bare_rms_acceleration_m_s2"] and r["iterations"] <= 2
    assert r["solve_s"] > 0.0 and d["solve_s"] > 0.0       # recorded; timed by benchmarks/bench_predict.py
    assert {"predict.png", "random.png", "report.html"} <= {p.name for p in out.iterdir()}
    html = (out / "report.html").read_text()
    assert "Modes in the band" in html and "Random base acceleration" in html
    from browser import open_page

    page = open_page(out / "report.html", expressions={
        "images": "[...document.images].map(i => i.complete && i.naturalWidth > 0)"})
    assert page.errors == [] and page.outside_requests == []
    assert len(page.values["images"]) == 2 and all(page.values["images"])
    assert "random base acceleration" in capsys.readouterr().out
