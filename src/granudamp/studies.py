"""Parameter studies: a base case plus axes, run on local processes or a Dask cluster.

A study file (TOML)::

    name = "ring_amplitude_frequency"
    description = "thesis Table 2.3 example 1"
    base = "ring_cable"                 # embedded case name/code, or a path relative to this file
    combine = "grid"                    # grid | zip | lhs
    points = 20                         # lhs only: number of points
    seed = 0                            # lhs only
    set = { "simulation.counted_cycles" = 4 }   # fixed overrides for every point
    metrics = ["efficiency", "collision_share"] # what the figures show (optional)

    [[axes]]
    key = "motion.amplitude_m"
    values = [0.05, 0.1, 0.2]           # or range = { start, stop, num } / { start, stop, step }
                                        # or samples = { low, high, log = false } (lhs)
    [[axes]]
    key = "motion.frequency_hz"
    range = { start = 5.0, stop = 20.0, num = 4 }

    [quick]                             # what --quick changes: set (merged), axes (replace), points
    set = { "simulation.warmup_cycles" = 1 }

An axis key is a dotted case key, or one of the derived keys:

``radius_at_constant_mass``
    the value is a sphere radius (m); ``filling.count`` becomes
    ``round(N0 (R0 / r)^3)`` with N0, R0 the base case's count and radius
    (thesis Table 2.3 example 3).
``fill_ratio_by_count``
    the value is a fill ratio (thesis eq. 2.2); ``filling.count`` becomes the
    nearest whole count for the cavity volume, so the resolved case (and its
    hash) names a count.

Setting one of ``filling.count``, ``fill_ratio``, ``mass_ratio``, ``fill_rate``
removes the others, so an axis over any of them needs no extra overrides.

Each point resolves to a fully validated case (a plain dict, every default
filled in) and a stable hash key of it; :func:`run_study` runs the points not
yet in the results folder and appends each finished run at once as one row.
"""

from __future__ import annotations

import concurrent.futures as cf
import copy
import hashlib
import itertools
import json
import math
import multiprocessing
import os
import socket
import time
import tomllib
import traceback
from collections.abc import Callable
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from . import __version__
from .case import CaseError, _format_error, read_case_data, validate_case

DERIVED_AXES = ("radius_at_constant_mass", "fill_ratio_by_count")
AMOUNT_KEYS = ("count", "fill_ratio", "mass_ratio", "fill_rate")
ROWS_DIR = "rows"
TABLE = "results.parquet"


class StudyError(CaseError):
    """Bad study input: one line naming the key and the problem."""


# --------------------------------------------------------------------------- schema

class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RangeSpec(_Strict):
    """Evenly spaced values: ``num`` points from start to stop (inclusive), or a ``step``."""

    start: float
    stop: float
    num: int | None = Field(default=None, ge=1)
    step: float | None = None
    log: bool = False

    @model_validator(mode="after")
    def _one(self):
        if (self.num is None) == (self.step is None):
            raise ValueError("give exactly one of num and step")
        if self.step is not None and (self.step == 0 or (self.stop - self.start) * self.step < 0):
            raise ValueError("step must be non-zero and point from start to stop")
        if self.log and (self.start <= 0 or self.stop <= 0):
            raise ValueError("a log range needs start and stop > 0")
        return self

    def values(self) -> list[float]:
        if self.num is not None:
            if self.log:
                v = np.geomspace(self.start, self.stop, self.num)
            else:
                v = np.linspace(self.start, self.stop, self.num)
        else:
            n = int(math.floor((self.stop - self.start) / self.step + 1e-9)) + 1
            v = self.start + self.step * np.arange(n)
        return [float(round(x, 12)) for x in v]


class SamplesSpec(_Strict):
    """A continuous interval sampled by the Latin-hypercube design."""

    low: float
    high: float
    log: bool = False
    integer: bool = False

    @model_validator(mode="after")
    def _order(self):
        if self.high <= self.low:
            raise ValueError("high must exceed low")
        if self.log and self.low <= 0:
            raise ValueError("a log interval needs low > 0")
        return self

    def at(self, u: np.ndarray) -> list:
        if self.log:
            v = np.exp(np.log(self.low) + u * (np.log(self.high) - np.log(self.low)))
        else:
            v = self.low + u * (self.high - self.low)
        if self.integer:
            return [int(round(x)) for x in v]
        return [float(x) for x in v]


