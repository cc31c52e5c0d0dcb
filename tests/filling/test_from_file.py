"""``filling.layout = "file"``: the spheres start exactly where the file puts them, or one line says why not."""

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

import granudamp
from granudamp.case.build import build
from granudamp.case.load import load_case
from granudamp.filling import FillError

PEERS = Path(__file__).resolve().parents[2] / "peers"


def _case(tmp_path, rows: str, count: int, extra: str = "") -> Path:
    (tmp_path / "pos.txt").write_text(rows)
    src = Path(granudamp.__file__).parent / "case/embedded/floor_tile.toml"
    text = src.read_text()
    head, _, tail = text.partition("[filling]")
    rest = tail.split("\n[", 1)[1]
    case = tmp_path / "ft_file.toml"
    case.write_text(head + f'[filling]\ncount = {count}\nlayout = "file"\npositions_path = "pos.txt"\n'
                    f'settle_max_s = 0.0\n{extra}\n[' + rest)
    return case


def test_positions_are_taken_bitwise_and_sorted_by_cavity(tmp_path):
    rows = "# x y z r\n0.0 0.0 0.0 0.01\n0.1 0.02 0.0 0.01\n-0.2, -0.04, 0.0, 0.01\n".replace(", ", " ")
    b = build(load_case(str(_case(tmp_path, rows, 3))))
    want = np.array([[0.0, 0.0, 0.0], [0.1, 0.02, 0.0], [-0.2, -0.04, 0.0]])
    assert np.array_equal(b.positions_m, want)
    assert b.model.n == 3
    csv = "# x, y, z\n0.0, 0.0, 0.0\n0.1,0.02,0.0\n-0.2, -0.04, 0.0\n"          # commas work too
    assert np.array_equal(build(load_case(str(_case(tmp_path, csv, 3)))).positions_m, want)


@pytest.mark.parametrize("rows, count, words", [
    ("0 0 0\n0.1 0 0\n", 3, "has 2 spheres, the case asks for 3"),
    ("0 0 0\n0.015 0 0\n", 2, "rows 1 and 2: the spheres overlap"),
    ("0 0 0\n0.3 0 0\n", 2, "row 2: the sphere at (0.3, 0, 0) m is in none of the cavities"),
    ("0 0 0 0.02\n", 1, "row 1: radius 0.02 m, the case's is 0.01 m"),
    ("0 0\n", 1, "has 2 columns"),
    ("0 0 nan\n", 1, "row 1: not a finite number"),
])
def test_bad_positions_are_one_line_naming_the_key(tmp_path, rows, count, words):
    case = _case(tmp_path, rows, count)
    with pytest.raises(FillError, match="filling.positions_path") as exc:
        build(load_case(str(case)))
    assert words in str(exc.value)
    if "overlap" not in words:      # the CLI's one line is checked once (each run is a process start)
        return
    res = subprocess.run([sys.executable, "-m", "granudamp", "run", str(case), "--out", str(tmp_path / "out"),
                          "--quiet"], capture_output=True, text=True)
    errors = [x for x in res.stderr.strip().splitlines() if x.startswith("granudamp: error:")]
    assert res.returncode == 2 and len(errors) == 1 and words in errors[0], res.stderr
    assert res.stderr.strip().splitlines()[-1] == errors[0] and "Traceback" not in res.stderr
    assert not (tmp_path / "out").exists()


def test_a_dense_random_fill_granudamp_placed_reads_back_bitwise(tmp_path):
    """The random layout's jammed fills (relaxed to its own 1e-3) start again from their file: the same spheres."""
    placed = build(load_case("pipe_clamp", ["filling.fill_rate=1.0"]))     # 2030 spheres: jams, then relaxes
    r = placed.model.radius_m[0]
    gaps = [np.linalg.norm(placed.positions_m[i] - placed.positions_m[j])
            for i, j in cKDTree(placed.positions_m).query_pairs(2 * r)]
    assert 2 * r - min(gaps) > 1e-3 * r             # the relaxation leaves a little more than 1e-3 here
    f = tmp_path / "placed.txt"
    np.savetxt(f, placed.positions_m, fmt="%.17e")
    again = build(load_case("pipe_clamp", ["filling.fill_rate=", "filling.full_count=", "filling.count=2030",
                                           "filling.layout=file", f"filling.positions_path={f}"]))
    assert np.array_equal(again.positions_m, placed.positions_m)


def test_the_key_and_the_layout_go_together(tmp_path):
    case = _case(tmp_path, "0 0 0\n", 1).read_text()
    for text, words in ((case.replace('layout = "file"\n', ""), "positions_path goes with layout"),
                        (case.replace("count = 1\n", "fill_ratio = 0.1\n"), "the file layout needs count")):
        p = tmp_path / "bad.toml"
        p.write_text(text)
        with pytest.raises(Exception, match=words):
            load_case(str(p))


def _peers_ring_packing(folder: Path) -> Path:
    """``RC_particles.txt`` as the peers' harness (``peers/gen_geometry.py``) writes it, into ``folder``."""
    spec = importlib.util.spec_from_file_location("peers_gen_geometry", PEERS / "gen_geometry.py")
    gen = importlib.util.module_from_spec(spec)
    path, cases = list(sys.path), sys.modules.get("cases")
    try:
        spec.loader.exec_module(gen)       # it puts peers/ on sys.path to import its cases.py
    finally:
        sys.path[:] = path
        sys.modules.pop("cases", None)
        if cases is not None:
            sys.modules["cases"] = cases
    fam = gen.FAMILIES["RC"]
    gen.GEOM = str(folder)
    gen.write_particles("RC", gen.rc_particles(fam), fam["R"])
    return folder / "RC_particles.txt"


def test_the_peers_ring_packing_loads_into_the_ring_mesh_and_the_annulus(tmp_path):
    p = np.loadtxt(_peers_ring_packing(tmp_path))
    p[:, :3] += load_case("ring_cable_mesh").container.translate_m     # moved as the case moves their mesh
    np.savetxt(tmp_path / "rc.txt", p)
    for name in ("ring_cable", "ring_cable_mesh"):
        b = build(load_case(name, ["filling.layout=file", f"filling.positions_path={tmp_path / 'rc.txt'}"]))
        assert np.array_equal(b.positions_m, p[:, :3])
