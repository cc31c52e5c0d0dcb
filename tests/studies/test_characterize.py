"""``granudamp characterize``: the apparent-mass map as a resumable study, its identity with the work, its lookup."""

import math

import numpy as np
import pandas as pd
import pytest

from granudamp.cli import main
from granudamp.studies import StudyError
from granudamp.studies.characterize import COLUMNS, MAP_FILE, characterize_study, map_function

TINY = ["--set", "filling.count=8", "--set", "simulation.warmup_cycles=1", "--set", "simulation.samples_per_cycle=40",
        "--set", "filling.settle_max_s=0.05", "--set", "filling.settle_min_s=0.0"]


def test_the_map_is_written_and_its_loss_is_the_containers_work(tmp_path, capsys):
    out = tmp_path / "map"
    args = ["characterize", "ring_cable", "--amplitudes", "0.01,0.03", "--frequencies", "20,30", "--seeds", "2",
            "--cycles", "3", "--workers", "0", "--out", str(out), *TINY]
    assert main(args) == 0
    t = pd.read_parquet(out / MAP_FILE)
    assert list(t.columns) == list(COLUMNS) and len(t) == 4 and (t["runs"] == 2).all()
    assert (out / "apparent_mass.png").stat().st_size > 0
    # only the first harmonic of the particles' force does work on a sinusoidal motion: per cycle
    # pi c_eq w X^2 = pi w^2 M'' X^2, which the ledger's energy per cycle must match (steady, counted cycles)
    rows = pd.read_parquet(out / "results.parquet")
    for _, r in rows.iterrows():
        w = 2 * math.pi * r["motion.frequency_hz"]
        first_harmonic = math.pi * w * r["equivalent_damping_n_s_m"] * r["motion.amplitude_m"] ** 2
        assert r["work_per_cycle_J"] == pytest.approx(first_harmonic, rel=0.03)
    assert (t["m_second_kg"] > 0).all()
    assert "4 point(s) of the map" in capsys.readouterr().out
    # resumed: nothing to run again
    assert main(args) == 0
    assert "0 run(s) to do" in capsys.readouterr().err


@pytest.mark.parametrize("kwargs, match", [
    (dict(seeds=1), "at least 2 seeds"),
    (dict(amplitudes=[0.0]), "positive amplitudes"),
    (dict(overrides=["filling.layout=grid", "filling.grid_counts=[2, 2, 2]"]), "no seed changes"),
])
def test_characterize_refuses_what_has_no_map(kwargs, match):
    args = dict(amplitudes=[0.01], frequencies=[20.0], seeds=2, overrides=["filling.count=8"])
    args.update(kwargs)
    if "overrides" in kwargs:
        args["overrides"] = ["filling.count=8"] + kwargs["overrides"]
    with pytest.raises(StudyError, match=match):
        characterize_study("ring_cable", **args)


def test_a_coupled_case_is_refused():
    with pytest.raises(StudyError, match="structure"):
        characterize_study("cable_ring_damper", [0.01], [2.0])


def test_map_lookup_interpolates_in_log_amplitude_and_frequency_and_never_extrapolates():
    t = pd.DataFrame({"frequency_hz": [10.0, 10.0, 20.0, 20.0], "amplitude_m": [1e-3, 1e-2, 1e-3, 1e-2],
                      "m_prime_kg": [1.0, 2.0, 3.0, 4.0], "m_second_kg": [0.5, 1.5, 2.5, 3.5]})
    ms = map_function(t)
    w10 = 2 * math.pi * 10.0
    assert ms(w10, 1e-3) == pytest.approx(1.0 - 0.5j)
    assert ms(w10, math.sqrt(1e-3 * 1e-2)) == pytest.approx(1.5 - 1.0j)       # the middle in log X
    assert ms(2 * math.pi * 15.0, 1e-2) == pytest.approx(3.0 - 2.5j)          # the middle in frequency
    with pytest.raises(ValueError, match="outside the map"):
        ms(w10, 0.1)
    with pytest.raises(ValueError, match="outside the map"):
        ms(2 * math.pi * 30.0, 1e-3)
    assert np.isfinite(abs(ms(2 * math.pi * 20.0, 5e-3)))


def test_the_automatic_grid_brackets_the_mode_and_the_response():
    import granudamp
    from granudamp.structures.harmonic import bare_response
    from granudamp.studies.characterize import auto_grid

    damper, around = granudamp.load_case("pipe_clamp"), granudamp.load_case("pipe_cantilever")
    freqs, amps, info = auto_grid(damper, around, n_frequencies=5, n_amplitudes=8)
    s = around.structure.structure(around.base_dir)
    m_c, m_p = around.container.mass_kg, info["particle_mass_kg"]
    assert m_p == pytest.approx(1218 * 7850.0 * 4 / 3 * math.pi * 0.001 ** 3, rel=1e-12)
    f_c, f_p = s.natural_frequencies_hz(m_c, 1)[0], s.natural_frequencies_hz(m_c + m_p, 1)[0]
    assert info["modes_hz"] == [pytest.approx(f_c)]
    # from below the mode with the particles rigid to above it with the container only, and the load's own
    assert freqs[0] == pytest.approx(0.9 * f_p, rel=1e-3) and freqs[-1] == pytest.approx(1.05 * f_c, rel=1e-3)
    assert around.load.frequency_hz in freqs and len(amps) == 8 and amps == sorted(amps)
    x = [abs(bare_response(s, 2 * math.pi * f, np.zeros(s.n_dof), m, base_acceleration_m_s2=5.0).x0[s.attach_dof])
         for f in freqs for m in (m_c, m_c + m_p)]
    assert amps[0] < min(x) and amps[-1] > max(x)


def test_characterize_chooses_the_grid_it_is_not_given(tmp_path, capsys):
    assert main(["characterize", "pipe_clamp", "--around", "pipe_cantilever", "--frequencies", "30,33",
                 "--dry-run", "--out", str(tmp_path / "m")]) == 0
    cap = capsys.readouterr()
    assert "--frequencies 30,33 --amplitudes" in cap.err and "60 of 60 point(s)" in cap.out
    assert main(["characterize", "pipe_clamp", "--out", str(tmp_path / "m")]) == 2
    assert "--amplitudes: give the grid, or --around" in capsys.readouterr().err
    assert main(["characterize", "pipe_clamp", "--around", "floor_tile", "--out", str(tmp_path / "m")]) == 2
    assert "--around: a coupled case" in capsys.readouterr().err
