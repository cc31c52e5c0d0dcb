"""An invariant of the motion: spheres in planes x = const of the ring, shaken across its axis, stay in them.

Contact forces between spheres of one plane lie in that plane, and so do the
ring walls' (their normals have no axial part), so nothing can move a sphere
out of its plane: the x velocity must stay exactly zero.  This is why a run
from the peers' RC lattice (11 such planes) keeps its layers in granudamp
(benchmarks/mesh_rc_ensemble.py).  One sphere moved 1 mm along the axis
collides obliquely with its neighbours and the bed leaves the planes.
"""

import numpy as np
import pytest

from granudamp.case.load import load_case
from granudamp.engine import simulate

SHORT = ["motion.frequency_hz=20", "filling.settle_min_s=0.05", "filling.settle_max_s=0.05",
         "simulation.warmup_cycles=1", "simulation.counted_cycles=1", "output.snapshots_per_cycle=4"]


def _layers(tmp_path, shift_m: float, case: str):
    # two planes of 6 spheres (R 20 mm) on the mid-gap circle of the ring, 60 degrees apart (1.1 mm gaps)
    theta = np.deg2rad(np.arange(6) * 60.0)
    pts = [[x, 0.072 * np.cos(t), 0.072 * np.sin(t), 0.02] for x in (-0.1, 0.1) for t in theta]
    pts[0][0] += shift_m
    f = tmp_path / "layers.txt"
    np.savetxt(f, pts)
    r = simulate(load_case(case, SHORT + ["filling.layout=file", f"filling.positions_path={f}", "filling.count=12"]))
    return np.asarray(pts)[:, 0], r.snapshots


@pytest.mark.parametrize("case", ["ring_cable", "ring_cable_mesh"])
def test_spheres_in_planes_across_the_axis_stay_in_them_exactly(tmp_path, case):
    x0, snaps = _layers(tmp_path, 0.0, case)
    assert len(snaps) >= 8
    for s in snaps:
        assert np.array_equal(s.positions_m[:, 0], x0) and not np.any(s.velocities_m_s[:, 0])
    # and they did move in their planes: the bed was shaken, not frozen
    assert np.max(np.abs(snaps[-1].positions_m[:, 1:] - snaps[0].positions_m[:, 1:])) > 1e-3


def test_one_sphere_out_of_its_plane_takes_the_bed_out_of_the_planes(tmp_path):
    x0, snaps = _layers(tmp_path, 0.001, "ring_cable")
    moved = np.abs(snaps[-1].positions_m[:, 0] - x0)
    assert np.count_nonzero(moved > 1e-6) >= 2
