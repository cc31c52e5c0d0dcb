"""Verification suite: contacts against exact answers, the ledger on dampers.

``granudamp validate`` runs the problems below, prints one table (problem,
quantity, expected, obtained, error, tolerance, pass/fail), writes
``validation.json`` and ``report.md`` with one figure per problem, and exits
non-zero if any check fails.

Contact level: the eight tests of [ChungOoi2011], with the parameters
rebuilt from public implementations (:mod:`.chung_ooi`; test 8's from Kratos
and pysph); the
restitution sweep (textbook damping, clipped no-tension force, calibrated
no-tension damping; Hertz and linear; sphere-sphere and sphere-wall); a
grazing frictional impact sweep checking that no contact gains energy; the
order of accuracy in dt of each mechanism alone against an exact answer;
single impacts on a face, a ridge edge and a ridge vertex of a triangle mesh
against the plane (:mod:`.mesh_walls`); the harmonic balance of ``granudamp
predict`` against exact linear and cubic answers (:mod:`.harmonic`).  Damper
level: the energy balance residual and the change of the energy per cycle
when dt is halved, judged against its standard error, on the embedded
cases (:mod:`.convergence`); full mode also runs FT, RC and PP as a mesh and
as their analytic primitive (:func:`.mesh_walls.mesh_vs_primitive`).
"""

from __future__ import annotations

from ..core import interrupt
from .checks import Problem
from .chung_ooi import (
    chung_ooi_1_2,
    chung_ooi_3,
    chung_ooi_4,
    chung_ooi_5,
    chung_ooi_6,
    chung_ooi_7,
    chung_ooi_8,
)
from .contact_sweeps import grazing_impacts, restitution_sweep
from .dampers import damper_closure
from .harmonic import harmonic_balance
from .mechanisms import mechanism_orders
from .mesh_walls import mesh_impacts, mesh_vs_primitive


def suite(quick: bool = True, progress=None, workers: int = 1) -> list[Problem]:
    """Run the verification problems (quick: the contact level and three quick dampers).

    ``workers`` processes run the damper cases of full mode (one job per case and seed).
    """
    problems: list[Problem] = []
    steps = [chung_ooi_1_2, chung_ooi_3, chung_ooi_4, chung_ooi_5, chung_ooi_6, chung_ooi_7, chung_ooi_8,
             restitution_sweep, grazing_impacts, mechanism_orders, mesh_impacts, harmonic_balance]
    for fn in steps:
        interrupt.check()
        got = fn()
        problems.extend(got if isinstance(got, list) else [got])
        if progress:
            progress(problems[-1].name)
    problems.append(damper_closure(quick, progress, workers))
    if not quick:
        problems.append(mesh_vs_primitive(progress, workers))
        if progress:
            progress(problems[-1].name)
    return problems
