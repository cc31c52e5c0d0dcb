"""Poured layout: spheres created in batches above the bed, falling and settling under gravity.

This is the factory of EDEM ([seed002]: fill rate 100 % is "as many as can be
poured in") and PFC3D's ``ball generate`` followed by cycling under gravity
([seed004]), done in the compiled engine with the case's own contact law:

1. In each cavity still open, a batch of spheres is created by random
   sequential addition (:func:`granudamp.filling.random.sequential_addition`) in
   the free space above the bed: the part of the cavity's bounding box higher than
   two radii below the highest sphere centre already there, clear of the
   walls and of every sphere.
2. The container stays at rest and the spheres fall and settle under gravity
   (:func:`granudamp.sim.driver.settle`, one compiled call per block of
   windows) for at least the free-fall time across the cavity.
3. Until every cavity holds its target count, or a batch adds fewer than
   ``FULL_FRACTION`` of the spheres already in a cavity (no more fit: the
   cavity is full).

The tangential and rolling contact history is not carried from one batch to
the next (each batch starts its settling from a fresh :class:`State` at the
positions and velocities reached); the final bed is settled once more by the
run itself.  The height is measured against the gravity vector, which must
lie along a container axis.

:func:`poured_capacity` pours "as many as fit" of one sphere size and caches
the count per cavity in a small JSON file under the user's cache folder
(``$GRANUDAMP_CACHE_DIR``, else ``$XDG_CACHE_HOME/granudamp``, else
``~/.cache/granudamp``), keyed by a hash of the container, the sphere
definition, the contact law, gravity, the time step and this algorithm's
version, and written atomically.

:func:`pour_cached` keeps each poured bed there too (``beds/<key>.npz``, its
centres, radii and cavities), keyed by a hash of every array and scalar of
the model the pour runs (walls, contact tables, gravity, time step, skin),
the radii poured, the density, the seed, this algorithm's version and
granudamp's source (:func:`granudamp.core.machine.source_hash`).  A study
whose points differ only in the motion (an apparent-mass map, a frequency
sweep) pours each of its beds once; a bed read back is the same to the bit as
the pour that wrote it, so the runs are unchanged.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import os
import tempfile
import zipfile
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ..geometry.containers.base import Container
from ..sim.driver import settle
from ..sim.model import DamperModel
from ..sim.state import State
from .errors import FillError
from .random import sequential_addition

#: A cavity is full when a batch adds fewer spheres than this fraction of those already in it.
FULL_FRACTION = 0.005
#: Most batches of one pour.
MAX_BATCHES = 60
#: Random-addition attempts per sphere of a batch.
ATTEMPTS = 400
#: Settling of one batch: at least the free-fall time across the cavity plus this, s ...
SETTLE_EXTRA_S = 0.02
#: ... and at most this many times the free-fall time plus ``SETTLE_EXTRA_S``.
SETTLE_MAX_FACTOR = 4.0
#: Kinetic energy below which a batch counts as settled, per sphere, in units of m g R.
SETTLE_TOLERANCE = 1e-3
#: The seed of the capacity pour: the default ``filling.seed``, so that a default-seeded pour of any
#: count up to the capacity repeats its batches.
CAPACITY_SEED = 1
#: Poured beds kept in the cache (``beds/``): those last used.
MAX_BEDS = 300
#: Bump when the algorithm changes: old cached capacities are then recomputed.  2: the pour's step is the
#: material's, not the run's (which is lowered to whole steps per output sample, and so moved with the frequency).
ALGORITHM_VERSION = 2


@dataclass
class Poured:
    """A poured bed.

    Attributes
    ----------
    positions_m : ndarray (n, 3)
        Sphere centres in the container frame, m.
    radius_m : ndarray (n,)
    cavity : ndarray (n,) int64
    per_cavity : dict int -> int
        Spheres placed in each cavity poured.
    full : dict int -> bool
        Whether each cavity filled up (no more spheres fit) before its target.
    batches : int
    settle_s : float
        Simulated time of settling over all batches, s.
    """

    positions_m: np.ndarray
    radius_m: np.ndarray
    cavity: np.ndarray
    per_cavity: dict
    full: dict
    batches: int
    settle_s: float


def gravity_axis(gravity_m_s2) -> tuple[int, float]:
    """The container axis gravity points along and the sign of "up" on it.

    Raises
    ------
    FillError
        Zero gravity, or gravity not along one axis.
    """
    g = np.asarray(gravity_m_s2, float)
    norm = float(np.linalg.norm(g))
    if norm == 0.0:
        raise FillError("filling.layout: the poured layout needs gravity (simulation.gravity_m_s2 is zero)")
    a = int(np.argmax(np.abs(g)))
    if abs(g[a]) < norm * (1.0 - 1e-12):
        raise FillError("filling.layout: the poured layout needs simulation.gravity_m_s2 along a container axis")
    return a, -float(np.sign(g[a]))


def _batch(container: Container, k: int, x: np.ndarray, r: np.ndarray, new_r: np.ndarray,
           axis: int, up: float, seed: int) -> np.ndarray:
    """Positions (m, 3) of as many of ``new_r`` as random addition fits above the bed of cavity k."""
    cav = container.cavities()[k]
    prim_type, prim_data, cav_start = container.packed()
    ptype = prim_type[cav_start[k]:cav_start[k + 1]]
    pdata = prim_data[cav_start[k]:cav_start[k + 1]]
    lo, hi = cav.lo.astype(float).copy(), cav.hi.astype(float).copy()
    rmax = float(max(new_r.max(), r.max() if r.size else 0.0))
    if r.size:
        if up > 0:
            lo[axis] = max(lo[axis], float(x[:, axis].max()) - 2.0 * rmax)
        else:
            hi[axis] = min(hi[axis], float(x[:, axis].min()) + 2.0 * rmax)
    if hi[axis] - lo[axis] < 2.0 * float(new_r.min()):
        return np.zeros((0, 3))
    reach = 2.0 * rmax + 1e-3 * float(new_r.min())
    near = np.all((x > lo - reach) & (x < hi + reach), axis=1) if r.size else np.zeros(0, bool)
    pos, ok = sequential_addition(lo, hi, new_r, ptype, pdata, seed, ATTEMPTS, 1e-3 * float(new_r.min()),
                                  np.ascontiguousarray(x[near]), np.ascontiguousarray(r[near]), True)
    n_ok = int(np.argmin(ok)) if not ok.all() else ok.size     # stop_on_fail: the placed ones come first
    return pos[:n_ok]


def pour(template: DamperModel, container: Container, supply: dict, density_kg_m3: float,
         seed: int, on_batch=None) -> Poured:
    """Pour spheres into cavities in batches until each holds its supply or is full.

    Each cavity is poured on its own (the cavities do not interact), seeded by
    ``(seed, cavity)``: pouring fewer spheres of one size with the same seed
    repeats the batches of a longer pour and stops inside the batch where
    the count is reached, so any count up to the capacity that
    :func:`poured_capacity` found (with the same seed) can be poured again.

    Parameters
    ----------
    template : DamperModel
        The case's model (walls, contact tables, gravity, time step, skin);
        its spheres are ignored.
    container : Container
    supply : dict int -> ndarray
        For each cavity to pour into, the radii (m) to pour, in order.
    density_kg_m3 : float
        Sphere density (mass and inertia of each sphere).
    seed : int
        Seeds the random addition: the same seed gives the same bed.
    on_batch : callable, optional
        Called between batches (interrupt checks).

    Returns
    -------
    Poured
    """
    parts = [_pour_cavity(template, container, k, supply[k], density_kg_m3, seed, on_batch)
             for k in sorted(supply)]
    return Poured(np.vstack([p.positions_m for p in parts]), np.concatenate([p.radius_m for p in parts]),
                  np.concatenate([p.cavity for p in parts]), {k: v for p in parts for k, v in p.per_cavity.items()},
                  {k: v for p in parts for k, v in p.full.items()}, sum(p.batches for p in parts),
                  sum(p.settle_s for p in parts))


def _pour_cavity(template: DamperModel, container: Container, k: int, radii: np.ndarray, density_kg_m3: float,
                 seed: int, on_batch) -> Poured:
    """Pour ``radii`` (in order) into cavity k alone."""
    axis, up = gravity_axis(template.gravity_m_s2)
    g = float(np.linalg.norm(template.gravity_m_s2))
    cavk = container.cavities()[k]
    fall_s = math.sqrt(2.0 * float(cavk.hi[axis] - cavk.lo[axis]) / g)
    rng = np.random.default_rng([seed, k])
    x, v, w = np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3))
    used, full, batches, settle_s = 0, False, 0, 0.0
    while batches < MAX_BATCHES and used < radii.size and not full:
        left = radii[used:]
        new = _batch(container, k, x, radii[:used], left, axis, up, int(rng.integers(2 ** 31)))
        m = new.shape[0]
        full = m == 0 or m < FULL_FRACTION * used
        if m == 0:
            break
        x = np.vstack([x, new])
        v, w = np.vstack([v, np.zeros((m, 3))]), np.vstack([w, np.zeros((m, 3))])
        used += m
        batches += 1
        r = radii[:used]
        mass = density_kg_m3 * 4.0 / 3.0 * math.pi * r ** 3
        model = replace(template, radius_m=r.copy(), mass_kg=mass, inertia_kg_m2=0.4 * mass * r ** 2,
                        cavity=np.full(used, k, np.int64), structure=None)
        st = State.initial(model, x, v, w)
        info = settle(model, st, fall_s * SETTLE_MAX_FACTOR + SETTLE_EXTRA_S, fall_s + SETTLE_EXTRA_S,
                      SETTLE_TOLERANCE)
        settle_s += info.settle_s
        x, v, w = st.x_m.copy(), st.v_m_s.copy(), st.w_rad_s.copy()
        if on_batch is not None:
            on_batch()
    return Poured(x, radii[:used].copy(), np.full(used, k, np.int64), {k: used}, {k: bool(full)}, batches,
                  settle_s)


# --------------------------------------------------------------------------- capacity, cached

def cache_dir() -> Path:
    """Where poured capacities are cached (``$GRANUDAMP_CACHE_DIR``, XDG, or ``~/.cache/granudamp``)."""
    env = os.environ.get("GRANUDAMP_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "granudamp"


def capacity_key(definition: dict) -> str:
    """Hash (16 hex digits) of what a poured capacity depends on."""
    text = json.dumps({**definition, "algorithm": ALGORITHM_VERSION}, sort_keys=True, separators=(",", ":"),
                      default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def poured_capacity(template: DamperModel, container: Container, cavities: list[int], radius_m: float,
                    density_kg_m3: float, definition: dict, on_batch=None) -> dict:
    """How many spheres of ``radius_m`` pouring fits in each of ``cavities``, cached.

    Parameters
    ----------
    template, container, density_kg_m3 : as for :func:`pour`
    cavities : list of int
    radius_m : float
    definition : dict
        Plain data naming everything the result depends on besides the algorithm
        (container, particles, contact law, gravity, time step); hashed for the cache.

    Returns
    -------
    dict
        ``per_cavity`` (list of counts, in the order of ``cavities``), ``total``,
        ``fill_ratio`` (sphere volume over the cavities' volume), ``key``, ``cached``
        (whether it came from the cache).
    """
    key = capacity_key({**definition, "cavities": list(cavities), "radius_m": radius_m})
    path = cache_dir() / "poured" / f"{key}.json"
    try:
        data = json.loads(path.read_text())
        if data.get("key") == key:
            return {**data, "cached": True}
    except (OSError, ValueError):
        pass
    cavs = container.cavities()
    vs = 4.0 / 3.0 * math.pi * radius_m ** 3
    supply = {k: np.full(int(0.75 * cavs[k].volume_m3 / vs) + 1, radius_m) for k in cavities}
    bed = pour(template, container, supply, density_kg_m3, CAPACITY_SEED, on_batch=on_batch)
    per = [int(bed.per_cavity[k]) for k in cavities]
    volume = float(sum(cavs[k].volume_m3 for k in cavities))
    data = {"key": key, "per_cavity": per, "total": int(sum(per)), "fill_ratio": sum(per) * vs / volume,
            "radius_m": radius_m, "batches": bed.batches, "settle_s": bed.settle_s}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{key}.", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "w") as fh:
            fh.write(json.dumps(data, indent=1) + "\n")
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)      # atomic: a reader sees the old file or the whole new one
    except OSError:
        pass  # a read-only cache folder: the capacity is recomputed next time (it is the same number)
    return {**data, "cached": False}


def bed_key(template: DamperModel, supply: dict, density_kg_m3: float, seed: int) -> str:
    """Hash (16 hex digits) of everything :func:`pour` reads: the model but its motion and structure, the supply."""
    from ..core.machine import source_hash

    h = hashlib.sha256()

    def add(name: str, value) -> None:
        h.update(name.encode())
        if isinstance(value, np.ndarray):
            a = np.ascontiguousarray(value)
            h.update(f"{a.dtype.str}{a.shape}".encode())
            h.update(a.tobytes())
        elif dataclasses.is_dataclass(value):
            for f in dataclasses.fields(value):
                add(f"{name}.{f.name}", getattr(value, f.name))
        elif isinstance(value, (list, tuple)):
            for i, v in enumerate(value):
                add(f"{name}[{i}]", v)
        else:
            h.update(repr(value).encode())

    for f in dataclasses.fields(template):
        if f.name not in ("motion", "structure", "radius_m", "mass_kg", "inertia_kg_m2", "cavity"):
            add(f.name, getattr(template, f.name))
    for k in sorted(supply):
        add(f"supply[{k}]", np.asarray(supply[k], float))
    add("density", float(density_kg_m3))
    add("seed", int(seed))
    add("algorithm", ALGORITHM_VERSION)
    add("source", source_hash())
    return h.hexdigest()[:16]


def pour_cached(template: DamperModel, container: Container, supply: dict, density_kg_m3: float,
                seed: int, on_batch=None) -> tuple[Poured, bool]:
    """:func:`pour`, read from the bed cache where the same pour was made before; (bed, whether it was cached).

    The bed is written atomically after a pour (a read-only cache folder only
    means the next run pours again); a cache file that cannot be read, or was
    written for another key, is poured afresh.
    """
    key = bed_key(template, supply, density_kg_m3, seed)
    path = cache_dir() / "beds" / f"{key}.npz"
    bed = _read_bed(path, key)
    if bed is not None:
        with contextlib.suppress(OSError):
            os.utime(path)          # used now: pruning keeps the beds last used
        return bed, True
    bed = pour(template, container, supply, density_kg_m3, seed, on_batch)
    cavities = sorted(bed.per_cavity)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{key}.", suffix=".npz", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            np.savez(fh, key=np.array(key), positions_m=bed.positions_m, radius_m=bed.radius_m,
                     cavity=bed.cavity, cavities=np.array(cavities, np.int64),
                     per_cavity=np.array([bed.per_cavity[k] for k in cavities], np.int64),
                     full=np.array([bed.full.get(k, False) for k in cavities], bool),
                     batches=np.array(bed.batches), settle_s=np.array(bed.settle_s))
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)      # atomic: a reader sees no file or the whole bed
        _prune_beds(path.parent)
    except OSError:
        pass  # a read-only cache folder: the bed is poured again next time (it is the same bed)
    return bed, False


def _read_bed(path: Path, key: str) -> Poured | None:
    """The bed cached at ``path`` for ``key``, or None (no file, another key, or a file that cannot be read)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            if str(z["key"]) != key:
                return None
            per = {int(k): int(v) for k, v in zip(z["cavities"], z["per_cavity"])}
            full = {int(k): bool(v) for k, v in zip(z["cavities"], z["full"])}
            return Poured(z["positions_m"].copy(), z["radius_m"].copy(), z["cavity"].copy(), per, full,
                          int(z["batches"]), float(z["settle_s"]))
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None


def _prune_beds(folder: Path) -> None:
    """Keep the ``MAX_BEDS`` beds last used (a bed read back is touched); older ones are removed."""
    beds = sorted((p for p in folder.glob("*.npz") if not p.name.startswith(".")),   # not a writer's temporary
                  key=lambda p: p.stat().st_mtime, reverse=True)
    for old in beds[MAX_BEDS:]:
        old.unlink(missing_ok=True)


def split_by_capacity(n: int, per_cavity: list[int]) -> list[int]:
    """``n`` spheres shared among cavities in proportion to their capacities (largest remainder)."""
    total = sum(per_cavity)
    exact = [n * c / total for c in per_cavity]
    out = [int(math.floor(e)) for e in exact]
    for i in sorted(range(len(exact)), key=lambda i: (out[i] - exact[i], i))[:n - sum(out)]:
        out[i] += 1
    return out
