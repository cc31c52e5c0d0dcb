"""Every command of the README and docs/*.md (their ```sh blocks) is parsed and run, in order, as written.

Each page's commands run one after the other in a fresh temporary folder (never
the checkout), so a command that reads a folder (``report``, ``render``,
``plot``) fails when the commands before it do not write that folder, and a
path a comment promises (``# runs/floor_tile/report.html``) must exist after
the command.  Every command line is parsed by the real argument parser; the
optional groups of a synopsis (``[--model exact|published]``) are parsed with
each alternative.  The cheap commands run as written.  The long ones run in a
reduced form, each marked in ``REDUCED`` below with its reason: CI is a
2-core machine and the whole suite must stay under 10 minutes, so this test
budgets about a minute in all.  None of the docs' commands may print a
warning.

The placeholders of the docs (``my_damper.toml``, ``my_design.toml``,
``my_study.toml``) are small files written into the temporary folder;
files of the checkout the docs name (``docs/examples/...``) are read from it.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import shlex
import sys
import time
from pathlib import Path

import numba
import numpy as np
import pytest

import granudamp.cli as cli
from granudamp.case.load import embedded_cases
from granudamp.studies import embedded_studies, load_study
from support import SHORT_RUN, spm_spec

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))

#: How the long commands are reduced, and why (every other command runs as written).
REDUCED = {
    "run": "--set of SHORT_RUN appended (one counted cycle at 20 Hz, 20 ms of settling; 2 snapshots a cycle where "
           "snapshots are asked for); a coupled case runs 20 ms of its structure's time: the docs' runs take 30 s to "
           "minutes each",
    "compare-spm": "the same SHORT_RUN overrides for its DEM run",
    "characterize": "the SHORT_RUN overrides with 8 spheres, 2 seeds, one amplitude and frequency of the docs' "
                    "grid, 2 counted cycles, in this process: the docs' map is 18 points of seconds each",
    "soften": "the SHORT_RUN overrides with 8 spheres, scales 1 and 0.1, 2 seeds, 3 counted cycles (a matched start "
              "needs 3), in this process (--workers 0): "
              "the docs' check is 12 runs of seconds to minutes each",
    "sweep": "an embedded study runs one point of its grid (--only, the fastest), in this process "
             "(--workers 0); a rerun of it, or a sweep on a scheduler (none in CI), is --dry-run",
    "sweep-file": "--workers N becomes --workers 0 (no worker processes to start for a two-point study)",
    "optimize": "a DEM design spec of the checkout (docs/examples/, coupled runs of minutes) is --dry-run: "
                "the spec, its bounds and the results folder are checked, nothing runs",
    "sensitivity": "as optimize; and Sobol with N = 16, not 256 (768 stored runs of 20 ms each): the warning "
                   "that N is too small is then expected, and checked",
    "render": "--every 99: the first and last snapshots, not every frame",
    "spm-map": "--nx 8 --ny 8 instead of 100 x 100",
    "validate": "the suite is replaced by one exact check (granudamp.verify.suite.suite stubbed): the command, "
                "its output folder and its report are the real ones; tests/verify/test_validate.py runs the "
                "suite itself",
    "python3 SCRIPT": "parsed only, by the script's own argument parser (benchmarks of minutes, figures of the "
                      "docs written into the checkout)",
    "pip install": "not run: the extra it names must exist in pyproject.toml",
    "pytest": "not run: it is this suite",
    "apt-get": "not run: a system package",
}

MY_STUDY = """
name = "my_study"
base = "floor_tile"
metrics = ["efficiency", "energy_per_cycle_J"]
[set]
"motion.frequency_hz" = 10.0
"simulation.counted_cycles" = 1
"simulation.samples_per_cycle" = 40
"filling.settle_max_s" = 0.02
"filling.settle_min_s" = 0.0
"filling.count" = 25
"filling.grid_counts" = [25, 1, 1]
[[axes]]
key = "motion.amplitude_m"
values = [0.01, 0.02]
"""

def placeholders(folder: Path) -> None:
    """The files the docs' examples name, written into ``folder``."""
    ft = embedded_cases()["floor_tile"].read_text()
    (folder / "my_damper.toml").write_text(re.sub(r'(?m)^code = .*\n', "", ft.replace(
        'name = "floor_tile"', 'name = "my_damper"')))
    (folder / "my_design.toml").write_text(spm_spec("my_design"))   # the README's Sobol analysis: 768 solves
    (folder / "my_study.toml").write_text(MY_STUDY)


# --- reading the pages -------------------------------------------------------------------------

