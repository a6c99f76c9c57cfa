"""Model III, suction swapped after the compaction (report Fig. 57): a moist LWD run's
compacted bed gets its plate and its load at another tau. Separates the suction a bed was made
with from the suction it is tested at. Prints, per member run, the peaks and Delta at the new tau
beside the member's own.

The chain refuses a plate on a bed compacted with other moisture inputs (that is its safety
rule); this script copies the member's drop and compaction into a new run directory and records
the compaction there as made at the new tau, so that the chain accepts it. The restart itself is
untouched (its checksum is still checked).

    python experiments/moisture_swap.py --run /tmp/swap --tau 250 \
        --member runs/demo-moist/III_mu_0.4_tau_27.5-20140601 --member ...
"""

from __future__ import annotations

import argparse
import json
import shutil
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from moisture_demo import granlab

SHARED = ("config.json", "lwd-drop", "lwd-compact")


def relabel(stage_json: Path, tau_kpa: float) -> None:
    """Record the compaction as made at tau_kpa (the chain's parent check reads these inputs)."""
    man = json.loads(stage_json.read_text())
    man["inputs"]["moisture"]["tau_kpa"] = tau_kpa
    stage_json.write_text(json.dumps(man, indent=1))


def swapped(member: Path, out: Path, tau_kpa: float) -> dict:
    """The member's compacted bed, plate placed and loaded at tau_kpa; the load's results."""
    out.mkdir(parents=True, exist_ok=True)
    for name in SHARED:
        src, dst = member / name, out / name
        if not dst.exists():
            (shutil.copytree if src.is_dir() else shutil.copy)(src, dst)
    relabel(out / "lwd-compact" / "stage.json", tau_kpa)
    for stage in ("lwd-plate", "lwd-load"):
        granlab("stage", stage, "--run", str(out), "--set", f"moisture.tau_kpa={tau_kpa:g}")
    return json.loads((out / "lwd-load" / "stage.json").read_text())["results"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, required=True, help="directory for the swapped runs")
    ap.add_argument("--tau", type=float, required=True, help="the suction for the plate and the load, kPa")
    ap.add_argument("--member", type=Path, action="append", required=True,
                    help="a complete moist LWD run (Model II/III) whose compacted bed is used")
    ap.add_argument("--jobs", type=int, default=2)
    a = ap.parse_args()
    for m in a.member:
        man = json.loads((m / "lwd-compact" / "stage.json").read_text())
        if "moisture" not in man["inputs"] or "tau_kpa" not in man["inputs"]["moisture"]:
            raise SystemExit(f"{m}: its compaction carries no suction (moisture.model suction or hybrid, "
                             f"moisture.added = 'after_drop'); choose a moist member run")
    with ThreadPoolExecutor(a.jobs) as pool:
        rows = list(pool.map(lambda m: swapped(m, a.run / f"{m.name}-at-{a.tau:g}", a.tau), a.member))
    for m, r in zip(a.member, rows):
        own = json.loads((m / "lwd-load" / "stage.json").read_text())["results"]
        print(f"{m.name:32s} own Delta {own['delta_um']:7.1f} um; at {a.tau:g} kPa Delta {r['delta_um']:7.1f} um, "
              f"peaks {' '.join(f'{p:.0f}' for p in r['peak_deflections_um'])}")


if __name__ == "__main__":
    main()
