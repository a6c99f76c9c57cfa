"""The directions of report Figs. 57 and 58 in a Model III sweep over seeds (studies/trends.py):
for each scene the sweep varies (e.g. stages/trend-lwd.sweep.toml's four sizes) and each held
value of the other figure's key, Delta at the report's larger end minus the other, paired by
seed, and whether it stands out of the seeds' scatter; then, per scene, whether both directions
hold everywhere.

    python benchmarks/trends.py runs/trend-lwd
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from granlab.studies.trends import sweep_trends


def short(pairs) -> str:
    return ", ".join(f"{k.split('.')[-1]} {v:g}" if isinstance(v, float) else f"{k.split('.')[-1]} {v}"
                     for k, v in pairs if not (isinstance(v, float) and math.isnan(v))) or "-"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path, help="a sweep directory (granlab sweep --out)")
    ap.add_argument("--result", default="delta_um", help="the results.csv column (default delta_um)")
    a = ap.parse_args()
    found = sweep_trends(a.sweep, a.result)
    if not found:
        raise SystemExit(f"{a.sweep}: no direction to show: the sweep must vary numerics.seed and "
                         f"moisture.tau_kpa or moisture.friction_fines, with complete members at both ends")
    scenes = list(dict.fromkeys(t.scene for t in found))
    found.sort(key=lambda t: scenes.index(t.scene))
    print(f"{a.sweep}: {a.result} at the report's larger end minus the other, paired by seed")
    print(f"{'scene':<40} {'figure':<8} {'held':<20} {'larger end':>22} {'other end':>22}  difference")
    for t in found:
        print(f"{short(t.scene)[:40]:<40} {t.direction.figure:<8} {short(t.at):<20} {t.larger.text():>22} "
              f"{t.smaller.text():>22}  {t.text()}")
    for scene in scenes:
        mine = [t for t in found if t.scene == scene]
        verdicts = []
        for figure in dict.fromkeys(t.direction.figure for t in mine):
            rows = [t for t in mine if t.direction.figure == figure]
            verdicts.append(f"{figure} {sum(t.holds for t in rows)} of {len(rows)}")
        print(f"{short(scene)}: the report's direction beyond the scatter: {'; '.join(verdicts)}")


if __name__ == "__main__":
    main()
