"""Model III on one bed: the same dry-compacted demo LWD bed with its placed plate is
loaded with the suction switched on for the load stage only, for several tau, with the memo's
Coulomb limit (net normal force) and with friction blind to the moisture ('coulomb elastic').
Separates what the moisture does to the contacts under the plate from what it does to the
compaction. Prints the peak deflection per impact and Delta.

    python experiments/moisture_same_bed.py --parent runs/demo --run /tmp/same-bed
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from granlab.physics import analysis
from granlab.outputs import tables as outputs
from granlab.config.chain import as_dict, with_overrides
from granlab.run.runs import resolve_config
from hill_vs_granular import run

VARIANTS = (("tau 250 kPa, memo limit", 250.0, ""), ("tau 27.5 kPa, memo limit", 27.5, ""),
            ("tau 250 kPa, friction blind to moisture", 250.0, "elastic"),
            ("tau 27.5 kPa, friction blind to moisture", 27.5, "elastic"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parent", type=Path, required=True, help="a dry LWD run with lwd-plate complete")
    ap.add_argument("--run", type=Path, required=True)
    ap.add_argument("--friction", type=float, default=0.4)
    a = ap.parse_args()
    cfg = resolve_config(a.parent, "lwd", None, (), ())
    a.run.mkdir(parents=True, exist_ok=True)
    for stage in ("lwd-drop", "lwd-plate"):
        shutil.copytree(a.parent / stage, a.run / stage, dirs_exist_ok=True)
    for name, tau, coulomb in VARIANTS:
        data = as_dict(cfg)
        data["moisture"] = dict(data["moisture"], model="hybrid", tau_kpa=tau, friction_fines=a.friction)
        work = run(a.run, name.replace(" ", "_").replace(",", ""), "lwd-load", with_overrides("lwd", data)[0],
                   coulomb=coulomb)
        history = outputs.parse_history(work, "lwd")
        peaks = analysis.peak_deflections_um(history, list(range(1, cfg.load.impacts + 1)))
        print(f"{name:42s} {' '.join(f'{p:6.1f}' for p in peaks)}  Delta {analysis.delta_um(peaks, 3):6.2f}",
              flush=True)


if __name__ == "__main__":
    main()
