"""How long `granudamp predict` takes once the map exists: a 200-frequency FRF and a random response.

Issue 27's targets: the frequency response of 200 frequencies in under 1 s, the random-vibration
response in under 5 s.  This times the documented command of docs/coupling.md (the SDOF box
with its stored 80-sphere map, docs/data/harmonic_check/sdof_box/map_80.parquet, and the flat
PSD of docs/examples/psd_flat.csv) at ``--steps`` frequencies, ``--repeat`` times in one
process, and prints each solve's time as ``predict.json`` records it (``solve_s``: the harmonic
balance and the equivalent linearisation alone, not reading the map or drawing), with the
machine's load.  Run by hand; never in the tests.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[1]
CHECK = HERE / "benchmarks" / "harmonic_check" / "sdof_box.toml"
MAP = HERE / "docs" / "data" / "harmonic_check" / "sdof_box" / "map_80.parquet"
PSD = HERE / "docs" / "examples" / "psd_flat.csv"
#: issue 27's targets, s
FRF_TARGET_S, RANDOM_TARGET_S = 1.0, 5.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=200, help="frequencies of the FRF")
    ap.add_argument("--repeat", type=int, default=3, help="times to run it (the first includes the imports)")
    a = ap.parse_args()

    from granudamp.cli import main as cli

    print(f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, load average "
          f"{' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    with tempfile.TemporaryDirectory(prefix="granudamp-bench-predict-") as tmp:
        for k in range(a.repeat):
            out = Path(tmp) / f"p{k}"
            rc = cli(["predict", str(CHECK), "--set", "filling.count=80", "--set", "load.amplitude=1.5",
                      "--damper", str(MAP), "--band", "22,27", "--steps", str(a.steps), "--psd", str(PSD),
                      "--out", str(out), "--no-report"])
            if rc != 0:
                return rc
            d = json.loads((out / "predict.json").read_text())
            frf, rnd = d["solve_s"], d["random"]["solve_s"]
            print(f"run {k + 1}: FRF of {len(d['frequency_hz'])} frequencies {frf:.3f} s "
                  f"({frf / FRF_TARGET_S:.2f} of the {FRF_TARGET_S:g} s target); random response {rnd:.3f} s "
                  f"({rnd / RANDOM_TARGET_S:.2f} of the {RANDOM_TARGET_S:g} s target, "
                  f"{d['random']['iterations']} iterations)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
