"""Poured filling: random-packing densities, overlaps of the contact law only, the cached capacity."""

import math

import numpy as np
import pytest

from granudamp.case.build import build
from granudamp.case.load import validate_case
from granudamp.core.errors import CaseError
from granudamp.filling.poured import split_by_capacity

SOFT = {"density_kg_m3": 2500.0, "shear_modulus_pa": 1.0e7, "poisson_ratio": 0.3}   # large step: fast


def _case(**filling):
    return validate_case({
        "name": "poured_box",
        "particles": {"radius_m": 0.005, "material": SOFT},
        "container": {"type": "box", "size_m": [0.06, 0.06, 0.08], "material": SOFT},
        "contact": {"particle_particle": {"restitution": 0.3, "friction": 0.3, "rolling_friction": 0.01},
                    "particle_wall": {"restitution": 0.3, "friction": 0.3, "rolling_friction": 0.01}},
        "filling": {"layout": "poured", **filling},
        "motion": {"amplitude_m": 0.001, "frequency_hz": 10.0, "direction": [0.0, 0.0, 1.0]},
    }, ".")


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    with pytest.MonkeyPatch.context() as mp:       # a cache of its own, for the module's tests
        mp.setenv("GRANUDAMP_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
        yield build(_case(fill_rate=1.0))


def test_pouring_reaches_random_packing_in_a_box(full):
    from scipy.spatial import cKDTree

    info = full.filling_info
    # a box 6 x 6 x 8 diameters: 0.498 of its volume (measured), lowered from random packing by the walls
    assert 0.47 <= info["poured_capacity_fill_ratio"] <= 0.53
    assert info["poured_capacity"] == full.model.n and info["fill_rate"] == 1.0
    x, r = full.positions_m, full.model.radius_m
    assert x[:, 2].max() + r[0] > 0.04 - 3 * r[0]          # filled to the lid (the box spans z -0.04..0.04)
    # the core, 1.5 radii and more from the side walls, below the free surface: random packing (0.588 measured)
    p = np.random.default_rng(0).uniform([-0.015, -0.015, -0.03], [0.015, 0.015, 0.025], (40000, 3))
    phi_core = float(np.mean(cKDTree(x).query(p)[0] < r[0]))
    assert 0.56 <= phi_core <= 0.64


def test_poured_bed_has_only_the_contact_laws_overlaps(full):
    x, r = full.positions_m, full.model.radius_m
    d = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(r.size)
    overlap = (r[:, None] + r[None]) - d
    # Hertz under the bed's weight: a column of ~10 spheres on one contact, delta = (3F/(4E*sqrt(R/2)))^(2/3)
    e_star = 2 * 1.0e7 * (1 + 0.3) / (2 * (1 - 0.3 ** 2))
    f = 10 * 2500.0 * 4 / 3 * math.pi * r[0] ** 3 * 9.81
    hertz = (3 * f / (4 * e_star * math.sqrt(r[0] / 2))) ** (2 / 3)
    assert 0 < overlap.max() < 3 * hertz < 0.05 * r[0]
    hi = np.array([0.03, 0.03, 0.04])
    lo = -hi
    assert np.all(x - r[:, None] > lo - 3 * hertz) and np.all(x + r[:, None] < hi + 3 * hertz)


def test_capacity_is_cached_and_a_count_above_it_is_refused(full):
    cap = full.filling_info["poured_capacity"]
    again = build(_case(fill_rate=0.5))
    assert again.filling_info["poured_capacity"] == cap and again.model.n == round(0.5 * cap)
    with pytest.raises(CaseError, match=rf"{cap + 1} spheres asked for, more than the poured capacity of {cap}"):
        build(_case(count=cap + 1))


def test_poured_needs_gravity_and_no_full_count():
    with pytest.raises(CaseError, match="full_count"):
        _case(fill_rate=0.5, full_count=10)


def test_split_by_capacity():
    assert split_by_capacity(10, [5, 5]) == [5, 5]
    assert split_by_capacity(7, [10, 4]) == [5, 2]
    assert sum(split_by_capacity(999, [301, 305, 290, 299])) == 999


def test_a_bed_is_poured_once_and_read_back_to_the_bit(tmp_path, monkeypatch):
    import granudamp.filling.poured as poured

    monkeypatch.setenv("GRANUDAMP_CACHE_DIR", str(tmp_path))
    first = build(_case(fill_rate=0.3, seed=4))
    beds = sorted((tmp_path / "beds").glob("*.npz"))
    assert len(beds) == 1
    calls = []
    real = poured.pour
    monkeypatch.setattr(poured, "pour", lambda *a, **k: calls.append(1) or real(*a, **k))
    again = build(_case(fill_rate=0.3, seed=4))
    assert calls == [] and np.array_equal(again.positions_m, first.positions_m)
    assert again.positions_m.tobytes() == first.positions_m.tobytes()
    other = build(_case(fill_rate=0.3, seed=5))              # another seed: another bed, poured and kept
    assert calls == [1] and len(list((tmp_path / "beds").glob("*.npz"))) == 2
    assert not np.array_equal(other.positions_m, first.positions_m)
    beds[0].write_bytes(b"not a bed")                        # a damaged file is poured afresh, to the same bed
    mended = build(_case(fill_rate=0.3, seed=4))
    assert calls == [1, 1] and mended.positions_m.tobytes() == first.positions_m.tobytes()
    beds[0].write_bytes(beds[0].read_bytes()[:200])          # so is a truncated one
    assert build(_case(fill_rate=0.3, seed=4)).positions_m.tobytes() == first.positions_m.tobytes()
    assert calls == [1, 1, 1]
    monkeypatch.setattr(poured, "MAX_BEDS", 1)               # the cache keeps the beds last used
    build(_case(fill_rate=0.3, seed=6))
    assert len(list((tmp_path / "beds").glob("*.npz"))) == 1 and calls == [1, 1, 1, 1]
    build(_case(fill_rate=0.3, seed=6))                      # the one kept is the newest
    assert calls == [1, 1, 1, 1]


def test_the_bed_key_follows_what_the_pour_reads(tmp_path, monkeypatch):
    from dataclasses import replace

    from granudamp.filling.poured import bed_key

    monkeypatch.setenv("GRANUDAMP_CACHE_DIR", str(tmp_path))
    model = build(_case(fill_rate=0.3)).model
    supply = {0: np.full(20, 0.005)}
    key = bed_key(model, supply, 2500.0, 1)
    assert bed_key(replace(model, motion=None), supply, 2500.0, 1) == key       # the motion is not poured
    assert bed_key(model, supply, 2500.0, 2) != key
    assert bed_key(model, {0: np.full(21, 0.005)}, 2500.0, 1) != key
    assert bed_key(model, supply, 2600.0, 1) != key
    assert bed_key(replace(model, dt_s=model.dt_s * 1.01), supply, 2500.0, 1) != key
    assert bed_key(replace(model, pp_par=model.pp_par * 1.01), supply, 2500.0, 1) != key


def test_the_bed_does_not_depend_on_the_motion(tmp_path, monkeypatch):
    # the run's step is lowered to whole steps per output sample, so it moves with the frequency; the pour's must
    # not: a map over frequencies at one fill rate pours one bed (a capacity found at one frequency once fell a
    # sphere short of a 95 % fill poured at another)
    monkeypatch.setenv("GRANUDAMP_CACHE_DIR", str(tmp_path))
    data = _case(fill_rate=0.4).model_dump(mode="json", exclude_none=True)
    runs = []
    for f in (10.0, 13.7):
        data["motion"]["frequency_hz"] = f
        runs.append(build(validate_case(data, ".")))
    assert runs[0].model.dt_s != runs[1].model.dt_s
    assert runs[0].positions_m.tobytes() == runs[1].positions_m.tobytes()
    assert len(list((tmp_path / "beds").glob("*.npz"))) == 1
