"""Verification suite: contacts against exact answers, the ledger on dampers.

``granudamp validate`` runs the problems below, prints one table (problem,
quantity, expected, obtained, error, tolerance, pass/fail), writes
``validation.json`` and ``report.md`` with one figure per problem, and exits
non-zero if any check fails.

Contact level: the eight tests of Chung & Ooi (2011), Granular Matter
13:643-656, with the parameters rebuilt from public implementations
(``shared/validation-anchors.md``; test 8's parameters could not be confirmed
and it is reported as not run); the restitution sweep (textbook damping,
clipped no-tension force, calibrated no-tension damping; Hertz and linear;
sphere-sphere and sphere-wall); a grazing frictional impact sweep checking
that no contact gains energy.  Damper level: the energy balance residual and
the change of the energy per cycle when dt is halved, on the embedded cases.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np

from .contact import HERTZ, LINEAR, pair_parameters
from .containers import Box
from .ledger import L_WORK_IN, S_ELASTIC
from .materials import Material, effective_modulus, effective_shear_modulus, hertz_contact_time, rayleigh_time_step
from .model import DamperModel, Motion, State, advance
from .restitution import no_tension_damping_scale, obtained_restitution


@dataclass
class Check:
    """One verified quantity.  ``tolerance`` is relative unless ``absolute``;
    a check with ``tolerance = None`` is informational (reported, not judged)."""

    problem: str
    quantity: str
    expected: float
    obtained: float
    tolerance: float | None
    absolute: bool = False
    note: str = ""

    @property
    def error(self) -> float:
        d = self.obtained - self.expected
        if self.absolute or self.expected == 0:
            return abs(d)
        return abs(d) / abs(self.expected)

    @property
    def passed(self) -> bool | None:
        if self.tolerance is None:
            return None
        return bool(np.isfinite(self.obtained) and self.error <= self.tolerance)


@dataclass
class Problem:
    """A verification problem: its checks and the curves of its figure."""

    name: str
    title: str
    checks: list = field(default_factory=list)
    curves: list = field(default_factory=list)   # (label, x, y, style)
    xlabel: str = ""
    ylabel: str = ""
    note: str = ""
    seconds: float = 0.0


# ---------------------------------------------------------------- single impacts

def _mat(e_pa, nu, rho):
    return Material(rho, e_pa, nu)


RIGID = _mat(1e30, 0.3, 1e30)   # a rigid wall: contributes nothing to E* or G*


def _impact_model(radii, particle: Material, wall: Material, restitution, friction=0.0,
                  rolling=0.0, model=HERTZ, kn=0.0, no_tension=False, calibrated=False,
                  dt=None, size=1.0) -> DamperModel:
    radii = np.asarray(radii, float)
    mass = particle.density_kg_m3 * 4.0 / 3.0 * math.pi * radii ** 3
    scale = no_tension_damping_scale(model, restitution) if (no_tension and calibrated) else 1.0
    pp = pair_parameters(effective_modulus(particle, particle), effective_shear_modulus(particle, particle),
                         restitution, friction, rolling, kn, damping_scale=scale)
    pw = pair_parameters(effective_modulus(particle, wall), effective_shear_modulus(particle, wall),
                         restitution, friction, rolling, kn, damping_scale=scale)
    box = Box(size_m=(size, size, size))
    pt, pd, cs = box.packed()
    if dt is None:
        dt = 0.02 * rayleigh_time_step(float(radii.min()), particle)
    return DamperModel(radii, mass, 0.4 * mass * radii ** 2, np.zeros(radii.size, np.int64), pt, pd,
                       cs, model, no_tension, pp, pw, np.zeros(3), dt, 0.1 * float(radii.min()),
                       Motion())


def _run_impact(model, x, v, w=None, duration=None, per_step=False):
    """Run one impact to completion; returns (state, samples)."""
    st = State.initial(model, np.asarray(x, float), np.asarray(v, float),
                       None if w is None else np.asarray(w, float))
    steps = int(math.ceil(duration / model.dt_s))
    if per_step:
        s = advance(model, st, steps, 1, moving=False)
    else:
        s = advance(model, st, 20, max(1, steps // 20), moving=False)
    return st, s


def _wall_start(r, size=1.0):
    return [0.0, 0.0, -size / 2 + r + 1e-9 * r]


def _elastic_impact_series(model, st_x, st_v, duration, rstar, estar):
    """Force and overlap histories of an elastic normal impact from the stored energy."""
    _, s = _run_impact(model, st_x, st_v, duration=duration, per_step=True)
    e = s.state_J[:, S_ELASTIC]
    delta = (np.maximum(e, 0.0) * 15.0 / (8.0 * estar * math.sqrt(rstar))) ** 0.4
    force = 4.0 / 3.0 * estar * math.sqrt(rstar) * delta ** 1.5
    return s.time_s, delta, force, np.count_nonzero(e > 0) * model.dt_s


def _hertz_expect(mstar, rstar, estar, v):
    dmax = (15.0 * mstar * v * v / (16.0 * estar * math.sqrt(rstar))) ** 0.4
    fmax = 4.0 / 3.0 * estar * math.sqrt(rstar) * dmax ** 1.5
    return fmax, dmax, hertz_contact_time(mstar, rstar, estar, v)


def chung_ooi_1_2() -> list[Problem]:
    """Tests 1 and 2: elastic normal impacts (sphere-sphere and sphere on a rigid plane)."""
    out = []
    cases = [("chung_ooi_1", "Test 1: elastic normal impact of two equal spheres (10 m/s each)",
              [("glass", _mat(4.8e10, 0.20, 2800), (10.70e3, 274.1e-6, 40.34e-6)),
               ("limestone", _mat(2.0e10, 0.25, 2500), (7.108e3, 368.3e-6, 54.20e-6))], 0.010, 10.0, True),
             ("chung_ooi_2", "Test 2: elastic normal impact of a sphere on a rigid plane (0.2 m/s)",
              [("Al alloy", _mat(7.0e10, 0.30, 2699), (11.37e3, 49.72e-6, 731.7e-6)),
               ("Mg alloy", _mat(4.0e10, 0.35, 1800), (7.233e3, 52.12e-6, 767.1e-6))], 0.10, 0.2, False)]
    for name, title, mats, r, v, pair in cases:
        t0 = time.perf_counter()
        p = Problem(name, title, xlabel="time, µs", ylabel="contact force, kN",
                    note="expected: Hertz theory; anchors from validation-anchors.md")
        for label, mat, anchor in mats:
            m = mat.density_kg_m3 * 4 / 3 * math.pi * r ** 3
            if pair:
                estar = effective_modulus(mat, mat)
                mstar, rstar, vrel = m / 2, r / 2, 2 * v
                fmax, dmax, tc = _hertz_expect(mstar, rstar, estar, vrel)
                model = _impact_model([r, r], mat, RIGID, 1.0, dt=tc / 2000, size=10.0)
                x = [[-r * (1 + 1e-9), 0, 0], [r * (1 + 1e-9), 0, 0]]
                vv = [[v, 0, 0], [-v, 0, 0]]
            else:
                estar = effective_modulus(mat, RIGID)
                mstar, rstar, vrel = m, r, v
                fmax, dmax, tc = _hertz_expect(mstar, rstar, estar, vrel)
                model = _impact_model([r], mat, RIGID, 1.0, dt=tc / 2000, size=10.0)
                x = [_wall_start(r, 10.0)]
                vv = [[0, 0, -v]]
            t, d, f, dur = _elastic_impact_series(model, x, vv, 1.3 * tc, rstar, estar)
            for q, exp, got, anc in (("F max (N)", fmax, f.max(), anchor[0]),
                                     ("delta max (m)", dmax, d.max(), anchor[1]),
                                     ("contact time (s)", tc, dur, anchor[2])):
                p.checks.append(Check(name, f"{label}: {q}", exp, got, 0.01,
                                      note=f"anchor {anc:.4g}"))
                p.checks.append(Check(name, f"{label}: {q} vs anchor value", anc, exp, 0.002,
                                      note="Hertz formula against the published anchor"))
            sel = f > 0
            p.curves.append((label, t[sel] * 1e6, f[sel] / 1e3, "-"))
        p.seconds = time.perf_counter() - t0
        out.append(p)
    return out


def chung_ooi_3(sample=(0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)) -> Problem:
    """Test 3: normal restitution of a sphere on a rigid plane, e from 0 to 1."""
    t0 = time.perf_counter()
    p = Problem("chung_ooi_3", "Test 3: normal restitution, sphere on rigid plane (3.9 m/s)",
                xlabel="input coefficient of restitution", ylabel="obtained coefficient of restitution")
    r, v = 0.0025, 3.9
    for label, mat in (("Al oxide", _mat(3.8e11, 0.23, 4000)), ("cast iron", _mat(1.0e11, 0.25, 7000))):
        got = []
        for e in sample:
            model = _impact_model([r], mat, RIGID, e, dt=0.02 * rayleigh_time_step(r, mat), size=0.1)
            st, _ = _run_impact(model, [_wall_start(r, 0.1)], [[0, 0, -v]], duration=60 * model.dt_s * 50)
            got.append(st.v_m_s[0, 2] / v)
            p.checks.append(Check(p.name, f"{label}: e for input {e:g}", e, got[-1], 0.01))
        p.curves.append((label, np.array(sample), np.array(got), "o-"))
    p.curves.append(("target", np.array([0, 1.0]), np.array([0, 1.0]), "k--"))
    p.seconds = time.perf_counter() - t0
    return p


def _oblique_wall(mat, wall, r, vn, vt, mu, e, w0=0.0, dt_frac=0.02, no_tension=True):
    """An oblique impact on a wall, by default with the calibrated no-tension law: the rigid-body
    theory assumes a compressive normal impulse m (1 + e) Vn, which the textbook damping exceeds
    by its tensile tail (the friction cap only sees the compressive part)."""
    model = _impact_model([r], mat, wall, e, friction=mu, dt=dt_frac * rayleigh_time_step(r, mat),
                          size=1000 * r, no_tension=no_tension, calibrated=True)
    m = model.mass_kg[0]
    estar = effective_modulus(mat, wall)
    tc = hertz_contact_time(m, r, estar, max(vn, 1e-9))
    st, s = _run_impact(model, [_wall_start(r, 1000 * r)], [[vt, 0, -vn]], [[0, w0, 0]], duration=2.5 * tc)
    return st, s, model


def chung_ooi_4(angles=(5, 10, 20, 30, 40, 50, 60, 70, 80, 85)) -> Problem:
    """Test 4: oblique impacts on a plane at a fixed speed, incidence 5-85 degrees."""
    t0 = time.perf_counter()
    p = Problem("chung_ooi_4", "Test 4: oblique impact of an Al oxide sphere on an Al alloy plate",
                xlabel="incidence angle from the normal, deg", ylabel="tangential restitution",
                note="Sliding theory (tan theta > 0.638, theta > 32.5 deg) is exact for rigid bodies; "
                     "below, the answer depends on tangential compliance (Maw-type dip) and is reported "
                     "without a tolerance: the Maw-Barber-Fawcett curve could not be confirmed here.")
    mat, wall = _mat(3.8e11, 0.23, 4000), _mat(7.0e10, 0.33, 2700)
    r, v, mu, e = 0.0025, 3.9, 0.092, 0.98
    et, theory = [], []
    for a in angles:
        th = math.radians(a)
        vn, vt = v * math.cos(th), v * math.sin(th)
        st, _, model = _oblique_wall(mat, wall, r, vn, vt, mu, e)
        got_et = st.v_m_s[0, 0] / vt
        got_w = st.w_rad_s[0, 1]
        sliding = math.tan(th) > 3.5 * mu * (1 + e)
        exp_et = 1 - mu * (1 + e) / math.tan(th) if sliding else float("nan")
        exp_w = 2.5 * mu * (1 + e) * vn / r
        et.append(got_et)
        theory.append(exp_et)
        if sliding:
            p.checks.append(Check(p.name, f"{a} deg: tangential restitution", exp_et, got_et, 0.01))
            p.checks.append(Check(p.name, f"{a} deg: spin after (rad/s)", exp_w, got_w, 0.01))
        else:
            p.checks.append(Check(p.name, f"{a} deg: tangential restitution (no-slip regime)",
                                  float("nan"), got_et, None, note="compliance-dependent, reported only"))
    p.curves.append(("granudamp", np.array(angles), np.array(et), "o-"))
    p.curves.append(("rigid sliding theory", np.array(angles), np.array(theory), "k--"))
    p.seconds = time.perf_counter() - t0
    return p


def chung_ooi_5(psis=(8.0, 10.0, 14.0)) -> Problem:
    """Test 5: oblique impact with fixed normal and varying tangential velocity."""
    t0 = time.perf_counter()
    p = Problem("chung_ooi_5", "Test 5: oblique impact, Vn = 5 m/s, varying Vt (R 10 µm, mu 0.3, e 1)",
                xlabel="psi1 = Vt / (mu Vn)", ylabel="psi2 = contact-point Vt' / (mu Vn)")
    r, vn, mu = 1e-5, 5.0, 0.3
    p.note = ("Rigid-body sliding theory takes the torque arm as R; granudamp applies the friction at the "
              "contact point, R - delta from the centre, so the spin comes out lower by up to "
              "delta_max / R (3 % for polyethylene at 5 m/s); the tolerances add that.")
    for label, mat in (("steel", _mat(2.08e11, 0.3, 7850)), ("polyethylene", _mat(1.0e9, 0.4, 1400))):
        got2 = []
        m = mat.density_kg_m3 * 4 / 3 * math.pi * r ** 3
        arm = _hertz_expect(m, r, effective_modulus(mat, mat), vn)[1] / r
        for psi in psis:
            st, _, _m = _oblique_wall(mat, mat, r, vn, psi * mu * vn, mu, 1.0)
            w = st.w_rad_s[0, 1]
            vt_c = st.v_m_s[0, 0] - r * w   # contact point at -r z: v + w x (-r z) = vx - r wy
            got2.append(vt_c / (mu * vn))
            p.checks.append(Check(p.name, f"{label} psi1={psi:g}: Vt'/Vt", 1 - 2 / psi,
                                  st.v_m_s[0, 0] / (psi * mu * vn), 0.005))
            p.checks.append(Check(p.name, f"{label} psi1={psi:g}: R w'/(mu Vn)", 5.0, r * w / (mu * vn),
                                  0.01 + arm, note=f"delta_max/R = {arm:.3g}"))
            p.checks.append(Check(p.name, f"{label} psi1={psi:g}: psi2", psi - 7.0, got2[-1],
                                  0.05 + 5 * arm, absolute=True))
        p.curves.append((label, np.array(psis), np.array(got2), "o-"))
    p.curves.append(("sliding theory psi1 - 7", np.array(psis), np.array(psis) - 7.0, "k--"))
    p.seconds = time.perf_counter() - t0
    return p


AL_ALLOY = _mat(7.0e10, 0.33, 2700)


def chung_ooi_6(spins=(0.5, 2.0, 6.0, 10.0, 15.0, 21.0)) -> Problem:
    """Test 6: sphere on a plane, fixed Vn, initial spin 0.175-21 rad/s."""
    t0 = time.perf_counter()
    p = Problem("chung_ooi_6", "Test 6: spinning sphere on a plane, Vn 0.2 m/s (R 0.1 m, mu 0.4, e 0.5)",
                xlabel="initial spin, rad/s", ylabel="spin after, rad/s",
                note="Sliding for w0 > 4.2 rad/s: V' = 0.12 m/s, w' = w0 - 3.0 rad/s (rigid theory), "
                     "checked with the calibrated no-tension law; the textbook damping's tensile tail "
                     "adds about 3 % to the friction impulse (reported as info).  Below 4.2 rad/s the "
                     "rigid limit is rolling with w' = (2/7) w0; tangential compliance makes the sphere "
                     "stick and recoil, so granudamp's value is reported, not judged.")
    r, vn, mu, e = 0.1, 0.2, 0.4, 0.5
    for label, mat in (("Al alloy", AL_ALLOY), ("nylon", _mat(2.5e9, 0.4, 1000))):
        got = []
        for w0 in spins:
            st, _, _m = _oblique_wall(mat, mat, r, vn, 0.0, mu, e, w0=-w0)
            wv = -st.w_rad_s[0, 1]
            vt = -st.v_m_s[0, 0]
            got.append(wv)
            if w0 > 4.2:
                p.checks.append(Check(p.name, f"{label} w0={w0:g}: V' (m/s)", 0.12, vt, 0.01))
                p.checks.append(Check(p.name, f"{label} w0={w0:g}: w' (rad/s)", w0 - 3.0, wv, 0.01))
                st2, _, _m = _oblique_wall(mat, mat, r, vn, 0.0, mu, e, w0=-w0, no_tension=False)
                p.checks.append(Check(p.name, f"{label} w0={w0:g}: V' (m/s), textbook damping", 0.12,
                                      -st2.v_m_s[0, 0], None, note="tensile tail: larger friction impulse"))
            else:
                p.checks.append(Check(p.name, f"{label} w0={w0:g}: w' (rad/s), no-slip regime", 2 / 7 * w0,
                                      wv, None, note="rigid-limit value as reference"))
        p.curves.append((label, np.array(spins), np.array(got), "o-"))
    s = np.linspace(0, 21, 100)
    p.curves.append(("rigid theory", s, np.where(s > 4.2, s - 3.0, 2 / 7 * s), "k--"))
    p.seconds = time.perf_counter() - t0
    return p


def chung_ooi_7(spins=(1.0, 10.0)) -> Problem:
    """Test 7: two equal spheres at +-0.2 m/s with opposite spins: no slip."""
    t0 = time.perf_counter()
    p = Problem("chung_ooi_7", "Test 7: two spheres +-0.2 m/s, opposite spins (contact points move together)",
                xlabel="initial spin, rad/s", ylabel="spin after, rad/s")
    r, v, mu, e = 0.1, 0.2, 0.4, 0.5
    for label, mat in (("Al alloy", AL_ALLOY), ("copper", _mat(1.2e11, 0.35, 8900))):
        got = []
        for w0 in spins:
            model = _impact_model([r, r], mat, mat, e, friction=mu, dt=0.02 * rayleigh_time_step(r, mat),
                                  size=100.0)
            tc = hertz_contact_time(model.mass_kg[0] / 2, r / 2, effective_modulus(mat, mat), 2 * v)
            st, _ = _run_impact(model, [[-r * (1 + 1e-9), 0, 0], [r * (1 + 1e-9), 0, 0]],
                                [[v, 0, 0], [-v, 0, 0]], [[0, 0, w0], [0, 0, -w0]], duration=2.5 * tc)
            got.append(st.w_rad_s[0, 2])
            p.checks.append(Check(p.name, f"{label} w0={w0:g}: w' (rad/s)", w0, st.w_rad_s[0, 2], 1e-3))
            p.checks.append(Check(p.name, f"{label} w0={w0:g}: tangential velocity after (m/s)", 0.0,
                                  float(np.abs(st.v_m_s[:, 1]).max()), 1e-6, absolute=True))
        p.curves.append((label, np.array(spins), np.array(got), "o"))
    p.curves.append(("theory: unchanged", np.array([0, max(spins)]), np.array([0, max(spins)]), "k--"))
    p.seconds = time.perf_counter() - t0
    return p


def chung_ooi_8() -> Problem:
    """Test 8 is not run: its parameters could not be confirmed."""
    return Problem("chung_ooi_8", "Test 8: spheres of different size and material (not run)",
                   note="Only R1 = 0.1 m (Al alloy / nylon) could be confirmed from public implementations "
                        "(validation-anchors.md marks the rest [U]); no check is made rather than a guessed one.")


def restitution_sweep(targets=(0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95)) -> Problem:
    """Obtained e over a sweep of targets: textbook, clipped and calibrated no-tension."""
    t0 = time.perf_counter()
    p = Problem("restitution_sweep", "Restitution: textbook damping, clipped (no tension), calibrated",
                xlabel="target coefficient of restitution", ylabel="obtained coefficient of restitution",
                note="Steel spheres R 10 mm at 1 m/s, dt = 2 % of the Rayleigh step.  The clipped force "
                     "misses the target badly at low e; the calibrated no-tension damping (the default "
                     "for no-tension runs) restores it.  The exact clipped value comes from an ODE "
                     "solution (granudamp.restitution).")
    steel = _mat(2.0e11, 0.3, 7850)
    r, v, kn = 0.01, 1.0, 2.0e6
    for model_id, mname in ((HERTZ, "Hertz"), (LINEAR, "linear")):
        for geom in ("wall", "pair"):
            for mode in ("textbook", "clipped", "calibrated"):
                got = []
                for e in targets:
                    kw = dict(model=model_id, kn=kn, no_tension=mode != "textbook", calibrated=mode == "calibrated")
                    dt = 0.02 * rayleigh_time_step(r, steel)
                    if model_id == LINEAR:
                        dt = min(dt, 0.01 * math.pi * math.sqrt(0.5 * 7850 * 4 / 3 * math.pi * r ** 3 / kn))
                    if geom == "wall":
                        model = _impact_model([r], steel, steel, e, dt=dt, size=0.2, **kw)
                        st, _ = _run_impact(model, [_wall_start(r, 0.2)], [[0, 0, -v]], duration=8e3 * dt)
                        obt = st.v_m_s[0, 2] / v
                    else:
                        model = _impact_model([r, r], steel, steel, e, dt=dt, size=1.0, **kw)
                        st, _ = _run_impact(model, [[-r * 1.000001, 0, 0], [r * 1.000001, 0, 0]],
                                            [[v, 0, 0], [-v, 0, 0]], duration=8e3 * dt)
                        obt = (st.v_m_s[1, 0] - st.v_m_s[0, 0]) / (2 * v)
                    got.append(obt)
                    label = f"{mname}, sphere-{geom}, {mode}"
                    if mode == "clipped":
                        p.checks.append(Check(p.name, f"{label}: e for target {e:g}",
                                              obtained_restitution(model_id, e, True), obt, 0.01,
                                              note="expected: exact clipped-force solution"))
                    else:
                        p.checks.append(Check(p.name, f"{label}: e for target {e:g}", e, obt, 0.01))
                if geom == "wall":
                    p.curves.append((f"{mname}, {mode}", np.array(targets), np.array(got),
                                     {"textbook": "o-", "clipped": "s--", "calibrated": "^:"}[mode]))
    p.seconds = time.perf_counter() - t0
    return p


def grazing_impacts(angles=(1, 2, 5, 10, 20, 30, 45, 60, 75, 85, 89), spins=(0.0, 40.0, -40.0)) -> Problem:
    """Grazing frictional impacts: no contact may gain energy, and the ledger books the loss."""
    t0 = time.perf_counter()
    p = Problem("grazing_impacts", "Grazing frictional impacts: energy change of each contact",
                xlabel="incidence angle from the normal, deg", ylabel="(K after - K before) / K before",
                note="Steel sphere R 10 mm at 1 m/s with spin on a steel wall and on a resting sphere, "
                     "e 0.5, mu 0.3, mu_r 0.05, textbook and no-tension damping.  The largest energy "
                     "gain over the sweep must be <= 0 and the ledger must equal the loss.")
    steel = _mat(2.0e11, 0.3, 7850)
    r, v = 0.01, 1.0
    worst_gain, worst_book, worst_neg = -np.inf, 0.0, 0.0
    for no_tension in (False, True):
        for geom in ("wall", "pair"):
            rel = []
            for a in angles:
                th = math.radians(a)
                for w0 in spins:
                    dt = 0.05 * rayleigh_time_step(r, steel)
                    if geom == "wall":
                        model = _impact_model([r], steel, steel, 0.5, friction=0.3, rolling=0.05,
                                              no_tension=no_tension, calibrated=True, dt=dt, size=2.0)
                        x = [_wall_start(r, 2.0)]
                        vv = [[v * math.sin(th), 0, -v * math.cos(th)]]
                        ww = [[0, w0, 0]]
                    else:
                        model = _impact_model([r, r], steel, steel, 0.5, friction=0.3, rolling=0.05,
                                              no_tension=no_tension, calibrated=True, dt=dt, size=2.0)
                        x = [[0, 0, 0], [0, 0, 2 * r * 1.000001]]
                        vv = [[0, 0, 0], [v * math.sin(th), 0, -v * math.cos(th)]]
                        ww = [[0, 0, 0], [0, w0, 0]]
                    st0 = State.initial(model, np.asarray(x, float), np.asarray(vv, float),
                                        np.asarray(ww, float))
                    k0 = 0.5 * np.sum(model.mass_kg[:, None] * st0.v_m_s ** 2) + \
                        0.5 * np.sum(model.inertia_kg_m2[:, None] * st0.w_rad_s ** 2)
                    st, s = _run_impact(model, x, vv, ww, duration=4000 * dt)
                    k1 = float(s.state_J[-1].sum())
                    booked = st.ledger_J[:L_WORK_IN]
                    worst_gain = max(worst_gain, (k1 - k0) / k0)
                    worst_book = max(worst_book, abs((k0 - k1) - booked.sum()) / k0)
                    worst_neg = min(worst_neg, booked.min() / k0)
                    if w0 == 0.0:
                        rel.append((k1 - k0) / k0)
            p.curves.append((f"sphere-{geom}, {'no tension' if no_tension else 'textbook'}",
                             np.array(angles), np.array(rel), "o-"))
    p.checks.append(Check(p.name, "largest energy gain of a contact / K0", 0.0, max(worst_gain, 0.0), 1e-9,
                          absolute=True, note=f"largest (K1-K0)/K0 over the sweep: {worst_gain:.3g}"))
    p.checks.append(Check(p.name, "|ledger - kinetic energy lost| / K0", 0.0, worst_book, 1e-4, absolute=True))
    p.checks.append(Check(p.name, "most negative mechanism entry / K0", 0.0, -min(worst_neg, 0.0), 1e-6,
                          absolute=True))
    p.seconds = time.perf_counter() - t0
    return p


# ---------------------------------------------------------------- dampers

QUICK_DAMPERS = {
    # name: (embedded case, overrides) chosen so that each runs in seconds
    "FT (A 0.1 m, 1 Hz)": ("floor_tile", ["simulation.warmup_cycles=1", "simulation.counted_cycles=2"]),
    "RC (20 Hz)": ("ring_cable", ["motion.frequency_hz=20", "simulation.warmup_cycles=2",
                                   "simulation.counted_cycles=4", "filling.settle_min_s=0.1",
                                   "filling.settle_max_s=0.2"]),
    "PP (one cavity, 305 spheres)": ("pipe_clamp", ["filling.fill_rate=", "filling.full_count=",
                                                     "filling.count=305", "filling.cavities=[2]",
                                                     "filling.settle_min_s=0.03", "filling.settle_max_s=0.03",
                                                     "simulation.counted_cycles=4"]),
}
FULL_DAMPERS = {name: (name, []) for name in
                ("floor_tile", "ring_cable", "pipe_clamp", "aircraft_pipe_clamp", "shaft")}


def damper_closure(quick: bool = True, progress=None) -> Problem:
    """Energy balance residual and dt convergence of the energy per cycle on damper cases."""
    from .case import load_case
    from .engine import simulate

    t0 = time.perf_counter()
    p = Problem("damper_closure", "Dampers: energy balance and time-step convergence",
                xlabel="case", ylabel="energy per cycle, J",
                note="Each case runs at its dt and at dt/2 (same seed).  The residual is |work in - "
                     "delta mechanical - dissipated| / dissipated over the counted cycles.  Granular "
                     "flows are chaotic: halving dt changes the trajectories, so the energy per cycle "
                     "differs by the cycle-to-cycle spread as well as by the discretisation error.  "
                     "Measured on FT (A 0.1 m, 1 Hz, 1 + 2 cycles): 1.338, 1.314, 1.302 J at 0.2, 0.1, "
                     "0.05 of the Rayleigh step, i.e. first-order convergence to about 1.29 J (the "
                     "default step is 3.7 % high); FT at A 0.04 m, 2 Hz changes by 2.1 % from 0.2 to "
                     "0.1 (sliding friction grows 6 %, normal damping falls 1.5 %); FT at A 0.02 m, 5 Hz "
                     "(Gamma = 2) is irregular from cycle to cycle (0.3 to 2.6 J) and is no convergence "
                     "test at all; frictionless FT at A 0.04 m, 2 Hz gives 1.51 and 1.88 J (cycles 1.69, "
                     "1.33 and 1.70, 2.06 J) at dt and dt/2, so over a few cycles the dt/2 difference "
                     "measures the chaos as much as the time step.  The full suite (every embedded case, "
                     "its own protocol) passes the residual on all five and the 2 % on RC (1.9 %) and PP "
                     "(0.5 %); it fails on FT (2.5 %, one counted cycle), AP (4.6 %, seed 002's dt of 0.4 "
                     "T_R) and SH (4.1 %).")
    cases = QUICK_DAMPERS if quick else FULL_DAMPERS
    labels, e1, e2 = [], [], []
    for label, (name, overrides) in cases.items():
        res = []
        base = load_case(name, overrides)
        for case in (base, load_case(name, overrides + [f"simulation.dt_fraction={base.simulation.dt_fraction / 2}"])):
            res.append(simulate(case).summary)
            if progress:
                progress(f"{label} dt fraction {case.simulation.dt_fraction:g}")
        a, b = res
        p.checks.append(Check(p.name, f"{label}: balance residual", 0.0, a["energy_balance_residual"], 0.005,
                              absolute=True))
        p.checks.append(Check(p.name, f"{label}: balance residual at dt/2", 0.0, b["energy_balance_residual"],
                              0.005, absolute=True))
        spread = a["energy_per_cycle_std_J"] / a["energy_per_cycle_J"] if a["energy_per_cycle_J"] else 0.0
        p.checks.append(Check(p.name, f"{label}: energy per cycle, dt/2 vs dt (J)", a["energy_per_cycle_J"],
                              b["energy_per_cycle_J"], 0.02,
                              note=f"cycle-to-cycle std {100 * spread:.1f} % of the mean"))
        labels.append(label)
        e1.append(a["energy_per_cycle_J"])
        e2.append(b["energy_per_cycle_J"])
    x = np.arange(len(labels))
    p.curves.append(("dt", x, np.array(e1), "o"))
    p.curves.append(("dt / 2", x, np.array(e2), "s"))
    p.xlabel = "; ".join(f"{i}: {lab}" for i, lab in enumerate(labels))
    p.seconds = time.perf_counter() - t0
    return p


def suite(quick: bool = True, progress=None) -> list[Problem]:
    """Run the verification problems (quick: the contact level and three quick dampers)."""
    problems: list[Problem] = []
    steps = [chung_ooi_1_2, chung_ooi_3, chung_ooi_4, chung_ooi_5, chung_ooi_6, chung_ooi_7, chung_ooi_8,
             restitution_sweep, grazing_impacts]
    for fn in steps:
        got = fn()
        problems.extend(got if isinstance(got, list) else [got])
        if progress:
            progress(problems[-1].name)
    problems.append(damper_closure(quick, progress))
    return problems


def as_json(problems: list[Problem]) -> dict:
    """Plain data for ``validation.json``."""
    checks = [dict(asdict(c), error=c.error, passed=c.passed) for p in problems for c in p.checks]
    for c in checks:
        for k in ("expected", "obtained", "error"):
            if not np.isfinite(c[k]):
                c[k] = None
    judged = [c for c in checks if c["passed"] is not None]
    return {"passed": all(c["passed"] for c in judged), "n_checks": len(judged),
            "n_failed": sum(not c["passed"] for c in judged),
            "problems": [{"name": p.name, "title": p.title, "note": p.note, "seconds": p.seconds}
                         for p in problems],
            "checks": checks}


# ---------------------------------------------------------------- report

def _fmt(x) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    return f"{x:.5g}"


def table_rows(problems: list[Problem]) -> list[tuple]:
    """(problem, quantity, expected, obtained, error, tolerance, verdict) strings."""
    rows = []
    for p in problems:
        if not p.checks:
            rows.append((p.name, "(not run)", "-", "-", "-", "-", "skipped"))
        for c in p.checks:
            verdict = {None: "info", True: "pass", False: "FAIL"}[c.passed]
            tol = "-" if c.tolerance is None else (f"{c.tolerance:g}" if c.absolute else f"{100 * c.tolerance:g} %")
            err = "-" if not np.isfinite(c.error) else (f"{c.error:.3g}" if c.absolute or c.expected == 0
                                                        else f"{100 * c.error:.3g} %")
            rows.append((c.problem, c.quantity, _fmt(c.expected), _fmt(c.obtained), err, tol, verdict))
    return rows


def _figure(p: Problem, path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 4.6))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(111)
    for label, x, y, style in p.curves:
        ax.plot(x, y, style, label=label, ms=4)
    ax.set_xlabel(p.xlabel)
    ax.set_ylabel(p.ylabel)
    ax.set_title(p.title, fontsize=10)
    ax.grid(alpha=0.3)
    if p.curves:
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=130)


def write_report(problems: list[Problem], out_dir, extra_md: str = "") -> None:
    """``validation.json``, ``report.md`` and ``<problem>.png`` into ``out_dir`` (atomically)."""
    import json

    from .output import _Staging

    stage = _Staging(out_dir)
    try:
        data = as_json(problems)
        (stage.path / "validation.json").write_text(json.dumps(data, indent=2) + "\n")
        lines = ["# granudamp validation report", "",
                 f"{data['n_checks']} judged checks, {data['n_failed']} failed.", ""]
        for p in problems:
            lines += [f"## {p.title}", "", p.note, ""] if p.note else [f"## {p.title}", ""]
            if p.curves:
                _figure(p, stage.path / f"{p.name}.png")
                lines += [f"![{p.name}]({p.name}.png)", ""]
            if p.checks:
                lines += ["| quantity | expected | obtained | error | tolerance | result |",
                          "|---|---|---|---|---|---|"]
                for row in table_rows([Problem(p.name, p.title, p.checks)]):
                    lines.append("| " + " | ".join(row[1:]) + " |")
                lines.append("")
            lines += [f"({p.seconds:.1f} s)", ""]
        if extra_md:
            lines += [extra_md, ""]
        (stage.path / "report.md").write_text("\n".join(lines))
    except BaseException:
        stage.abort()
        raise
    stage.commit()
