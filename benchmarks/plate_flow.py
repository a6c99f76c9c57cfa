"""Where the plate's set goes, for LWD runs and their copies (granlab.physics.plate_flow): the
plate's set over the load, the cylinder it swept, the solid pushed out from under it and its
share of the swept volume, and each zone's mean displacement (under the plate or beside it, by
depth below the plate's base).

    python benchmarks/plate_flow.py RUN [RUN ...]     (each RUN's replicas/r*/ as well)
    python benchmarks/plate_flow.py --pulses RUN      (after each pulse of the run's own load)

(docs/results.md quotes its output; `granlab report RUN` shows the same table.)
"""

from __future__ import annotations

import argparse
from pathlib import Path

from granlab.studies.flow import load_flow, pulse_flows, summary_line, zone_rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", type=Path, nargs="+")
    ap.add_argument("--pulses", action="store_true", help="the flow after each pulse (LAMMPS writes each "
                    "impact restart's particles out; about a second a pulse on the paper bed)")
    args = ap.parse_args()
    for run in args.runs:
        if args.pulses:
            for flow in pulse_flows(run):
                top = {(side, depth): dz for side, depth, _, dz, _ in zone_rows(flow)}
                print(f"{run} after pulse {flow.pulses}: {summary_line(flow)}; top 5 cm beside the plate "
                      f"dz {top[('beside', '0-5')]:+.2f} mm")
            continue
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
