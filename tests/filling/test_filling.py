import numpy as np
import pytest

from granudamp.filling import FillError, place
from granudamp.geometry.containers import Annulus, Box, SectorClamp
from support import brute_force_pairs


def _check(container, x, r, cav):
    cavs = container.cavities()
    for i in range(len(r)):
        assert cavs[cav[i]].clearance(x[i:i + 1])[0] >= r[i] * (1 - 2e-3)
    d = np.linalg.norm(x[:, None] - x[None], axis=2) + np.eye(len(r))
    same = cav[:, None] == cav[None, :]
    assert np.all((d >= (r[:, None] + r[None, :]) * (1 - 2e-3)) | ~same)


def test_random_fill_of_dense_ring_needs_relaxation_and_works():
    # RC: 100 spheres R 20 mm in a 44 mm gap: random addition jams, relaxation finishes it
    ring = Annulus(inner_diameter_m=0.1, outer_diameter_m=0.188, length_m=0.4587)
    r = np.full(100, 0.02)
    cav = np.zeros(100, np.int64)
    x = place(ring, r, cav, "random", np.random.default_rng(1))
    _check(ring, x, r, cav)


def test_polydisperse_fill_in_clamp_cavities_is_reproducible():
    clamp = SectorClamp(inner_diameter_m=0.0225, outer_diameter_m=0.04, length_m=0.026, n_cavities=4,
                    radial_wall_m=0.003, first_angle_deg=45)
    rng = np.random.default_rng(0)
    r = rng.uniform(0.0008, 0.0012, 400)
    cav = np.arange(400) % 4
    x1 = place(clamp, r, cav, "random", np.random.default_rng(7))
    x2 = place(clamp, r, cav, "random", np.random.default_rng(7))
    _check(clamp, x1, r, cav)
    assert np.array_equal(x1, x2)


def test_a_cavity_a_thousand_kilometres_across_is_filled_without_a_huge_cell_grid():
    # the bad-input fuzzer's case (outer_diameter_m = 1e6: millimetres read as metres): the random addition's
    # cell grid would have been 1e18 cells of 2 mm; it is capped, and the spheres still clear each other
    clamp = SectorClamp(inner_diameter_m=0.027, outer_diameter_m=1e6, length_m=0.02, n_cavities=6,
                        radial_wall_m=0.003, first_angle_deg=0.0)
    r = np.full(50, 0.001)
    cav = np.zeros(50, np.int64)
    x = place(clamp, r, cav, "random", np.random.default_rng(1))
    _check(clamp, x, r, cav)


def test_grid_layout_is_the_floor_tile_monolayer():
    box = Box(size_m=(0.5, 0.138, 0.022))
    r = np.full(100, 0.01)
    x = place(box, r, np.zeros(100, np.int64), "grid", np.random.default_rng(0), (25, 4, 1))
    _check(box, x, r, np.zeros(100, np.int64))
    # 4 rows against the y = min wall: the group is 0.08 m wide
    assert x[:, 1].max() + 0.01 - (x[:, 1].min() - 0.01) == pytest.approx(0.08)
    assert len(brute_force_pairs(x, r, np.zeros(100, np.int64), 1e-9)) == 24 * 4 + 25 * 3


def test_too_many_spheres_fail_with_a_count():
    box = Box(size_m=(0.1, 0.1, 0.1))
    r = np.full(300, 0.01)  # fill 1.26 (the case checks catch this earlier; here the packer)
    with pytest.raises(FillError, match="do not fit"):
        place(box, r[:140], np.zeros(140, np.int64), "random", np.random.default_rng(0))


def test_sphere_larger_than_cavity_fails():
    box = Box(size_m=(0.1, 0.1, 0.01))
    with pytest.raises(FillError, match="larger than"):
        place(box, np.full(3, 0.006), np.zeros(3, np.int64), "random", np.random.default_rng(0))


def test_the_relaxation_of_a_jammed_fill_stops_on_a_signal():
    # the dense ring jams and relaxes (above): a SIGTERM during the relaxation ends it within a sweep
    from granudamp.core import interrupt
    from granudamp.filling import random as random_layout

    ring = Annulus(inner_diameter_m=0.1, outer_diameter_m=0.188, length_m=0.4587)
    sweeps = []
    project = random_layout._project

    def counted(*a):
        sweeps.append(1)
        interrupt._flag["signal"] = "SIGTERM"   # as the handler sets it
        return project(*a)

    with interrupt.handling(), pytest.MonkeyPatch.context() as mp:
        mp.setattr(random_layout, "_project", counted)
        with pytest.raises(interrupt.Interrupted, match=r"interrupted \(SIGTERM\) while placing the spheres"):
            place(ring, np.full(100, 0.02), np.zeros(100, np.int64), "random", np.random.default_rng(1))
    assert len(sweeps) == 1
