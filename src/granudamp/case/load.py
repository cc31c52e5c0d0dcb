"""Reading a case: a TOML file or an embedded case, ``--set`` overrides, validation.

:func:`load_case` is the public entry: a path, or the name or code of an
embedded case (``floor_tile``, ``FT``; hyphens and underscores alike).
"""

from __future__ import annotations

import copy
import tomllib
from importlib import resources
from pathlib import Path

from pydantic import ValidationError

from ..core.errors import CaseError
from ..core.spec import format_validation_error
from .schema import CAPPED_BY, EXCLUDED_BY_VALUE, EXCLUSIVE_GROUPS, Case


def embedded_cases() -> dict[str, Path]:
    """Embedded case names (file stems) and their TOML paths."""
    folder = resources.files("granudamp") / "case" / "embedded"
    return {Path(p.name).stem: Path(str(p)) for p in folder.iterdir() if p.name.endswith(".toml")}


def _parse_value(text: str):
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _section(data: dict, parts: list[str], key: str, create: bool) -> dict | None:
    """The table that holds the last part of a dotted key (created if missing and ``create``)."""
    node = data
    for p in parts[:-1]:
        nxt = node.get(p, {})
        if not isinstance(nxt, dict):
            raise CaseError(f"{key}: {p} is not a section")
        if p not in node:
            if not create:
                return None
            node[p] = nxt
        node = nxt
    return node


def set_key(data: dict, key: str, value) -> None:
    """Set the dotted ``key`` of raw case data to ``value``: the one setter of runs, studies and designs.

    A key of one alternative of an exclusive group
    (:data:`~granudamp.case.schema.EXCLUSIVE_GROUPS`) drops the keys of the
    group's other alternatives, and a value of
    :data:`~granudamp.case.schema.EXCLUDED_BY_VALUE` drops the keys it rules
    out: ``filling.fill_ratio = 0.3`` replaces a case's ``filling.count``, and
    ``particles.radius_m`` its ``radii_m`` and ``counts``.  An upper bound of
    :data:`~granudamp.case.schema.CAPPED_BY` set below its lower bound lowers
    it: ``filling.settle_max_s = 0.03`` makes a ``settle_min_s`` of 0.1 0.03.

    Raises
    ------
    CaseError
        A part of the key that names a value, not a section.
    """
    parts = key.strip().split(".")
    node = _section(data, parts, key, create=True)
    if len(parts) == 2:
        section, name = parts
        alternatives = EXCLUSIVE_GROUPS.get(section, ())
        if any(name in alt for alt in alternatives):
            for k in (k for alt in alternatives if name not in alt for k in alt):
                node.pop(k, None)
        if isinstance(value, (str, int, float, bool)):
            for k in EXCLUDED_BY_VALUE.get((section, name, value), ()):
                node.pop(k, None)
        low = CAPPED_BY.get((section, name))
        if low is not None and _number(value) and value > 0 and _number(node.get(low)) and node[low] > value:
            node[low] = value
    node[parts[-1]] = copy.deepcopy(value)


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def remove_key(data: dict, key: str) -> None:
    """Remove the dotted ``key`` from raw case data (nothing if it is not there)."""
    parts = key.strip().split(".")
    node = _section(data, parts, key, create=False)
    if node is not None:
        node.pop(parts[-1], None)


def apply_overrides(data: dict, overrides: list[str]) -> dict:
    """Apply ``dotted.key=value`` strings (values parsed as TOML, else strings) with :func:`set_key`.

    Setting a key of an exclusive group drops its competitors
    (``filling.fill_ratio=0.3`` on a case with ``filling.count``); an empty
    value (``dotted.key=``) removes the key.
    """
    given = {}
    for item in overrides or []:
        if "=" not in item:
            raise CaseError(f"--set {item}: expected dotted.key=value")
        key, value = item.split("=", 1)
        if not key.strip():
            raise CaseError(f"--set {item}: the key before '=' is empty; expected dotted.key=value")
        if "\n" in value or "\r" in value:
            raise CaseError(f"--set {key.strip()}: the value holds a line break; give it on one line "
                            f"(a TOML value: 0.01, 'text', [1, 2], {{kind = 'x'}})")
        if value.strip() == "":
            remove_key(data, key)
        else:
            given[key.strip()] = _parse_value(value.strip())
            set_key(data, key, given[key.strip()])
    for (section, high), low in CAPPED_BY.items():   # both bounds given: the later must not hide the conflict
        lo, hi = given.get(f"{section}.{low}"), given.get(f"{section}.{high}")
        if _number(lo) and _number(hi) and 0 < hi < lo:
            raise CaseError(f"{section}: {low} {lo:g} is above {high} {hi:g} (--set)")
    return data


