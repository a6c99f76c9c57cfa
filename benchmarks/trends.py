"""The directions of report Figs. 57 and 58 in a Model III sweep over seeds (studies/trends.py):
for each scene the sweep varies (e.g. stages/trend-lwd.sweep.toml's four sizes) and each held
value of the other figure's key, Delta at the report's larger end minus the other, paired by
seed, and whether it stands out of the seeds' scatter; then, per scene, at how many held values
each direction holds.

    python benchmarks/trends.py runs/trend-lwd
"""

from __future__ import annotations

import argparse
from pathlib import Path

from granlab.studies.trends import HEAD, rows, sweep_trends, verdicts

WIDTHS = (40, 8, 20, 22, 22, 0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path, help="a sweep directory (granlab sweep --out)")
    ap.add_argument("--result", default="delta_um", help="the results.csv column (default delta_um)")
    a = ap.parse_args()
    found = sweep_trends(a.sweep, a.result)
    if not found:
        raise SystemExit(f"{a.sweep}: no direction to show: the sweep must vary numerics.seed and "
                         f"moisture.tau_kpa or moisture.friction_fines, with complete members at both ends")
    print(f"{a.sweep}: {a.result} at the report's larger end minus the other, paired by seed")
    for row in [HEAD, *rows(found)]:
        print("  ".join(f"{c[:w]:<{w}}" if w else c for c, w in zip(row, WIDTHS)))
    print("\n".join(verdicts(found)))


if __name__ == "__main__":
    main()
