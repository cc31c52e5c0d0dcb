"""A study resolved into points: the design (grid, zip, Latin hypercube) and each point's case.

An axis key is a dotted case key, or one of the derived keys:

``radius_at_constant_mass``
    the value is a sphere radius (m); ``filling.count`` becomes
    ``round(N0 (R0 / r)^3)`` with N0, R0 the base case's count and radius
    ([thesis] Table 2.3 example 3).
``fill_ratio_by_count``
    the value is a fill ratio ([thesis] eq. 2.2); ``filling.count`` becomes the
    nearest whole count for the cavity volume, so the resolved case (and its
    hash) names a count.

Every key is set as ``--set`` sets it (:func:`granudamp.case.load.set_key`):
a key of an exclusive group of the schema drops its competitors, so an axis
over ``filling.fill_ratio`` replaces the base case's ``filling.count`` with no
extra overrides, and ``filling.layout = "poured"`` drops ``full_count``.

Each point resolves to a fully validated case (a plain dict, every default
filled in) and a stable hash key of it; :func:`run_study` runs the points not
yet in the results folder and appends each finished run at once as one row.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from ..case.load import apply_overrides, check_alternatives, read_case_data, read_toml, set_key, validate_case
from ..core.errors import CaseError
from .schema import StudySpec, axis_error, value_key

DERIVED_AXES = ("radius_at_constant_mass", "fill_ratio_by_count")
#: Keys added after studies were first stored, per case section, with the value they had in effect before;
#: at that value they do not enter a point's key, so that the rows stored before them keep their keys.
LATER_KEYS = {"simulation": {"min_cycles": None, "max_cycles": None, "steady_rel_tol": None, "portable": False},
              "filling": {"positions_path": None}, "contact": {"stiffness_scale": 1.0}}
#: Keys that never enter a point's key: threads never changes the results (bitwise the same for any count).
NOT_IN_KEY = {"simulation": ("threads",)}


class StudyError(CaseError):
    """Bad study input: one line naming the key and the problem."""


class Study:
    """A validated study: its spec, the base case data and the resolved points.

    Attributes
    ----------
    spec : StudySpec
        With ``--quick`` already applied.
    quick : bool
    base_data : dict
        Raw base case data (with ``set`` not yet applied).
    base_dir : Path
        Folder of the base case (for relative paths in it).
    source : str
        Where the study came from (a path or an embedded name).
    """

    def __init__(self, spec: StudySpec, base_data: dict, base_dir: Path, quick: bool, source: str,
                 study_dir: Path):
        self.spec = spec
        self.base_data = base_data
        self.base_dir = base_dir
        self.quick = quick
        self.source = source
        self.study_dir = study_dir
        self._points: list[dict] | None = None

    @property
    def name(self) -> str:
        return self.spec.name + ("_quick" if self.quick else "")

    @property
    def axis_keys(self) -> list[str]:
        return [a.key for a in self.spec.axes]

    def design(self) -> list[dict[str, Any]]:
        """The parameter combinations, one dict axis key -> value per point."""
        return design(self.spec)

    def points(self) -> list[dict]:
        """Every point resolved: ``{"index", "params", "case", "key"}``; validated."""
        if self._points is None:
            out = []
            for i, params in enumerate(self.design()):
                also = {a.key: a.also_settings() for a in self.spec.axes if a.also}
                case = resolve_point(self.base_data, self.base_dir, self.spec.set, params, also)
                out.append({"index": i, "params": params, "case": case, "key": case_key(case)})
            self._points = out
        return self._points

    def select(self, only: dict[str, list] | None = None) -> list[dict]:
        """The points whose axis values are among ``only``'s, all of them when it is empty.

        Parameters
        ----------
        only : dict, optional
            Axis key -> the values to keep (as :func:`parse_only` returns); a
            point is kept when each of its keys' values is one of them.  The
            points keep their index and key, so their rows are the same as in
            the whole study's run and a later run of the whole study skips them.
        """
        if not only:
            return self.points()
        return [p for p in self.points()
                if all(any(_same_value(p["params"].get(k), v) for v in vals) for k, vals in only.items())]

    def _repr_html_(self) -> str:
        """The study as an HTML table (Jupyter): its axes and their values, the fixed settings, the points."""
        from html import escape

        rows = [("study", self.name), ("base", str(self.spec.base)), ("design", f"{self.spec.combine}, "
                                                                          f"{len(self.points())} points")]
        values = {}
        for pt in self.points():
            for k, v in pt["params"].items():
                values.setdefault(k, []).append(v)
        for k in self.axis_keys:
            vals = list(dict.fromkeys(values.get(k, [])))
            text = ", ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in vals[:12])
            rows.append((f"axis {k}", text + (f", … ({len(vals)} values)" if len(vals) > 12 else "")))
        rows += [(f"set {k}", str(v)) for k, v in self.spec.set.items()]
        body = "".join(f"<tr><td style='text-align:left'>{escape(a)}</td><td style='text-align:left'>{escape(b)}"
                       f"</td></tr>" for a, b in rows)
        return f"<table><tbody>{body}</tbody></table>"


def _same_value(a, b) -> bool:
    """Whether two axis values are the same (numbers to 1e-9 relative, anything else equal)."""
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return math.isclose(float(a), float(b), rel_tol=1e-9, abs_tol=0.0)
    return a == b


def parse_only(study: Study, texts: list[str] | None) -> dict[str, list]:
    """``KEY=V1,V2`` selections (``granudamp sweep --only``) checked against the study's axes.

    Parameters
    ----------
    study : Study
    texts : list of str
        Each ``KEY=V1[,V2...]``: an axis key of the study and some of its values.

    Returns
    -------
    dict
        Axis key -> the axis's own values that were named.

    Raises
    ------
    StudyError
        Not ``KEY=VALUES``, a key that is not an axis, a value not on the axis,
        or a selection that leaves no point.
    """
    only: dict[str, list] = {}
    if not texts:
        return only
    values: dict[str, list] = {}
    for p in study.points():
        for k, v in p["params"].items():
            if not any(_same_value(v, w) for w in values.setdefault(k, [])):
                values[k].append(v)

    def show(vals):
        return ", ".join(f"{v:g}" if isinstance(v, float) else str(v) for v in vals)

    for text in texts:
        key, sep, rest = text.partition("=")
        key = key.strip()
        if not sep or not key or not rest.strip():
            raise StudyError(f"--only: {text!r} is not KEY=VALUE[,VALUE...]")
        if key not in values:
            raise StudyError(f"--only: {key} is not an axis of {study.name} (axes: {', '.join(study.axis_keys)})")
        for item in rest.split(","):
            item = item.strip()
            try:
                wanted: Any = float(item)
            except ValueError:
                wanted = item
            match = [v for v in values[key] if _same_value(v, wanted) or str(v) == item]
            if not match:
                raise StudyError(f"--only {key}: {item} is not on the axis (values: {show(values[key])})")
            kept = only.setdefault(key, [])
            kept += [m for m in match if m not in kept]
    if not study.select(only):
        raise StudyError(f"--only: no point of {study.name} has all of {'; '.join(texts)}")
    return only


def points_left(study: Study, out: str | Path, only: dict[str, list] | None = None) -> tuple[list[dict], float]:
    """The points of ``study`` with no stored row under ``out``, and the planner's estimate of their cost.

    ``only`` restricts them as :meth:`Study.select` does.

    Returns
    -------
    todo : list of dict
        The points (as :meth:`Study.points`) still to run; a stored row of any
        status counts as done.
    cpu_s : float
        Their planner wall time on one core, s (:func:`granudamp.case.plan.plan`
        at its fixed particle-steps rate, counting to ``max_cycles``; a poured
        filling's pour is left out), the same on every machine.
    """
    from .table import read_rows

    rows = read_rows(out) if Path(out).is_dir() else None
    done = stored_keys(rows)
    todo = [p for p in study.select(only) if p["key"] not in done]
    return todo, float(sum(point_cpu_s(p) for p in todo))


def point_cpu_s(point: dict) -> float:
    """The planner's wall time of one point (as :meth:`Study.points` gives it) on one core, s."""
    from ..case.plan import plan

    data = {k: v for k, v in point["case"].items() if k != "base_dir"}
    return plan(validate_case(data, point["case"].get("base_dir", "."))).wall_s


def embedded_studies() -> dict[str, Path]:
    """Embedded study names and their TOML paths."""
    folder = resources.files("granudamp") / "studies" / "embedded"
    return {Path(p.name).stem: Path(str(p)) for p in folder.iterdir() if p.name.endswith(".toml")}


def load_study(path_or_name: str | Path, quick: bool = False) -> Study:
    """Load, validate and resolve a study file or embedded study.

    Raises
    ------
    StudyError
        Unknown key, wrong type, empty axis, a point that is not a valid case.
    """
    p = Path(path_or_name)
    studies = embedded_studies()
    # a folder is never a study file: an embedded name wins over a folder of that name (a sweep's --out)
    if (not p.exists() or p.is_dir()) and str(path_or_name) in studies:
        p = studies[str(path_or_name)]
    if not p.exists():
        raise StudyError(f"study: no file or embedded study named {str(path_or_name)!r} "
                         f"(embedded: {', '.join(sorted(studies))})")
    try:
        data = read_toml(p, "study")
    except CaseError as exc:
        raise StudyError(str(exc)) from None
    try:
        spec = StudySpec.model_validate(data)
    except ValidationError as exc:
        raise StudyError(axis_error(exc, data)) from None
    if quick and spec.quick is not None:
        q = spec.quick
        upd = {"set": {**spec.set, **q.set}}
        if q.axes is not None:
            upd["axes"] = q.axes
        if q.points is not None:
            upd["points"] = q.points
        spec = spec.model_copy(update=upd)
    spec = _count_until_steady(spec)
    if spec.combine == "lhs" and spec.points is None:
        raise StudyError("points: a Latin-hypercube study needs points")
    for a in spec.axes:
        if spec.combine != "lhs" and a.samples is not None:
            raise StudyError(f"{a.key}: samples need combine = \"lhs\"")
    if len({a.key for a in spec.axes}) != len(spec.axes):
        raise StudyError("axes: the same key appears twice")
    base = spec.base
    bp = Path(base)
    if not bp.is_absolute() and (p.parent / bp).exists():
        base = str(p.parent / bp)
    try:
        base_data, base_dir = read_case_data(base)
        check_alternatives(base_data)
    except CaseError as exc:
        raise StudyError(str(exc).replace("case: ", "base: ", 1)) from None
    if spec.set.get("simulation.counted_cycles") == "until_steady" and spec.min_cycles is None \
            and "simulation.min_cycles" not in spec.set:
        spec = spec.model_copy(update={"set": {**spec.set, "simulation.min_cycles":
                                               max(3, _base_counted_cycles(base_data))}})
    study = Study(spec, base_data, base_dir, quick, str(path_or_name), p.parent)
    check_points(study)  # every point valid and runnable now: bad input fails before anything runs
    return study


def case_base(case: str, overrides: list[str] | None = None) -> tuple[dict, Path]:
    """The raw data of a case file or embedded case with ``--set`` values applied, and its folder.

    Raises
    ------
    StudyError
        The case cannot be read, or a value cannot be set.
    """
    try:
        data, base_dir = read_case_data(case)
        return apply_overrides(data, list(overrides or [])), base_dir
    except CaseError as exc:
        raise StudyError(str(exc)) from None


def generated_study(spec: StudySpec, base_data: dict, base_dir: Path, source: str) -> Study:
    """A study a command builds (``soften``, ``characterize``), checked as :func:`load_study` checks a file's."""
    study = Study(spec, base_data, base_dir, False, source, Path.cwd())
    check_points(study)
    return study


def check_points(study: Study) -> None:
    """Refuse a study with a point that could not start: a case its planner refuses (time step above the
    stability estimate, more spheres than fit, more memory or steps than any machine has), or, for a
    grid or a positions file, a case that does not build (more spheres than the grid holds, a bad
    file: :func:`granudamp.case.build.check_build`, cheap for these layouts; a random or poured
    placement is tried only when the point runs).

    A point too long for a day is not refused (a study may hold long runs); only what no run could do.

    Raises
    ------
    StudyError
        One line naming the point's axis values and the case's problem.
    """
    from ..case.build import check_build
    from ..case.plan import check_plan, plan

    for point in study.points():
        data = {k: v for k, v in point["case"].items() if k != "base_dir"}
        try:
            case = validate_case(data, point["case"].get("base_dir", "."))
            check_plan(plan(case), force=True)
            if case.filling.layout in ("grid", "file"):
                check_build(case)
        except CaseError as exc:
            values = ", ".join(f"{k} = {v!r}" for k, v in point["params"].items())
            raise StudyError(f"axes: the point {values} cannot run: {exc}") from None


def _count_until_steady(spec: StudySpec) -> StudySpec:
    """The study with ``simulation.counted_cycles = "until_steady"`` in its ``set``, where it applies."""
    keys = set(spec.set) | {a.key for a in spec.axes}
    if not spec.until_steady or "simulation.counted_cycles" in keys:
        return spec
    extra = {"simulation.counted_cycles": "until_steady"}
    if spec.min_cycles is not None:
        extra["simulation.min_cycles"] = spec.min_cycles
    if spec.max_cycles is not None:
        extra["simulation.max_cycles"] = spec.max_cycles
    return spec.model_copy(update={"set": {**spec.set, **extra}})


def _base_counted_cycles(data: dict) -> int:
    v = data.get("simulation", {}).get("counted_cycles", 1)
    return v if isinstance(v, int) else 1


def design(spec: StudySpec) -> list[dict[str, Any]]:
    """Combine the axes into points (grid, zip or seeded Latin hypercube)."""
    keys = [a.key for a in spec.axes]
    if spec.combine == "lhs":
        from scipy.stats import qmc

        n = spec.points
        u = qmc.LatinHypercube(d=len(keys), seed=spec.seed).random(n)
        cols = []
        for j, a in enumerate(spec.axes):
            if a.samples is not None:
                cols.append(a.samples.at(u[:, j]))
            else:  # a discrete axis: pick among its values by stratum
                vals = a.values if a.values is not None else a.range.values()
                idx = np.minimum((u[:, j] * len(vals)).astype(int), len(vals) - 1)
                cols.append([vals[i] for i in idx])
        return [dict(zip(keys, row)) for row in zip(*cols)]
    lists = []
    for a in spec.axes:
        vals = a.values if a.values is not None else a.range.values()
        if not vals:
            raise StudyError(f"{a.key}: empty axis")
        lists.append(vals)
    if spec.combine == "zip":
        n = {len(v) for v in lists}
        if len(n) != 1:
            raise StudyError(f"axes: zip needs axes of equal length, got "
                             f"{', '.join(f'{k}={len(v)}' for k, v in zip(keys, lists))}")
        return [dict(zip(keys, row)) for row in zip(*lists)]
    return [dict(zip(keys, row)) for row in itertools.product(*lists)]


def _cavity_volume(data: dict, base_dir) -> float:
    case = validate_case(data, base_dir)
    cavs = case.container.container().cavities()
    chosen = case.filling.cavities if case.filling.cavities is not None else range(len(cavs))
    return float(sum(cavs[c].volume_m3 for c in chosen))


def _apply_derived(data: dict, base_data: dict, base_dir, key: str, value) -> None:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise StudyError(f"{key}: expected a number, got {value!r}") from None
    if value <= 0:
        raise StudyError(f"{key}: must be > 0")
    if key == "radius_at_constant_mass":
        r0 = base_data.get("particles", {}).get("radius_m")
        n0 = base_data.get("filling", {}).get("count")
        if r0 is None or n0 is None:
            raise StudyError(f"{key}: the base case needs particles.radius_m and filling.count")
        set_key(data, "particles.radius_m", value)
        set_key(data, "filling.count", max(1, int(round(n0 * (r0 / value) ** 3))))
    elif key == "fill_ratio_by_count":
        r = data.get("particles", {}).get("radius_m")
        if r is None:
            raise StudyError(f"{key}: the case needs a single particles.radius_m")
        vol = _cavity_volume(data, base_dir)
        set_key(data, "filling.count", max(1, int(round(value * vol / (4.0 / 3.0 * math.pi * r ** 3)))))


def resolve_point(base_data: dict, base_dir, fixed: dict, params: dict,
                  also: dict[str, list] | None = None) -> dict:
    """The fully resolved case of one point, as plain data (every default filled in).

    Parameters
    ----------
    base_data : dict
        Raw base case data.
    fixed : dict
        Dotted key -> value applied to every point (the study's ``set``).
    params : dict
        Dotted (or derived) key -> value of this point.
    also : dict, optional
        Axis key -> further dotted keys set to the same value, or ``(key, value map)``
        pairs (:meth:`AxisSpec.also_settings`) whose value the map gives for the axis's.

    Raises
    ------
    StudyError
        Naming the dotted key when the result is not a valid case.
    """
    try:
        return _resolve(base_data, base_dir, fixed, params, also or {})
    except StudyError:
        raise
    except CaseError as exc:
        raise StudyError(str(exc)) from None


def _resolve(base_data: dict, base_dir, fixed: dict, params: dict, also: dict) -> dict:
    data = copy.deepcopy(base_data)
    for k, v in fixed.items():
        if k in DERIVED_AXES:
            _apply_derived(data, base_data, base_dir, k, v)
        else:
            set_key(data, k, v)
    derived = []
    for k, v in params.items():
        if k in DERIVED_AXES:
            derived.append((k, v))
        else:
            set_key(data, k, v)
            for extra in also.get(k, ()):
                key, own = (extra, None) if isinstance(extra, str) else extra
                set_key(data, key, v if own is None else own[value_key(v)])
    for k, v in derived:  # after the plain keys, so they see e.g. a changed container
        _apply_derived(data, base_data, base_dir, k, v)
    try:
        case = validate_case(data, base_dir)
    except CaseError as exc:
        raise StudyError(str(exc)) from None
    out = case.model_dump(mode="json")
    out["base_dir"] = str(base_dir)
    return out


def case_key(case: dict) -> str:
    """Stable hash of a resolved case (base_dir, cosmetic keys and simulation.threads left out), 16 hex digits."""
    d = {k: v for k, v in case.items() if k not in ("base_dir", "description")}
    for section in LATER_KEYS.keys() | NOT_IN_KEY.keys():
        part = d.get(section)
        if isinstance(part, dict):
            later, never = LATER_KEYS.get(section, {}), NOT_IN_KEY.get(section, ())
            d[section] = {k: v for k, v in part.items() if k not in never and not (k in later and v == later[k])}
    text = json.dumps(d, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def stored_case_json(case: dict) -> str:
    """A resolved case as a stored row holds it (``case_json``): sorted JSON without ``base_dir``.

    ``base_dir`` is a folder of the machine that ran the point; the row's key
    leaves it out (:func:`case_key`), and the study names its base case.
    """
    return json.dumps({k: v for k, v in case.items() if k != "base_dir"}, sort_keys=True)


def row_keys(key: str, case_json) -> set[str]:
    """A stored row's point keys: its stored ``key``, and the key its ``case_json`` has now.

    A row stored while a later key entered the keys unset (``filling.positions_path``
    between its introduction and :data:`LATER_KEYS` taking it in) still
    counts as its point's row, so a resumed study does not run it again.
    """
    return {key, case_key(json.loads(case_json))} if isinstance(case_json, str) and case_json else {key}


def stored_keys(rows) -> set[str]:
    """The point keys a table of stored rows holds (:func:`row_keys` of each row)."""
    if rows is None or not len(rows):
        return set()
    cases = rows["case_json"] if "case_json" in rows else [None] * len(rows)
    return set().union(*(row_keys(k, c) for k, c in zip(rows["key"], cases)))
