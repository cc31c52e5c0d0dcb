"""The one ``--set`` rule (granudamp.case.load.set_key): a key of an exclusive group drops its competitors."""

import ast
from pathlib import Path

import pytest

from granudamp import CaseError, load_case
from granudamp.case import embedded_cases
from granudamp.case.load import apply_overrides, set_key
from granudamp.case.schema import EXCLUSIVE_GROUPS

SRC = Path(__file__).resolve().parents[2] / "src" / "granudamp"


def test_setting_one_amount_drops_the_others():
    case = load_case("ring_cable", ["filling.fill_ratio=0.3"])          # the case gives filling.count
    assert case.filling.count is None and case.filling.fill_ratio == 0.3
    case = load_case("pipe_clamp", ["filling.count=305"])               # the case gives fill_rate + full_count
    assert case.filling.count == 305 and case.filling.fill_rate is None


def test_setting_one_size_drops_the_others_and_their_companions():
    case = load_case("ring_cable", ["particles.radii_m=[0.015, 0.02]", "particles.counts=[30, 20]"])
    assert case.particles.radius_m is None and case.particles.counts == [30, 20]
    data = {"particles": {"radii_m": [0.01, 0.02], "counts": [1, 2]}}
    set_key(data, "particles.radius_m", 0.01)
    assert data == {"particles": {"radius_m": 0.01}}
    set_key(data, "particles.distribution", {"kind": "uniform", "min_radius_m": 0.01, "max_radius_m": 0.02})
    assert list(data["particles"]) == ["distribution"]


def test_dt_s_and_dt_fraction_replace_each_other():
    case = load_case("floor_tile", ["simulation.dt_s=2e-6", "simulation.dt_fraction=0.1"])
    assert case.simulation.dt_s is None and case.simulation.dt_fraction == 0.1


def test_the_poured_layout_drops_full_count():
    case = load_case("pipe_clamp", ["filling.layout='poured'"])
    assert case.filling.full_count is None and case.filling.fill_rate == 0.6


def test_an_empty_value_still_removes_a_key_without_making_a_section():
    data = {"filling": {"count": 3}}
    assert apply_overrides(data, ["filling.count=", "structure.mass_kg="]) == {"filling": {}}
    case = load_case("ring_cable", ["filling.count=", "filling.fill_ratio=0.3"])
    assert case.filling.fill_ratio == 0.3
    with pytest.raises(CaseError, match="^filling.count.x: count is not a section"):
        apply_overrides({"filling": {"count": 3}}, ["filling.count.x=1"])


def test_a_file_that_gives_two_amounts_is_still_an_error(tmp_path):
    p = tmp_path / "c.toml"
    p.write_text(embedded_cases()["ring_cable"].read_text().replace("[filling]\n", "[filling]\nfill_ratio = 0.3\n"))
    with pytest.raises(CaseError, match="^filling: give only one of count, fill_ratio, mass_ratio and fill_rate"):
        load_case(p)


def test_the_exclusive_groups_are_declared_once():
    """No module but case/schema.py spells out two alternatives of a group in one literal (a copy of it)."""
    firsts = [{alt[0] for alt in alts} for alts in EXCLUSIVE_GROUPS.values()]
    copies = []
    for path in sorted(SRC.rglob("*.py")):
        if path == SRC / "case" / "schema.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, (ast.Tuple, ast.List, ast.Set)):
                names = {e.value for e in node.elts if isinstance(e, ast.Constant) and isinstance(e.value, str)}
                if any(len(names & group) >= 2 for group in firsts):
                    copies.append(f"{path.relative_to(SRC)}:{node.lineno}")
    assert not copies, copies


def test_a_file_that_gives_dt_s_and_dt_fraction_is_refused(tmp_path):
    # formerly dt_s silently won over the dt_fraction beside it
    p = tmp_path / "c.toml"
    text = embedded_cases()["floor_tile"].read_text()
    assert "[simulation]\ndt_fraction = 0.2\n" in text
    p.write_text(text.replace("[simulation]\n", "[simulation]\ndt_s = 2e-6\n"))
    with pytest.raises(CaseError, match=r"^simulation.dt_fraction: dt_s is given too, and dt_s replaces dt_fraction"):
        load_case(p)
    assert load_case(p, ["simulation.dt_fraction="]).simulation.dt_s == 2e-6      # one of them: accepted
    assert load_case(p, ["simulation.dt_fraction=0.1"]).simulation.dt_s is None   # --set drops the other


def test_a_stored_case_with_dt_s_validates_again():
    # a stored case (model_dump) holds dt_s and the default dt_fraction: re-validating it is no user's doing
    from granudamp.case.load import validate_case

    case = load_case("floor_tile", ["simulation.dt_s=2e-6"])
    again = validate_case(case.model_dump(mode="json"), case.base_dir)
    assert again.simulation.dt_s == 2e-6


@pytest.mark.parametrize("item,message", [
    ("=5", "--set =5: the key before '=' is empty"),
    (" =5", "--set  =5: the key before '=' is empty"),
    ("motion.amplitude_m=0.01\nmotion.frequency_hz = 3", "--set motion.amplitude_m: the value holds a line break"),
    ("case.name='a\rb'", "--set case.name: the value holds a line break"),
])
def test_a_set_without_a_key_or_with_a_line_break_is_refused(item, message):
    # formerly '=5' said "unknown key", and the second line of a value was silently dropped
    with pytest.raises(CaseError) as info:
        load_case("floor_tile", [item])
    assert str(info.value).startswith(message), str(info.value)


def test_a_case_file_with_a_byte_order_mark_is_read(tmp_path):
    # formerly "Invalid statement (at line 1, column 1)"
    p = tmp_path / "c.toml"
    p.write_bytes(b"\xef\xbb\xbf" + embedded_cases()["floor_tile"].read_bytes())
    assert load_case(p).name == "floor_tile"


def test_an_embedded_name_wins_over_a_folder_of_that_name(tmp_path, monkeypatch):
    # `granudamp run FT --out FT`, then `granudamp run FT` again in the same folder: FT/ is the run's output,
    # never a case file, so the name is the embedded case (it was "case: FT is a folder, not a TOML file")
    monkeypatch.chdir(tmp_path)
    (tmp_path / "FT").mkdir()
    (tmp_path / "floor_tile").mkdir()
    assert load_case("FT").name == "floor_tile"
    assert load_case("floor_tile").name == "floor_tile"
    (tmp_path / "no_such_case").mkdir()
    with pytest.raises(CaseError, match="is a folder, not a TOML file"):
        load_case("no_such_case")
