"""The finely tessellated ring of validate's mesh-vs-primitive check, and how a pair's seeds are pooled."""

import math

import numpy as np
import pytest

from granudamp.case.load import load_case
from granudamp.geometry.mesh import mesh_defects, mesh_volume_m3, read_mesh
from granudamp.verify.mesh_walls import RING_SECTIONS, _pooled, fine_ring


def test_fine_ring_is_the_annulus_as_a_closed_polygon_prism(tmp_path):
    path = fine_ring(tmp_path / "ring.stl")
    v, f = read_mesh(str(path))
    assert len(f) == 8 * RING_SECTIONS and mesh_defects(v, f, 0.02) == []
    ann = load_case("ring_cable").container
    ro, ri, length = ann.outer_diameter_m / 2, ann.inner_diameter_m / 2, ann.length_m
    # a regular n-gon with its vertices on the circle of radius r has area (n / 2) r^2 sin(2 pi / n);
    # binary STL stores float32 coordinates (relative error 6e-8 each)
    n = RING_SECTIONS
    assert mesh_volume_m3(v, f) == pytest.approx(0.5 * n * math.sin(2 * math.pi / n) * (ro ** 2 - ri ** 2) * length,
                                                 rel=1e-6)
    # axis x, centred on the origin as the annulus primitive
    assert np.allclose(v.min(axis=0), [-length / 2, -ro, -ro], atol=1e-7)
    assert np.allclose(v.max(axis=0), [length / 2, ro, ro], atol=1e-7)
    rad = np.hypot(v[:, 1], v[:, 2])
    assert np.allclose(rad[rad < 0.07], ri, atol=1e-7) and np.allclose(rad[rad > 0.07], ro, atol=1e-7)
    # and it loads as the mesh case does, with the shift of the peers' mesh taken off
    case = load_case("ring_cable_mesh", [f"container.path={path}", "container.translate_m=[0, 0, 0]"])
    assert case.container.path == str(path)


def test_pooled_seeds_give_the_mean_and_its_standard_error_over_the_seeds():
    runs = [{"case": "c", "overrides": [], "seed": s, "energy_per_cycle_J": e, "dissipated_per_cycle_J": [e, e],
             "dt_s": 1e-6, "n_particles": 3, "loop_s": 1.0} for s, e in ((1, 1.0), (2, 2.0), (3, 3.0))]
    p = _pooled(runs)
    assert p["energy_per_cycle_J"] == 2.0 and p["se_J"] == pytest.approx(1.0 / math.sqrt(3))
    assert p["seeds"] == [1, 2, 3] and p["counted_cycles"] == 2 and p["loop_s"] == 3.0
    one = _pooled([dict(runs[0], dissipated_per_cycle_J=[1.0, 2.0, 3.0])])
    assert one["energy_per_cycle_J"] == 1.0 and one["se_J"] == pytest.approx(1.0 / math.sqrt(3))
