"""Property-based, across commands: any options and spec files keep the promises of ``granudamp run``.

Hypothesis draws a command and a handful of its options from a pool of good
and hostile values (NaN, negatives, huge numbers, paths that are a user's
file, a folder of user files, the current folder, a missing file, spec files
whose name leaves the output folder, broken mesh and CSV files).  Each
command runs in this process in a sandbox folder, only its cheap forms: the
long ones with ``--dry-run`` (run, sweep, optimize, sensitivity), the
single-particle model on small maps, validate with its suite replaced by one
exact check.  The invariants:

* the exit code is 0, 2, 3 or 130;
* stderr has at most 3 lines, and no traceback (an uncaught exception fails the test with its own);
* every file of the user's (in the sandbox before the command) is unchanged, and new files appear only
  in the output folders the command names (``--out``, or its default folder);
* no process is left: the command starts none that outlives it.

150 examples take a few seconds; ``GRANUDAMP_FUZZ_EXAMPLES=2000`` searches longer, and
``--hypothesis-show-statistics`` shows the exit codes each command reached.
"""

from __future__ import annotations

import hashlib
import multiprocessing
import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from granudamp.cli import main
from support import spm_spec

NUMBERS = ["0", "-1", "1", "2", "7", "nan", "inf", "-inf", "1e308", "1e-300", "x", "", "100000000"]
#: Output locations relative to the sandbox: new ones, a user's file, a folder of user files, the sandbox itself.
OUTS = ["out/a", "out/b/c", "user/notes.txt", "user", ".", "out/" + "n" * 300, "user/notes.txt/deeper"]
#: Folders given as a command's DIR.
DIRS = ["user", "missing", "out/a", "."]
#: Where a command may write: the --out tokens and the default folders (runs/, studies/, ...).
OUTPUT_ROOTS = ("out", "runs", "studies", "optimize", "sensitivity", "validation", "predict")

STUDY = 'name = "{name}"\nbase = "floor_tile"\n{extra}[[axes]]\nkey = "{key}"\nvalues = {values}\n'
CASE_SETS = ["motion.amplitude_m=0.05", "motion.amplitude_m=nan", "filling.seed=-1", "filling.count=5000",
             "filling.grid_counts=[2, 2, 1]", "filling.settle_min_s=0.5", "simulation.dt_fraction=5",
             "=5", "motion.frequency_hz=1\nmotion.amplitude_m=2", "filling.layout='file'",
             "particles.radius_m=", "bogus.key=1", "simulation.threads=-1"]