class AxisSpec(_Strict):
    """One study parameter: a dotted case key (or a derived key) and its values."""

    key: str = Field(min_length=1)
    values: list[Any] | None = None
    range: RangeSpec | None = None
    samples: SamplesSpec | None = None
    also: list[str] = Field(default_factory=list)
    label: str | None = None

    @model_validator(mode="after")
    def _one(self):
        given = [self.values is not None, self.range is not None, self.samples is not None]
        if sum(given) != 1:
            raise ValueError("give exactly one of values, range and samples")
        if self.values is not None and len(self.values) == 0:
            raise ValueError("empty axis")
        return self


class QuickSpec(_Strict):
    """What ``--quick`` changes."""

    set: dict[str, Any] = Field(default_factory=dict)
    axes: list[AxisSpec] | None = None
    points: int | None = Field(default=None, ge=1)


class StudySpec(_Strict):
    """A parameter study."""

    name: str = Field(min_length=1)
    description: str = ""
    reference: str = ""
    base: str
    combine: Literal["grid", "zip", "lhs"] = "grid"
    points: int | None = Field(default=None, ge=1)
    seed: int = 0
    set: dict[str, Any] = Field(default_factory=dict)
    metrics: list[str] = Field(default_factory=lambda: ["energy_per_cycle_J", "efficiency",
                                                        "collision_share"])
    axes: list[AxisSpec] = Field(min_length=1)
    quick: QuickSpec | None = None


def _format(err: ValidationError) -> str:
    e = err.errors()[0]
    loc = ".".join(str(p) for p in e["loc"])
    if e["type"] == "too_short" and loc.endswith("axes"):
        return f"{loc}: a study needs at least one axis"
    return _format_error(err)


def _axis_error(err: ValidationError, data: dict) -> str:
    """Name the axis by its dotted key where the error is inside ``axes[i]``."""
    e = err.errors()[0]
    loc = list(e["loc"])
    if len(loc) >= 2 and loc[0] in ("axes",) and isinstance(loc[1], int):
        try:
            key = data["axes"][loc[1]]["key"]
            msg = e["msg"].removeprefix("Value error, ")
            if e["type"] == "extra_forbidden":
                msg = f"unknown axis key {'.'.join(str(p) for p in loc[2:])!r}"
            return f"{key}: {msg}"
        except (KeyError, IndexError, TypeError):
            pass
    return _format(err)


# --------------------------------------------------------------------------- a loaded study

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
                also = {a.key: a.also for a in self.spec.axes if a.also}
                case = resolve_point(self.base_data, self.base_dir, self.spec.set, params, also)
                out.append({"index": i, "params": params, "case": case, "key": case_key(case)})
            self._points = out
        return self._points


def embedded_studies() -> dict[str, Path]:
    """Embedded study names and their TOML paths."""
    folder = resources.files("granudamp") / "studies"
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
    if not p.exists() and str(path_or_name) in studies:
        p = studies[str(path_or_name)]
    if not p.exists():
        raise StudyError(f"study: no file or embedded study named {str(path_or_name)!r} "
                         f"(embedded: {', '.join(sorted(studies))})")
    try:
        data = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(f"study: {p.name} is not valid TOML: {exc}") from None
    try:
        spec = StudySpec.model_validate(data)
    except ValidationError as exc:
        raise StudyError(_axis_error(exc, data)) from None
    if quick and spec.quick is not None:
        q = spec.quick
        upd = {"set": {**spec.set, **q.set}}
        if q.axes is not None:
            upd["axes"] = q.axes
        if q.points is not None:
            upd["points"] = q.points
        spec = spec.model_copy(update=upd)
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
    except CaseError as exc:
        raise StudyError(str(exc).replace("case: ", "base: ", 1)) from None
    study = Study(spec, base_data, base_dir, quick, str(path_or_name), p.parent)
    study.points()  # validate every point now: bad input fails before anything runs
    return study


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