def _split_comment(line: str) -> tuple[str, str]:
    """``command  # comment`` -> (command, comment): the first ``#`` after a blank, outside quotes."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or line[i - 1].isspace()):
            return line[:i].rstrip(), line[i + 1:].strip()
    return line.rstrip(), ""


def page_commands(page: Path) -> list[tuple[int, str, str]]:
    """``(line number, command, comment)`` of every command in the page's ```sh blocks."""
    out, lang, pending = [], None, None
    for n, line in enumerate(page.read_text().splitlines(), 1):
        if line.startswith("```"):
            lang = line[3:].strip() if lang is None else None
            continue
        if lang != "sh" or not line.strip():
            continue
        text, comment = _split_comment(line)
        if pending is not None:
            start, prev, prev_comment = pending
            text, comment = prev + " " + text.strip(), " ".join(c for c in (prev_comment, comment) if c)
        else:
            start = n
        if text.endswith("\\"):
            pending = (start, text[:-1].rstrip(), comment)
            continue
        pending = None
        out.append((start, text, comment))
    return out


def test_the_pages_have_commands_and_the_reader_finds_them():
    found = {p.name: page_commands(p) for p in PAGES}
    assert len(found["README.md"]) >= 14
    spm = [c for _, c, _ in found["analytic.md"] if c.startswith("granudamp spm ")]
    assert spm and "--restitution 0.2" in spm[0] and spm[0].endswith("[--json]")   # a continued line, joined
    comments = {c: m for _, c, m in found["README.md"]}
    assert comments["granudamp run RC --threads 2"].startswith("an embedded case")     # the comment, apart


# --- running them ------------------------------------------------------------------------------

def _groups(tokens: list[str]) -> tuple[list[str], list[list[str]]]:
    """The tokens outside ``[...]`` and each bracketed optional group."""
    base, groups, cur = [], [], None
    for t in tokens:
        if cur is None and t.startswith("["):
            cur, t = [], t[1:]
        if cur is None:
            base.append(t)
            continue
        end = t.endswith("]")
        cur.append(t[:-1] if end else t)
        if end:
            groups.append([x for x in cur if x])
            cur = None
    assert cur is None, f"unclosed [ in {tokens}"
    return base, groups


def _alternatives(group: list[str]) -> list[list[str]]:
    """``--model a|b`` -> [[--model, a], [--model, b]]; metavars (N, DIR, FILE) get a value."""
    fill = {"N": "1", "DIR": "alt_dir", "FILE": "alt.html"}
    choices = [[]]
    for t in group:
        opts = t.split("|") if "|" in t and not t.startswith("--") else [fill.get(t, t)]
        choices = [c + [o] for c in choices for o in opts]
    return choices


def _parse(argv: list[str]) -> argparse.Namespace:
    try:
        return cli.parser().parse_args(argv)
    except SystemExit as exc:
        raise AssertionError(f"granudamp {' '.join(argv)}: the parser refuses it (exit {exc.code})") from None


def _coupled(case: str | None) -> bool:
    """Whether a case (embedded name or file) carries a structure (no case, as with ``run --resume``: no)."""
    from granudamp.case.load import load_case
    from granudamp.core.errors import CaseError

    if not case:
        return False
    try:
        return load_case(case if "/" not in case or not (ROOT / case).is_file() else str(ROOT / case)).structure \
            is not None
    except CaseError:
        return False


def _option(argv: list[str], name: str) -> str | None:
    return argv[argv.index(name) + 1] if name in argv else None


def _one_point(name: str, quick: bool) -> list[str]:
    """``--only`` arguments that select the cheapest point of an embedded study (the planner's estimate)."""
    from granudamp.studies.design import point_cpu_s

    point = min(load_study(name, quick=quick).points(), key=point_cpu_s)
    return [x for k, v in point["params"].items() for x in ("--only", f"{k}={v}")]