def _files(folder: Path) -> dict[str, str]:
    out = {}
    for p in folder.rglob("*"):
        if p.is_file() and not p.is_symlink():
            out[str(p.relative_to(folder))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def _sandbox(root: Path) -> None:
    """The user's files and the spec files the commands are given."""
    user = root / "user"
    user.mkdir()
    (user / "notes.txt").write_text("my notes\n")
    (user / "report.html").write_text("<h1>mine</h1>\n")
    (user / "spm.json").write_text("{}\n")
    (root / "good_study.toml").write_text(STUDY.format(name="ok", extra="", key="motion.amplitude_m",
                                                       values="[0.01, 0.02]"))
    (root / "escape_study.toml").write_text(STUDY.format(name="../../user/x", extra="", key="motion.amplitude_m",
                                                         values="[0.01]"))
    (root / "bad_point.toml").write_text(STUDY.format(name="bp", extra="", key="simulation.dt_fraction",
                                                      values="[0.1, 5.0]"))
    (root / "bad_metric.toml").write_text(STUDY.format(name="bm", extra='metrics = ["nope"]\n',
                                                       key="motion.amplitude_m", values="[0.01]"))
    (root / "design.toml").write_text(spm_spec("lumped", trials=2))
    (root / "escape_design.toml").write_text(spm_spec("../../user/y", trials=2))
    (root / "bom_case.toml").write_bytes(b"\xef\xbb\xbf" + Path(__file__).parents[2].joinpath(
        "src", "granudamp", "case", "embedded", "floor_tile.toml").read_bytes())
    (root / "garbage.stl").write_bytes(b"\x00" * 80 + (1000).to_bytes(4, "little") + b"\x01" * 30)
    (root / "garbage.obj").write_text("v 0 0 0\nf 1 2 3\n")
    import pandas as pd

    # an apparent-mass map (predict --damper) and base-acceleration PSD tables (predict --psd), good and hostile
    pd.DataFrame([{"frequency_hz": f, "amplitude_m": a, "m_prime_kg": 0.3, "m_second_kg": 0.05}
                  for f in (2.0, 5.0, 10.0) for a in (1e-7, 1e-3, 10.0)]).to_parquet(root / "map.parquet")
    (root / "psd.csv").write_text("frequency_hz,psd_g2_hz\n1,0.01\n20,0.01\n")
    (root / "psd_bad.csv").write_text("frequency_hz,psd_g2_hz\n5,0.01\n2,nan\n")
    t = np.arange(0.0, 0.05, 1e-3)
    rows = [f"{x:.6g},{np.sin(60 * x):.6g}" for x in t]
    rows[7] = f"{t[7]:.6g},nan"
    (root / "motion_nan.csv").write_text("time_s,acc\n" + "\n".join(rows) + "\n")


def opt(name, values):
    return st.tuples(st.just(name), st.sampled_from(values))


def flag(name):
    return st.tuples(st.just(name))


SPM_DESIGN = ["--frequency", "5", "--amplitude", "0.05", "--diameter", "0.01", "--width", "0.05", "--mass", "1",
              "--restitution", "0.2", "--friction", "0.5"]
SPM_OPTS = [opt("--frequency", NUMBERS), opt("--amplitude", NUMBERS), opt("--restitution", NUMBERS),
            opt("--friction", NUMBERS), opt("--out", OUTS), flag("--overwrite"), flag("--json"),
            opt("--model", ["exact", "published", "corrected", "coulomb", "bogus"])]
MAP_OPTS = SPM_OPTS[:-1] + [opt("--nx", ["1", "3", "0", "-2", "3000", "x"]), opt("--ny", ["2", "4", "0", "nan"]),
                            opt("--x", ["amplitude", "frequency", "friction"]), opt("--y", ["amplitude", "frequency"]),
                            flag("--log")]
OPTIONS = {
    "run": ([st.sampled_from(["FT", "RC", "PP", "bom_case.toml", "missing.toml", "user/notes.txt", "user"])],
            [opt("--out", OUTS), opt("--set", CASE_SETS), opt("--set", CASE_SETS), opt("--threads", NUMBERS),
             opt("--checkpoint-every", ["5min", "0s", "-1s", "nan", "x"]), flag("--overwrite"), flag("--strict"),
             flag("--convergence"), opt("--resume", DIRS), flag("--portable"),
             opt("--set", ["motion.type='recorded'", "motion.recorded_csv='motion_nan.csv'", "motion.amplitude_m=",
                           "motion.frequency_hz="])],
            ["--dry-run"]),
    "sweep": ([st.sampled_from(["good_study.toml", "escape_study.toml", "bad_point.toml", "bad_metric.toml",
                                "missing.toml", "user/notes.txt", "ring_friction"])],
              [opt("--out", OUTS), flag("--quick"), opt("--workers", NUMBERS), opt("--only", ["motion.amplitude_m=0.01",
                                                                                            "x=1", "=", "a"]),
               opt("--connect-timeout", NUMBERS)],
              ["--dry-run"]),
    "optimize": ([st.sampled_from(["design.toml", "escape_design.toml", "missing.toml", "user/notes.txt"])],
                 [opt("--out", OUTS), opt("--trials", NUMBERS), opt("--workers", NUMBERS)], ["--dry-run"]),
    "sensitivity": ([st.sampled_from(["design.toml", "escape_design.toml", "missing.toml"])],
                    [opt("--out", OUTS), opt("--samples", NUMBERS + ["1048576"]),
                     opt("--method", ["sobol", "morris", "x"]), flag("--force"), flag("--strict")], ["--dry-run"]),
    "spm": ([], SPM_OPTS, SPM_DESIGN),
    "spm-map": ([], MAP_OPTS, SPM_DESIGN + ["--x-range", "0.01", "0.1", "--y-range", "1", "10", "--nx", "3",
                                            "--ny", "3"]),
    "render": ([st.sampled_from(DIRS)],
               [opt("--width", NUMBERS), opt("--fps", NUMBERS), opt("--vmin", NUMBERS), opt("--vmax", NUMBERS),
                opt("--section-offset", NUMBERS), opt("--slab", NUMBERS + ["all"]), opt("--out", OUTS),
                opt("--every", NUMBERS)], []),
    "report": ([st.sampled_from(DIRS)], [opt("--out", OUTS), flag("--overwrite")], []),
    "plot": ([st.sampled_from(DIRS)], [opt("--metric", ["efficiency", "nope"])], []),
    "compare-spm": ([st.sampled_from(["FT", "missing.toml"])],
                    [opt("--dem", ["missing.npz", "user/notes.txt", "user"]), opt("--out", OUTS),
                     opt("--set", CASE_SETS)], ["--dem", "missing.npz"]),
    "mesh-check": ([st.sampled_from(["garbage.stl", "garbage.obj", "missing.stl", "user/notes.txt", "user"])], [], []),
    # --peers runs the peers' reference cases in granudamp (minutes): only with a harness that is refused
    "validate": ([], [opt("--out", OUTS), opt("--workers", NUMBERS),
                      st.tuples(st.just("--peers"), st.just("--peers-dir"), st.sampled_from(["/nonexistent", "user"])),
                      opt("--peers-dir", DIRS), opt("--peers-results", DIRS),
                      flag("--overwrite"), flag("--json"), flag("--no-report")], ["--quick"]),
    "cases": ([], [], []),
    "predict": ([st.sampled_from(["shaft_rig", "pipe_cantilever", "floor_tile", "missing.toml", "user/notes.txt"])],
                [opt("--damper", ["map.parquet", "user/notes.txt", "missing.parquet", "user"]),
                 opt("--band", ["3,9", "9,3", "1,100", "nan,5", "x"]), opt("--steps", NUMBERS),
                 opt("--psd", ["psd.csv", "psd_bad.csv", "user/notes.txt", "missing.csv"]), opt("--out", OUTS),
                 opt("--set", CASE_SETS), flag("--no-plots"), flag("--no-report")],
                ["--damper", "map.parquet"]),
}


@st.composite
def command_line(draw):
    name = draw(st.sampled_from(sorted(OPTIONS)))
    positional, options, fixed = OPTIONS[name]
    argv = [name, *[draw(p) for p in positional]]
    chosen = draw(st.lists(st.sampled_from(range(len(options))), max_size=4)) if options else []
    for i in chosen:
        argv += list(draw(options[i]))
    return argv + list(fixed)


def _outs(argv, root: Path) -> list[Path]:
    """The output locations a command line names (``--out``)."""
    return [(root / argv[i + 1]).resolve() for i, a in enumerate(argv[:-1]) if a == "--out"]


def _replaceable(argv, root: Path) -> list[Path]:
    """What ``--overwrite`` lets the command replace: its ``--out``, and report's ``DIR/report.html``."""
    if "--overwrite" not in argv:
        return []
    extra = [(root / argv[1] / "report.html").resolve()] if argv[0] == "report" else []
    return _outs(argv, root) + extra


def _under(path: Path, places: list[Path]) -> bool:
    path = path.resolve()
    return any(path == p or p in path.parents for p in places)


def _tiny_suite(**kw):
    from granudamp.verify.checks import Check, Problem

    x = np.linspace(0.0, 1.0, 5)
    return [Problem("exact", "An exact answer", [Check("exact", "x", 1.0, 1.0, 0.01)], [("x", x, x, "k-")])]


@pytest.fixture
def sandbox(tmp_path_factory, monkeypatch):
    from granudamp.verify import suite

    monkeypatch.setattr(suite, "suite", _tiny_suite)
    return tmp_path_factory


EXAMPLES = int(os.environ.get("GRANUDAMP_FUZZ_EXAMPLES", "150"))


@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(argv=command_line())
def test_any_command_line_keeps_the_promises(sandbox, capsys, argv):
    root = sandbox.mktemp("cmd")
    _sandbox(root)
    before = _files(root)
    children = set(multiprocessing.active_children())
    cwd = os.getcwd()
    os.chdir(root)
    try:
        try:
            rc = main(list(argv))
        except SystemExit as exc:    # argparse: a bad option (exit 2) or --help (0)
            rc = exc.code
    finally:
        os.chdir(cwd)
    cap = capsys.readouterr()
    event(f"{argv[0]}: exit {rc}")     # --hypothesis-show-statistics: what the examples reached
    assert rc in (0, 2, 3, 130), (argv, rc, cap.err)
    lines = cap.err.strip().splitlines()
    assert len(lines) <= 3 and "Traceback" not in cap.err, (argv, cap.err)
    after = _files(root)
    replaceable = _replaceable(argv, root)
    changed = [f for f, h in before.items() if after.get(f) != h and not _under(root / f, replaceable)]
    assert not changed, (argv, changed)
    stray = [f for f in set(after) - set(before)
             if not f.startswith(OUTPUT_ROOTS) and not _under(root / f, _outs(argv, root))]
    assert not stray, (argv, stray)
    assert set(multiprocessing.active_children()) <= children, argv


def test_the_command_fuzzer_reaches_success_and_refusal(sandbox, tmp_path, capsys, monkeypatch):
    # the properties above are not vacuous: a good command passes, a hostile one is refused
    _sandbox(tmp_path)
    monkeypatch.chdir(tmp_path)
    assert main(["spm", *SPM_DESIGN, "--out", "out/a"]) == 0
    assert (tmp_path / "out" / "a" / "spm.json").is_file()
    assert main(["sweep", "escape_study.toml", "--dry-run"]) == 2
    assert main(["run", "FT", "--dry-run", "--out", "user"]) == 2
    assert main(["validate", "--quick", "--out", "out/v", "--no-report"]) == 0
    assert main(["predict", "shaft_rig", "--damper", "map.parquet", "--band", "3,9", "--steps", "20",
                 "--psd", "psd.csv", "--out", "out/p"]) == 0
    assert main(["predict", "shaft_rig", "--damper", "user/notes.txt", "--out", "out/q"]) == 2
    err = capsys.readouterr().err
    assert "name: '../../user/x' cannot name an output folder" in err and "--out: user holds files" in err, err