def _code_of(path: Path) -> str:
    try:
        return str(tomllib.loads(path.read_text()).get("code", "")).upper()
    except (OSError, ValueError):
        return ""


def read_case_data(path_or_name: str | Path) -> tuple[dict, Path]:
    """Raw TOML data of a case file or embedded case, and its folder."""
    cases = embedded_cases()
    p = Path(path_or_name)
    aliases = {_code_of(path): name for name, path in cases.items()}
    key = str(path_or_name)
    # a folder is never a case file: an embedded name wins over a folder of that name (a run's --out FT)
    not_a_file = not p.exists() or p.is_dir()
    if not_a_file and key.replace("-", "_") in cases:
        key = key.replace("-", "_")   # "cable-ring-damper" names the same case as "cable_ring_damper"
    if not_a_file and (key in cases or key.upper() in aliases):
        p = cases[key] if key in cases else cases[aliases[key.upper()]]
    if not p.exists():
        raise CaseError(f"case: no file or embedded case named {path_or_name!r} "
                        f"(embedded: {', '.join(sorted(cases))})")
    return read_toml(p, "case"), p.parent


def read_toml(p: Path, key: str) -> dict:
    """A TOML file's data; a directory, an unreadable, binary or non-UTF-8 file is a one-line CaseError."""
    if p.is_dir():
        raise CaseError(f"{key}: {p} is a folder, not a TOML file")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise CaseError(f"{key}: cannot read {p} ({exc.strerror})") from None
    if b"\0" in raw:
        raise CaseError(f"{key}: {p.name} is a binary file, not a TOML file")
    try:
        text = raw.decode("utf-8-sig")   # a byte-order mark (some Windows editors write one) is dropped
    except UnicodeDecodeError as exc:
        raise CaseError(f"{key}: {p.name} is not UTF-8 text (byte {exc.start}); save it as UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{key}: {p.name} is not valid TOML: {exc}") from None


def validate_case(data: dict, base_dir: str | Path = ".") -> Case:
    """Validate raw case data, raising :class:`CaseError` with a one-line message."""
    try:
        case = Case.model_validate({**data, "base_dir": str(base_dir)})
    except ValidationError as exc:
        raise CaseError(format_validation_error(exc, Case, data)) from None
    return case


def load_case(path_or_name: str | Path, overrides: list[str] | None = None) -> Case:
    """Load a case from a TOML path or the name (or code) of an embedded case.

    Parameters
    ----------
    path_or_name : str or Path
        A TOML file, or an embedded case name such as ``"floor_tile"`` or its
        code ``"FT"``.
    overrides : list of str
        ``dotted.key=value`` settings applied before validation.
    """
    data, base = read_case_data(path_or_name)
    data = apply_overrides(data, overrides or [])
    check_alternatives(data)
    return validate_case(data, base)


def check_alternatives(data: dict) -> None:
    """Refuse raw case data (as written, after ``--set``) that gives both ``simulation.dt_s`` and ``dt_fraction``.

    The schema cannot tell a given ``dt_fraction`` from its default (a stored case
    holds both keys), so the case as the user wrote it is checked here: a given
    ``dt_s`` would silently replace the ``dt_fraction`` beside it.
    """
    sim = data.get("simulation")
    if isinstance(sim, dict) and sim.get("dt_s") is not None and sim.get("dt_fraction") is not None:
        raise CaseError("simulation.dt_fraction: dt_s is given too, and dt_s replaces dt_fraction; give one of "
                        "them")