# --------------------------------------------------------------------------- resolving a point

def _set(data: dict, key: str, value) -> None:
    parts = key.split(".")
    if parts[0] == "filling" and len(parts) == 2 and parts[1] in AMOUNT_KEYS:
        for k in AMOUNT_KEYS:
            data.get("filling", {}).pop(k, None)
    if parts[0] == "particles" and len(parts) == 2 and parts[1] in ("radius_m", "radii_m", "distribution"):
        for k in ("radius_m", "radii_m", "counts", "distribution"):
            data.get("particles", {}).pop(k, None)
    node = data
    for p in parts[:-1]:
        nxt = node.setdefault(p, {})
        if not isinstance(nxt, dict):
            raise StudyError(f"{key}: {p} is not a section")
        node = nxt
    node[parts[-1]] = copy.deepcopy(value)


def _cavity_volume(data: dict, base_dir) -> float:
    from .engine import container_of

    case = validate_case(data, base_dir)
    cavs = container_of(case.container).cavities()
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
        _set(data, "particles.radius_m", value)
        _set(data, "filling.count", max(1, int(round(n0 * (r0 / value) ** 3))))
    elif key == "fill_ratio_by_count":
        r = data.get("particles", {}).get("radius_m")
        if r is None:
            raise StudyError(f"{key}: the case needs a single particles.radius_m")
        vol = _cavity_volume(data, base_dir)
        _set(data, "filling.count", max(1, int(round(value * vol / (4.0 / 3.0 * math.pi * r ** 3)))))