class Runner:
    """Runs one page's commands in order in ``folder``, remembering what ran before."""

    def __init__(self, folder: Path, capsys, monkeypatch):
        self.folder, self.capsys, self.monkeypatch = folder, capsys, monkeypatch
        self.swept: set[tuple] = set()
        self.times: list[str] = []     # each command's wall time (pytest -s shows them)

    def granudamp(self, tokens: list[str], where: str) -> str:
        base, groups = _groups(tokens)
        for i, t in enumerate(base):       # a file of the checkout the docs name: read from there
            if "/" in t and not t.startswith("-") and not (self.folder / t).exists() and (ROOT / t).is_file():
                base[i] = str(ROOT / t)
        args = _parse(base)
        for g in groups:
            for alt in _alternatives(g):
                _parse(base + alt)
        if "DIR" in base:     # `granudamp report DIR`: each folder the page's commands wrote a report into
            dirs = sorted({str(p.parent.relative_to(self.folder)) for p in self.folder.glob("**/report.html")})
            assert dirs, f"{where}: no folder for DIR"
            return "".join(self.granudamp([d if t == "DIR" else t for t in tokens], where) for d in dirs)
        argv = self.reduce(args, list(base))
        with self.stubs(args):
            rc = cli.main(argv)
        cap = self.capsys.readouterr()
        assert rc == 0, f"{where}: granudamp {' '.join(argv)}: exit {rc}\n{cap.err}"
        warnings = [ln for ln in cap.err.splitlines() if "warning" in ln.lower()]
        if args.command == "sensitivity" and argv != base:     # the reduced sample size
            assert any("are too few for sobol indices" in w for w in warnings), cap.err
            warnings = [w for w in warnings if "--samples" not in w and "Sobol indices" not in w]
        assert not warnings, f"{where}: granudamp {' '.join(argv)} warns: {warnings}"
        return cap.out + cap.err

    def reduce(self, args, argv: list[str]) -> list[str]:
        """The command in the form this test runs (``REDUCED``)."""
        cmd = args.command
        if cmd == "run" and _coupled(args.case):
            # a coupled case has no motion to shorten: 20 ms of its structure's time, 20 ms of settling
            argv += [x for s in ("structure.duration_s=0.02", "structure.window_s=0.01", "filling.settle_max_s=0.02",
                                 "filling.settle_min_s=0") for x in ("--set", s)]
        elif cmd in ("run", "compare-spm"):
            sets = list(SHORT_RUN)
            if any(s.startswith("output.snapshots_per_cycle=") for s in args.overrides):
                sets.append("output.snapshots_per_cycle=2")
            argv += [x for s in sets for x in ("--set", s)]
        elif cmd == "sweep" and not args.list and not args.dry_run:
            embedded = args.study in embedded_studies()
            if args.scheduler:
                argv.append("--dry-run")
            elif embedded:
                key = (args.study, args.quick, str(args.out))
                argv += ["--dry-run"] if key in self.swept else _one_point(args.study, args.quick) + ["--workers", "0"]
                self.swept.add(key)
            if args.workers:
                i = argv.index("--workers")
                argv[i + 1] = "0"
        elif cmd in ("optimize", "sensitivity") and Path(args.spec).is_absolute() and str(ROOT) in args.spec:
            argv.append("--dry-run")
        elif cmd == "sensitivity" and (args.method or "sobol") == "sobol":
            argv += ["--samples", "16"]
        elif cmd == "characterize":
            sets = [s for s in SHORT_RUN if not s.startswith(("motion.", "simulation.counted"))] + ["filling.count=8"]
            argv += [x for s in sets for x in ("--set", s)] + [
                "--amplitudes", str(args.amplitudes[0]), "--frequencies", str(args.frequencies[-1]), "--seeds", "2",
                "--cycles", "2", "--workers", "0"]
        elif cmd == "soften":
            sets = list(SHORT_RUN) + ["filling.count=8"]
            argv += [x for s in sets for x in ("--set", s)] + ["--scales", "1,0.1", "--seeds", "2", "--cycles", "3",
                                                              "--workers", "0"]
        elif cmd == "render":
            argv += ["--every", "99"]
        elif cmd == "spm-map":
            argv += ["--nx", "8", "--ny", "8"]
        return argv

    @contextlib.contextmanager
    def stubs(self, args):
        if args.command != "validate":
            yield
            return
        from granudamp.verify import suite
        from granudamp.verify.checks import Check, Problem

        x = np.linspace(0.0, 1.0, 5)
        tiny = [Problem("exact", "An exact answer", [Check("exact", "x", 1.0, 1.0, 0.01)], [("x", x, x, "k-")])]
        with self.monkeypatch.context() as m:
            m.setattr(suite, "suite", lambda **kw: tiny)
            yield

    def script(self, tokens: list[str], where: str) -> None:
        """``python3 SCRIPT ARGS``: the script exists and its parser takes ARGS (nothing runs)."""
        path = ROOT / tokens[1]
        assert path.is_file(), f"{where}: {tokens[1]} is not a file of the checkout"
        base, groups = _groups(tokens[2:])
        source = path.read_text()
        if "argparse" not in source:      # a script that reads sys.argv itself: it must name each option
            for t in base + [t for g in groups for t in g]:
                assert t in source, f"{where}: {tokens[1]} knows no {t}"
            return
        import importlib.util

        class Parsed(Exception):
            pass

        def parse_args(parser, argv=None, namespace=None):
            raise Parsed(argparse.ArgumentParser.parse_known_args(parser, argv, namespace))

        spec = importlib.util.spec_from_file_location(f"_docs_{path.stem}", path)
        mod = importlib.util.module_from_spec(spec)
        saved = dict(os.environ)      # a benchmark pins its threads (NUMBA_NUM_THREADS=1) when imported
        try:
            spec.loader.exec_module(mod)
            for argv in [base] + [base + alt for g in groups for alt in _alternatives(g)]:
                with self.monkeypatch.context() as m:
                    m.setattr(argparse.ArgumentParser, "parse_args", parse_args)
                    with pytest.raises(Parsed) as got:
                        mod.main(argv)
                ns, extra = got.value.args[0]
                assert not extra, f"{where}: {tokens[1]} does not know {extra}"
        finally:
            os.environ.clear()
            os.environ.update(saved)
            numba.core.config.reload_config()

    def line(self, text: str, comment: str, where: str) -> None:
        t0 = time.perf_counter()
        self.line_(text, comment, where)
        self.times.append(f"{time.perf_counter() - t0:6.1f} s  {where}: {text}")

    def line_(self, text: str, comment: str, where: str) -> None:
        for part in text.split("&&"):
            tokens = shlex.split(part)
            if tokens[:1] == ["nice"]:
                tokens = tokens[3:] if tokens[1] == "-n" else tokens[1:]
            if tokens[:3] == ["python3", "-m", "granudamp"]:
                tokens = ["granudamp"] + tokens[3:]
            if tokens[0] == "granudamp":
                self.granudamp(tokens[1:], where)
            elif tokens[:4] == ["python3", "-m", "pip", "install"]:
                extra = re.fullmatch(r"\.(?:\[(\w+)\])?", tokens[-1])
                assert tokens[-2] == "-e" and extra, f"{where}: {part}"
                if extra.group(1):
                    assert f"\n{extra.group(1)} = [" in (ROOT / "pyproject.toml").read_text()
            elif tokens[:3] == ["python3", "-m", "pytest"]:
                assert (ROOT / "tests").is_dir()
            elif tokens[0] == "python3" and tokens[1].endswith(".py"):
                self.script(tokens, where)
            elif tokens[:2] == ["apt-get", "install"]:
                pass
            else:
                raise AssertionError(f"{where}: no rule for {part!r}: add one to tests/test_docs_commands.py")
        # a folder or file the comment promises (runs/..., studies/..., validation/...) is there now
        for claim in re.findall(r"\b(?:runs|studies|validation|optimize|sensitivity)/[\w.*/-]+", comment):
            assert list(self.folder.glob(claim.rstrip("/."))), f"{where}: the comment promises {claim}; not written"


