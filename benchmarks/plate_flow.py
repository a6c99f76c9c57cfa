"""Where the plate's set goes, for LWD runs and their copies (granlab.physics.plate_flow): the
plate's set over the load, the cylinder it swept, the solid pushed out from under it and its
share of the swept volume, and each zone's mean displacement (under the plate or beside it, by
depth below the plate's base).

    python benchmarks/plate_flow.py RUN [RUN ...]     (each RUN's replicas/r*/ as well)

(docs/results.md quotes its output; `granlab report RUN` shows the same table.)
"""

from __future__ import annotations

import argparse
from pathlib import Path

from granlab.studies.flow import load_flow, summary_line, zone_rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", type=Path, nargs="+")
    for run in ap.parse_args().runs:
        for one in [run, *sorted((run / "replicas").glob("r*"))]:
            flow = load_flow(one)
            if flow is None:
                continue
            print(f"{one}: {summary_line(flow)}")
            for side, depth, n, dz, dr in zone_rows(flow):
                print(f"  {side:6s} {depth:>7s} cm below the plate's base: {n:5d} particles, "
                      f"mean dz {dz:+7.2f} mm, dr {dr:+6.2f} mm")


if __name__ == "__main__":
    main()
