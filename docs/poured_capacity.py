"""Pour each seed cavity full and store the capacities in docs/data/poured_capacity.json.

``python3 docs/poured_capacity.py [CODE or LABEL ...]`` pours "as many as fit" of each
embedded case's sphere size into its cavities (``filling.layout = "poured"``,
``filling.fill_rate = 1``; :mod:`granudamp.filling.poured`) and records the
count and fill ratio; capacities already in the user cache are read back.
``docs/make_docs.py`` builds the table of docs/case-file.md from the file.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

DATA = Path(__file__).resolve().parent / "data" / "poured_capacity.json"
#: (label, embedded case, extra overrides): the seeds' cavities.
CAVITIES = [
    ("FT box, R 10 mm", "FT", []),
    ("RC ring, R 20 mm", "RC", []),
    ("SH shaft cylinder, R 5 mm", "SH", []),
    ("SH shaft cylinder L 25 mm, R 5 mm", "SH", ["container.length_m=0.025"]),
    ("AP clamp, 3 mm spheres", "AP", ["particles.radius_m=0.0015"]),
    ("AP clamp, 2 mm spheres", "AP", ["particles.radius_m=0.001"]),
    ("PP clamp, 2 mm spheres", "PP", []),
]
AMOUNT = ["filling.count=", "filling.fill_ratio=", "filling.mass_ratio=", "filling.system_mass_kg=",
          "filling.full_count=", "filling.fill_rate=1.0", 'filling.layout="poured"']


def main(argv=None) -> int:
    import granudamp
    from granudamp.case.build import build

    want = set(argv if argv is not None else sys.argv[1:])
    out = json.loads(DATA.read_text()) if DATA.exists() else {}
    for label, code, extra in CAVITIES:
        if want and code not in want and label not in want:
            continue
        t0 = time.perf_counter()
        b = build(granudamp.load_case(code, AMOUNT + extra))
        info = b.filling_info
        out[label] = {"case": code, "overrides": extra, "radius_m": float(b.model.radius_m[0]),
                      "capacity": info["poured_capacity"], "per_cavity": info["poured_capacity_per_cavity"],
                      "fill_ratio": round(info["poured_capacity_fill_ratio"], 4),
                      "particle_mass_kg": round(float(b.model.mass_kg.sum()), 4),
                      "wall_s": round(time.perf_counter() - t0, 1)}
        print(label, out[label], flush=True)
        DATA.write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
