"""The ``spm``, ``spm-map`` and ``compare-spm`` subcommands.

Wired into :mod:`granudamp.cli` by :func:`add_parsers` (on the subparsers
object) and :func:`run` (dispatch; returns the exit code). Bad input prints
one line ``granudamp: error: <key>: <problem>`` and returns 2.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

COMMANDS = ("spm", "spm-map", "compare-spm")
G = 9.81
MAP_PARAMS = ("amplitude", "frequency", "width", "group_width", "mass", "restitution", "friction", "diameter")


class InputError(ValueError):
    """Bad user input: ``key: problem``."""


def _add_design_args(p, required=True):
    p.add_argument("--frequency", type=float, required=required, help="excitation frequency f, Hz")
    p.add_argument("--amplitude", type=float, required=required, help="container amplitude A, m")
    p.add_argument("--diameter", type=float, required=required, help="particle diameter d, m")
    p.add_argument("--width", type=float, required=required, help="container width b along the motion, m")
    p.add_argument("--group-width", type=float, default=None, help="particle group width b2, m (default d)")
    mg = p.add_mutually_exclusive_group()
    mg.add_argument("--mass", type=float, default=None, help="particle (group) mass m2, kg")
    mg.add_argument("--density", type=float, default=None,
                    help="particle density, kg/m3 (m2 = density x sphere volume x b2/d)")
    p.add_argument("--restitution", type=float, required=required, help="restitution e, (0, 1]")
    p.add_argument("--friction", type=float, required=required,
                   help="friction coefficient mu (Ff = mu m2 g), >= 0")
    p.add_argument("--kappa", type=float, default=1.0,
                   help="exact model: inertia factor of the relative motion (1 sliding, 5/7 rolling sphere)")
    p.add_argument("--extra-force", type=float, default=0.0,
                   help="added to Ff, N (e.g. a gravity component, thesis section 4.3.2)")


def add_parsers(subparsers) -> None:
    """Add the ``spm``, ``spm-map`` and ``compare-spm`` subcommands."""
    p = subparsers.add_parser("spm", help="single-particle damper model: regime, energies, plots")
    _add_design_args(p)
    p.add_argument("--model", choices=("published", "exact", "coulomb", "viscous"), default="published")
    p.add_argument("--damping", type=float, default=None,
                   help="viscous model: c, N s/m (default: c_eq of the exact model)")
    p.add_argument("--out", type=Path, default=None, help="write spm.json and PNG plots here")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")

    q = subparsers.add_parser("spm-map", help="heatmap of energy or efficiency over two parameters")
    _add_design_args(q)
    q.add_argument("--x", dest="x_param", choices=MAP_PARAMS, default="amplitude")
    q.add_argument("--x-range", type=float, nargs=2, metavar=("LO", "HI"), required=True)
    q.add_argument("--nx", type=int, default=100)
    q.add_argument("--y", dest="y_param", choices=MAP_PARAMS, default="frequency")
    q.add_argument("--y-range", type=float, nargs=2, metavar=("LO", "HI"), required=True)
    q.add_argument("--ny", type=int, default=100)
    q.add_argument("--log", action="store_true", help="logarithmic parameter axes")
    q.add_argument("--quantity", choices=("energy", "efficiency"), default="energy")
    q.add_argument("--model", choices=("exact", "published", "coulomb"), default="exact")
    q.add_argument("--out", type=Path, default=None, help="write spm_map.png and spm_map.npz here")
    q.add_argument("--json", action="store_true", help="print one JSON summary on stdout")

    c = subparsers.add_parser("compare-spm", help="DEM case vs its single-particle equivalents")
    c.add_argument("case", help="embedded case name/code or TOML file (floor tile or ring)")
    c.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    c.add_argument("--gravity", action="store_true", help="add the gravity component to Ff (ring, 4.3.2)")
    c.add_argument("--dem", type=Path, default=None, help="reuse a DEM run saved as .npz by this command")
    c.add_argument("--out", type=Path, default=None, help="output folder (default runs/compare_<case>)")
    c.add_argument("--json", action="store_true", help="print the comparison table as JSON")


def _fail(msg: str) -> int:
    print(f"granudamp: error: {msg}", file=sys.stderr)
    return 2


def _design(a) -> dict:
    """Validated design parameters (SI) from the parsed arguments."""
    def pos(key, v):
        if v is None or not (v > 0) or not math.isfinite(v):
            raise InputError(f"{key}: must be > 0 (got {v})")
        return float(v)

    f = pos("frequency", a.frequency)
    A = pos("amplitude", a.amplitude)
    d = pos("diameter", a.diameter)
    b = pos("width", a.width)
    b2 = d if a.group_width is None else pos("group-width", a.group_width)
    if b2 >= b:
        raise InputError(f"group-width: the particle group ({b2:g} m) must be narrower than the container "
                         f"({b:g} m)")
    if not (0.0 < a.restitution <= 1.0):
        raise InputError(f"restitution: must be in (0, 1] (got {a.restitution})")
    if not (a.friction >= 0.0) or not math.isfinite(a.friction):
        raise InputError(f"friction: must be >= 0 (got {a.friction})")
    if not (0.0 < a.kappa <= 1.0):
        raise InputError(f"kappa: must be in (0, 1] (got {a.kappa})")
    if not (a.extra_force >= 0.0):
        raise InputError(f"extra-force: must be >= 0 (got {a.extra_force})")
    if a.mass is not None:
        m = pos("mass", a.mass)
    elif a.density is not None:
        m = pos("density", a.density) * math.pi / 6.0 * d ** 3 * (b2 / d)
    else:
        m = 7850.0 * math.pi / 6.0 * d ** 3 * (b2 / d)
    return dict(frequency_hz=f, amplitude_m=A, diameter_m=d, container_width_m=b, group_width_m=b2,
                mass_kg=m, restitution=float(a.restitution), friction=float(a.friction), kappa=float(a.kappa),
                friction_force_n=float(a.friction) * m * G + float(a.extra_force))


def solve(model: str, p: dict, damping=None):
    """Run one model on a validated design dict; returns a result with ``to_dict``."""
    if model == "published":
        from .spm_published import solve_published
        return solve_published(p["amplitude_m"], p["frequency_hz"], p["container_width_m"], p["group_width_m"],
                               p["mass_kg"], p["friction_force_n"], p["restitution"])
    if model == "exact":
        from .spm_exact import solve_exact
        return solve_exact(p["amplitude_m"], p["frequency_hz"], p["container_width_m"] - p["group_width_m"],
                           p["mass_kg"], p["friction_force_n"], p["restitution"], kappa=p["kappa"])
    from . import coulomb_viscous as cv
    if model == "coulomb":
        return cv.coulomb(p["amplitude_m"], p["frequency_hz"], p["mass_kg"],
                          p["friction_force_n"] / (p["mass_kg"] * G))
    if damping is None:
        damping = cv.viscous_c_eq(solve("exact", p).energy_per_cycle_J, p["amplitude_m"], p["frequency_hz"])
    elif not damping >= 0:
        raise InputError(f"damping: must be >= 0 (got {damping})")
    return cv.viscous(p["amplitude_m"], p["frequency_hz"], p["mass_kg"], float(damping))


def _json_out(model, p, res) -> dict:
    from .coulomb_viscous import coulomb_mu_eq, efficiency, viscous_c_eq
    d = res.to_dict()
    E = d["energy_per_cycle_J"]
    d.setdefault("mu_eq", float(coulomb_mu_eq(E, p["amplitude_m"], p["mass_kg"])))
    d.setdefault("c_eq", float(viscous_c_eq(E, p["amplitude_m"], p["frequency_hz"])))
    d.setdefault("efficiency", float(efficiency(E, p["amplitude_m"], p["frequency_hz"], p["mass_kg"])))
    d.pop("events", None)
    out = {"model": model, **d, "inputs": p}
    return out


def _cmd_spm(a) -> int:
    p = _design(a)
    res = solve(a.model, p, a.damping)
    out = _json_out(a.model, p, res)
    if a.out is not None:
        from .compare import plot_spm
        a.out.mkdir(parents=True, exist_ok=True)
        (a.out / "spm.json").write_text(json.dumps(out, indent=2, default=float) + "\n")
        plot_spm(res, a.model, a.out)
    if a.json:
        print(json.dumps(out, default=float))
    else:
        print(f"model {a.model}: regime {out['regime']}")
        print(f"  energy per cycle {out['energy_per_cycle_J']:.6g} J (friction {out['friction_energy_J']:.6g} J, "
              f"impact {out['impact_energy_J']:.6g} J)")
        print(f"  efficiency {out['efficiency']:.4g}, mu_eq {out['mu_eq']:.4g}, c_eq {out['c_eq']:.4g} N s/m")
        for n in out.get("notes", []) or []:
            print(f"  note: {n}")
        if a.out is not None:
            print(f"  outputs written to {a.out}/")
    return 0


def _grid_values(name, lo, hi, n, log):
    import numpy as np
    if n < 1 or n > 2000:
        raise InputError(f"n{name}: must be in 1..2000")
    if log:
        if not (lo > 0 and hi > 0):
            raise InputError(f"{name}-range: must be > 0 for --log")
        return np.geomspace(lo, hi, n)
    return np.linspace(lo, hi, n)


def spm_map(p: dict, x_param: str, xs, y_param: str, ys, model: str = "exact", quantity: str = "energy"):
    """Energy per cycle (or efficiency) on the grid ``ys x xs`` (shape (ny, nx))."""
    import numpy as np
    X, Y = np.meshgrid(np.asarray(xs, float), np.asarray(ys, float))
    par = {k: np.full(X.shape, float(v)) for k, v in p.items() if isinstance(v, (int, float))}
    keymap = {"amplitude": "amplitude_m", "frequency": "frequency_hz", "width": "container_width_m",
              "group_width": "group_width_m", "mass": "mass_kg", "restitution": "restitution",
              "friction": "friction", "diameter": "diameter_m"}
    for name, V in ((x_param, X), (y_param, Y)):
        par[keymap[name]] = V
    if "diameter" in (x_param, y_param) and "group_width" not in (x_param, y_param):
        par["group_width_m"] = par["diameter_m"]
    if "mass" not in (x_param, y_param) and ({"diameter", "group_width"} & {x_param, y_param}):
        par["mass_kg"] = p["mass_kg"] * par["group_width_m"] / p["group_width_m"] * (
            par["diameter_m"] / p["diameter_m"]) ** 2
    if np.any(par["group_width_m"] >= par["container_width_m"]):
        raise InputError("group-width: the particle group must be narrower than the container over the map")
    if np.any(par["amplitude_m"] <= 0) or np.any(par["frequency_hz"] <= 0):
        raise InputError("amplitude: amplitude and frequency must be > 0 over the map")
    if np.any(par["restitution"] <= 0) or np.any(par["restitution"] > 1):
        raise InputError("restitution: must be in (0, 1] over the map")
    if np.any(par["friction"] < 0):
        raise InputError("friction: must be >= 0 over the map")
    Ff = par["friction"] * par["mass_kg"] * G + p.get("extra_force_n", 0.0)
    if model == "exact":
        from .spm_exact import solve_exact_map
        E = solve_exact_map(par["amplitude_m"], par["frequency_hz"],
                            par["container_width_m"] - par["group_width_m"], par["mass_kg"], Ff,
                            par["restitution"], kappa=p["kappa"])
    elif model == "published":
        from .spm_published import published_map
        E = published_map(par["amplitude_m"], par["frequency_hz"], par["container_width_m"], par["group_width_m"],
                          par["mass_kg"], Ff, par["restitution"])
    else:
        from .coulomb_viscous import coulomb_energy
        E = coulomb_energy(par["amplitude_m"], par["mass_kg"], Ff / (par["mass_kg"] * G))
    if quantity == "efficiency":
        from .coulomb_viscous import efficiency
        return efficiency(E, par["amplitude_m"], par["frequency_hz"], par["mass_kg"])
    return E


def _cmd_map(a) -> int:
    import time

    import numpy as np
    p = _design(a)
    p["extra_force_n"] = float(a.extra_force)
    xs = _grid_values("x", *a.x_range, a.nx, a.log)
    ys = _grid_values("y", *a.y_range, a.ny, a.log)
    t0 = time.perf_counter()
    Z = spm_map(p, a.x_param, xs, a.y_param, ys, a.model, a.quantity)
    wall = time.perf_counter() - t0
    i, j = np.unravel_index(int(np.nanargmax(Z)), Z.shape)
    summ = {"model": a.model, "quantity": a.quantity, "x": a.x_param, "y": a.y_param, "nx": int(a.nx),
            "ny": int(a.ny), "max": float(Z[i, j]), "argmax": {a.x_param: float(xs[j]), a.y_param: float(ys[i])},
            "min": float(np.nanmin(Z)), "wall_s": wall}
    if a.out is not None:
        from .compare import plot_map
        a.out.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(a.out / "spm_map.npz", x=xs, y=ys, z=Z)
        plot_map(xs, ys, Z, a.x_param, a.y_param, a.quantity, a.model, a.log, a.out / "spm_map.png")
        summ["png"] = str(a.out / "spm_map.png")
    if a.json:
        print(json.dumps(summ))
    else:
        print(f"{a.model} {a.quantity} over {a.nx} x {a.ny} ({a.x_param} x {a.y_param}) in {wall:.3g} s: "
              f"max {summ['max']:.5g} at {a.x_param} = {xs[j]:.5g}, {a.y_param} = {ys[i]:.5g}")
    return 0


def _cmd_compare(a) -> int:
    from .compare import compare_case
    out = a.out or Path("runs") / f"compare_{Path(a.case).stem}"
    table = compare_case(a.case, a.overrides, out, gravity=a.gravity, dem_npz=a.dem)
    if a.json:
        print(json.dumps(table, default=float))
    else:
        print(f"{'method':34s} {'regime':20s} {'E per cycle (J)':>16s}")
        for row in table["rows"]:
            print(f"{row['method']:34s} {row['regime']:20s} {row['energy_per_cycle_J']:16.6g}")
        print(f"outputs written to {out}/")
    return 0


def run(args) -> int:
    """Dispatch a parsed ``spm``, ``spm-map`` or ``compare-spm`` command; returns the exit code."""
    try:
        if args.command == "spm":
            return _cmd_spm(args)
        if args.command == "spm-map":
            return _cmd_map(args)
        if args.command == "compare-spm":
            return _cmd_compare(args)
    except InputError as exc:
        return _fail(str(exc))
    except ValueError as exc:      # model-level validation (key: problem)
        return _fail(str(exc).splitlines()[0])
    except Exception as exc:       # CaseError, SimulationError: one line, no traceback
        name = type(exc).__name__
        if name in ("CaseError", "SimulationError"):
            return _fail(str(exc).splitlines()[0])
        raise
    return _fail(f"command: unknown {args.command!r}")
