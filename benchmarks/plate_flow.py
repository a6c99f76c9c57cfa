"""Where the plate's set goes, for LWD runs and their copies (granlab.physics.plate_flow): the
plate's set over the load, the cylinder it swept, the solid pushed out from under it and its
share of the swept volume, and each zone's mean displacement (under the plate or beside it, by
depth below the plate's base).

    python benchmarks/plate_flow.py RUN [RUN ...]     (each RUN's replicas/r*/ as well)

(docs/results.md quotes its output.)
"""

from __future__ import annotations

import argparse
from pathlib import Path

from granlab.outputs.snapshot import read_dump
from granlab.physics.plate_flow import plate_flow
from granlab.rundir import read_json


def loads(run: Path) -> list[Path]:
    """The run and its copies that have a complete load."""
    found = [run, *sorted((run / "replicas").glob("r*"))]
    return [r for r in found if (r / "lwd-load" / "stage.json").exists()
            and read_json(r / "lwd-load" / "stage.json").get("status") == "complete"]


def describe(run: Path) -> list[str]:
    load = read_json(run / "lwd-load" / "stage.json")
    impacts = [e for e in load["events"] if str(e.get("tag", "")).startswith("impact")]
    set_m = impacts[0]["body_z_start_m"] - impacts[-1]["body_z_m"]
    radius = read_json(run / "config.json")["data"]["plate"]["radius_m"]
    solid = read_json(run / "lwd-plate" / "stage.json")["results"]["solid_fraction"]
    flow = plate_flow(read_dump(run / "lwd-plate" / "bed.dump"), read_dump(run / "lwd-load" / "bed.dump"),
                      radius, set_m)
    head = (f"{run}: {len(impacts)} pulses, plate set {set_m * 1e3:.2f} mm, swept {flow.swept_m3 * 1e6:.0f} cm3; "
            f"solid out from under the plate {flow.solid_out_m3 * 1e6:.1f} cm3 ({flow.particles_out} particles out, "
            f"{flow.particles_in} in): {flow.pushed_out(solid):.0%} of the swept volume at solid fraction {solid:.4f}")
    lines = [head]
    for z in flow.zones:
        lines.append(f"  {z.side:6s} {z.depth_m[0] * 100:4.0f}-{z.depth_m[1] * 100:<4.0f} cm below the plate's base: "
                     f"{z.particles:5d} particles, mean dz {z.mean_dz_m * 1e3:+7.2f} mm, dr {z.mean_dr_m * 1e3:+6.2f} mm")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", type=Path, nargs="+")
    for run in ap.parse_args().runs:
        for one in loads(run):
            print("\n".join(describe(one)))


if __name__ == "__main__":
    main()