def resolve_point(base_data: dict, base_dir, fixed: dict, params: dict,
                  also: dict[str, list[str]] | None = None) -> dict:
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
        Axis key -> further dotted keys set to the same value.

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
            _set(data, k, v)
    derived = []
    for k, v in params.items():
        if k in DERIVED_AXES:
            derived.append((k, v))
        else:
            _set(data, k, v)
            for extra in also.get(k, ()):
                _set(data, extra, v)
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
    """Stable hash of a resolved case (base_dir and cosmetic keys left out), 16 hex digits."""
    d = {k: v for k, v in case.items() if k not in ("base_dir", "description")}
    text = json.dumps(d, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# --------------------------------------------------------------------------- one run (worker side)

def run_point(point: dict, series_dir: str | None = None) -> dict:
    """Run one resolved point and return its results row (never raises).

    Parameters
    ----------
    point : dict
        ``{"index", "params", "case", "key"}`` from :meth:`Study.points`.
    series_dir : str, optional
        Folder for the per-run ``timeseries.h5`` and ``summary.json``
        (``<series_dir>/<key>/``); none written if not given.

    Returns
    -------
    dict
        ``key``, ``index``, the parameters, ``status`` (``ok`` or ``failed``),
        ``error``, ``wall_s``, ``granudamp_version``, ``host``, ``case_json``
        and the metrics of :func:`granudamp.metrics.summary_metrics`.
    """
    t0 = time.perf_counter()
    row = {"key": point["key"], "index": int(point["index"]), "status": "ok", "error": "",
           "granudamp_version": __version__, "host": socket.gethostname(),
           "case_json": json.dumps(point["case"], sort_keys=True)}
    for k, v in point["params"].items():
        row[k] = v
    try:
        from . import metrics
        from .engine import simulate

        case_data = {k: v for k, v in point["case"].items() if k != "base_dir"}
        case = validate_case(case_data, point["case"].get("base_dir", "."))
        result = simulate(case)
        row.update(metrics.summary_metrics(result))
        if series_dir:
            from .output import write_result

            write_result(result, Path(series_dir) / point["key"], plots=False)
    except Exception as exc:  # noqa: BLE001 - every failure becomes a row
        row["status"] = "failed"
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        row["error"] = f"{type(exc).__name__}: {msg}"
        row["traceback"] = traceback.format_exc(limit=5)
    row["wall_s"] = time.perf_counter() - t0
    return row


# --------------------------------------------------------------------------- the results table

def _write_parquet_atomic(df, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    df.to_parquet(tmp, index=False)
    os.replace(tmp, path)


def _row_frame(row: dict):
    import pandas as pd

    clean = {}
    for k, v in row.items():
        if isinstance(v, (list, dict)):
            v = json.dumps(v)
        clean[k] = [v]
    return pd.DataFrame(clean)


def write_row(out: Path, row: dict) -> Path:
    """Store one finished run at once: ``rows/<key>.parquet`` (atomic rename)."""
    folder = Path(out) / ROWS_DIR
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{row['key']}.parquet"
    _write_parquet_atomic(_row_frame(row), path)
    return path


def read_rows(out: Path):
    """All stored rows as one DataFrame sorted by point index (empty frame if none)."""
    import pandas as pd

    folder = Path(out) / ROWS_DIR
    files = sorted(folder.glob("*.parquet")) if folder.exists() else []
    frames = []
    for f in files:
        try:
            frames.append(pd.read_parquet(f))
        except Exception:  # noqa: BLE001 - a torn file (cannot happen with rename) is skipped
            continue
    if not frames:
        return pd.DataFrame()
    frames = [f.dropna(axis=1, how="all") for f in frames]
    df = pd.concat(frames, ignore_index=True)
    df = df.drop_duplicates("key", keep="last")
    if "index" in df:
        df = df.sort_values("index", kind="stable").reset_index(drop=True)
    return df


def consolidate(out: Path):
    """Rewrite ``results.parquet`` from the row files (temp file + rename); returns the frame."""
    df = read_rows(out)
    if len(df):
        _write_parquet_atomic(df, Path(out) / TABLE)
    return df


def read_results(out: Path):
    """The results table of a study folder (from the row files, which are the truth)."""
    return read_rows(out)


# --------------------------------------------------------------------------- the runner

def _scheduler_client(address: str, timeout_s: float = 5.0):
    """A ``dask.distributed.Client`` on ``address``, or :class:`StudyError` within ``timeout_s``."""
    try:
        from dask.distributed import Client
    except ImportError:  # pragma: no cover
        raise StudyError("--scheduler: dask.distributed is not installed "
                         "(pip install 'dask[distributed]')") from None
    try:
        return Client(address, timeout=f"{timeout_s}s")
    except Exception as exc:  # noqa: BLE001 - OSError, TimeoutError, ValueError...
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise StudyError(f"--scheduler: cannot reach {address}: {msg}") from None


def _study_meta(study: Study) -> dict:
    return {"study": study.spec.name, "quick": study.quick, "source": study.source,
            "axes": study.axis_keys, "metrics": study.spec.metrics,
            "description": study.spec.description, "reference": study.spec.reference,
            "combine": study.spec.combine, "n_points": len(study.points()),
            "granudamp_version": __version__}


def check_results_folder(out: Path, meta: dict) -> None:
    """Refuse a results folder that holds another study (or the other size of this one)."""
    path = Path(out) / "study.json"
    if not path.exists():
        return
    try:
        old = json.loads(path.read_text())
    except (OSError, ValueError):
        return
    if old.get("study") != meta["study"] or bool(old.get("quick")) != bool(meta["quick"]):
        size = lambda m: "quick" if m.get("quick") else "full"
        raise StudyError(f"--out: {out} holds results of study {old.get('study')!r} ({size(old)} size), "
                         f"not {meta['study']!r} ({size(meta)}); choose another folder")


def run_study(study: Study, out: Path, workers: int | None = None, scheduler: str | None = None,
              client=None, connect_timeout_s: float = 5.0, retry_failed: bool = False, keep_series: bool = False,
              on_row: Callable[[dict, int, int, int], None] | None = None,
              on_start: Callable[[int, int], None] | None = None) -> Any:
    """Run the points of a study not yet stored in ``out`` and return the table.

    Parameters
    ----------
    study : Study
    out : Path
        Results folder: ``study.json``, ``rows/<key>.parquet`` (one per finished
        run, written as it finishes), ``results.parquet`` (consolidated) and,
        with ``keep_series``, ``series/<key>/``.
    workers : int, optional
        Local worker processes (default: the CPU count); 0 runs the points
        in this process, one after the other.  Ignored with a scheduler.
    scheduler : str, optional
        Address of an existing Dask distributed scheduler
        (``tcp://host:8786``); the runs are submitted there.
    client : dask.distributed.Client, optional
        An existing client (instead of ``scheduler``).
    connect_timeout_s : float
        How long to try to reach ``scheduler``.
    retry_failed : bool
        Run again the points whose stored row is ``failed``.
    on_row : callable, optional
        ``on_row(row, done, failed, total)`` after each stored row.
    on_start : callable, optional
        ``on_start(to_run, already_done)`` before the first submission.

    Returns
    -------
    pandas.DataFrame
        The whole table (old and new rows), sorted by point index.
    """
    out = Path(out)
    meta = _study_meta(study)
    check_results_folder(out, meta)
    out.mkdir(parents=True, exist_ok=True)
    (out / "study.json").write_text(json.dumps(meta, indent=2))
    existing = read_rows(out)
    finished = set()
    if len(existing):
        ok = existing if retry_failed is False else existing[existing["status"] == "ok"]
        finished = set(ok["key"])
    points = study.points()
    todo, seen = [], set()
    for p in points:
        if p["key"] in finished or p["key"] in seen:
            continue
        seen.add(p["key"])
        todo.append(p)
    total = len(todo)
    done = failed = 0
    if on_start:
        on_start(total, len(points) - total)
    series = str(out / "series") if keep_series else None
    if todo:
        def store(row, lost=False):
            nonlocal done, failed
            if not lost:  # a lost run (dead worker) is not stored: the next run repeats it
                write_row(out, row)
                consolidate(out)
            done += 1
            failed += row["status"] != "ok"
            if on_row:
                on_row(row, done, failed, total)

        if client is not None or scheduler is not None:
            own = client is None
            client = client or _scheduler_client(scheduler, connect_timeout_s)
            try:
                from dask.distributed import as_completed

                futures = [client.submit(run_point, p, series, key=f"granudamp-{p['key']}", pure=False)
                           for p in todo]
                by_future = {f: p for f, p in zip(futures, todo)}
                for fut in as_completed(futures):
                    try:
                        row = fut.result()
                    except Exception as exc:  # noqa: BLE001 - a lost worker, etc.
                        store(_lost_row(by_future[fut], exc), lost=True)
                        continue
                    store(row)
            finally:
                if own:
                    client.close()
        elif workers == 0:  # in this process, one after the other (debugging, tiny studies)
            for p in todo:
                store(run_point(p, series))
        else:
            n = max(1, min(workers or os.cpu_count() or 1, len(todo)))
            ctx = multiprocessing.get_context("spawn")
            with cf.ProcessPoolExecutor(max_workers=n, mp_context=ctx) as pool:
                futs = {pool.submit(run_point, p, series): p for p in todo}
                try:
                    for fut in cf.as_completed(futs):
                        try:
                            row = fut.result()
                        except Exception as exc:  # noqa: BLE001 - a worker that died
                            store(_lost_row(futs[fut], exc), lost=True)
                            continue
                        store(row)
                except BaseException:  # Ctrl-C: stop now, the stored rows stay
                    procs = list((getattr(pool, "_processes", None) or {}).values())
                    pool.shutdown(wait=False, cancel_futures=True)
                    for proc in procs:
                        proc.terminate()
                    raise
    return consolidate(out)


def _lost_row(point: dict, exc: BaseException) -> dict:
    row = {"key": point["key"], "index": int(point["index"]), "status": "failed",
           "error": f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}",
           "granudamp_version": __version__, "host": "", "wall_s": float("nan"),
           "case_json": json.dumps(point["case"], sort_keys=True)}
    row.update(point["params"])
    return row
