"""Model I's bridge volume, critical half separation and peak force on a dropped bed, each way of
sharing the water, next to the report's 8 % example (App. C, Figs. 106 and 127: Scr 1.064675 mm,
Fmax 0.225111633 N for the paper mixture at 8 % gravimetric moisture).

    python experiments/model_one_example.py --bed runs/paper-chain/lwd-drop/bed.dump [--moisture 0.05 0.08]

The bed is any stage's bed.dump (id radius x y z; the LWD drop's is what Model I reads). Prints,
per count (moisture.bridge_count) and moisture: near pairs holding a bridge, bridges per particle
(2 pairs / particles, as a coordination number), shares of the water,
V, Scr, Fmax at the volume-averaged radius (gamma 7.56 N/m, report eq. 13), and Scr and Fmax
relative to the report's example.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from granlab.physics.moisture import BRIDGE_ENDS, bed_pair_gaps, model_one
from granlab.chain.model import read_bed

REPORT_8PCT = {"scr_m": 1.064675e-3, "fmax_n": 0.225111633}   # report App. C, Fig. 106
GAMMA_STAR = 7.56                                              # N/m, report eq. 13


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bed", type=Path, required=True, help="a stage's bed.dump")
    ap.add_argument("--moisture", type=float, nargs="+", default=[0.05, 0.08], help="gravimetric, fractions")
    ap.add_argument("--density", type=float, default=2650.0, help="particle density, kg/m3")
    a = ap.parse_args()
    radii, position = read_bed(a.bed)
    gaps = bed_pair_gaps(radii, position, 2.0 * float(radii.max()))
    print(f"{a.bed}: {len(radii)} particles; report's 8 %: Scr {REPORT_8PCT['scr_m'] * 1e3:.4f} mm, "
          f"Fmax {REPORT_8PCT['fmax_n']:.4f} N")
    print(f"{'count':6s} {'w_g':>5s} {'bridges':>8s} {'per particle':>12s} {'shares':>7s} {'V (m3)':>10s} {'Scr (mm)':>9s} "
          f"{'Fmax (N)':>9s} {'Scr/report':>11s} {'Fmax/report':>12s}")
    for count, shares in BRIDGE_ENDS.items():
        for wg in a.moisture:
            b = model_one(wg, radii, gaps, GAMMA_STAR, a.density, count=count)
            line = (f"{count:6s} {wg:5.3f} {b.bridges:8d} {2 * b.bridges / len(radii):12.2f} {shares * b.bridges:7d} {b.volume_m3:10.4g} "
                    f"{b.scr_m * 1e3:9.4f} {b.fmax_n:9.4f}")
            if abs(wg - 0.08) < 1e-12:
                line += f" {b.scr_m / REPORT_8PCT['scr_m']:11.3f} {b.fmax_n / REPORT_8PCT['fmax_n']:12.3f}"
            print(line)


if __name__ == "__main__":
    main()