@pytest.fixture
def threads_kept():
    """``granudamp run --threads`` sets this process's threads: put them back for the tests that follow."""
    import numba

    from granudamp.sim import threads

    before = numba.get_num_threads(), threads.threads()
    yield
    threads.set_threads(before[1])
    numba.set_num_threads(before[0])


@pytest.mark.parametrize("page", [p for p in PAGES if page_commands(p)], ids=lambda p: p.name)
def test_every_command_of_the_page_runs_as_documented(page, tmp_path, capsys, monkeypatch, threads_kept):
    monkeypatch.chdir(tmp_path)
    placeholders(tmp_path)
    runner = Runner(tmp_path, capsys, monkeypatch)
    for n, text, comment in page_commands(page):
        runner.line(text, comment, f"{page.relative_to(ROOT)}:{n}")
    with capsys.disabled():
        print("\n" + "\n".join(runner.times))


def test_a_wrong_folder_in_the_docs_fails(tmp_path, capsys, monkeypatch):
    # the README's old line: `--quick` writes studies/ring_friction_quick, nothing writes studies/ring_friction
    monkeypatch.chdir(tmp_path)
    runner = Runner(tmp_path, capsys, monkeypatch)
    with pytest.raises(AssertionError, match="exit 2"):
        runner.line("granudamp report studies/ring_friction", "", "README.md")
    with pytest.raises(AssertionError, match="the comment promises"):
        runner.line("granudamp cases", "writes runs/nothing/report.html", "README.md")
    with pytest.raises(AssertionError, match="the parser refuses it"):
        runner.line("granudamp spm --frequency 1 ...", "", "README.md")
    assert sys.modules.get("granudamp.cli") is cli
