"""Where the plate's set went, read from a run directory: the placed plate's bed and the load's
(their bed.dump), the plate's set from the load's events, for `granlab report` and
benchmarks/plate_flow.py (granlab.physics.plate_flow)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from granlab.outputs.snapshot import read_dump
from granlab.physics.plate_flow import PlateFlow, plate_flow
from granlab.run.manifest import manifest
from granlab.rundir import read_json


@dataclass(frozen=True)
class LoadFlow:
    pulses: int
    set_m: float            # how far the plate ended the load below where it began
    solid_fraction: float   # under the placed plate
    flow: PlateFlow


def load_flow(rundir: Path) -> LoadFlow | None:
    """The flow of a run's complete LWD load (None when it has none, or its stages no bed.dump)."""
    plate, load = manifest(rundir / "lwd-plate"), manifest(rundir / "lwd-load")
    dumps = [rundir / name / "bed.dump" for name in ("lwd-plate", "lwd-load")]
    if not all(m and m.get("status") == "complete" for m in (plate, load)) or not all(p.exists() for p in dumps):
        return None
    impacts = [e for e in load["events"] if str(e.get("tag", "")).startswith("impact")]
    set_m = impacts[0]["body_z_start_m"] - impacts[-1]["body_z_m"]
    radius = read_json(rundir / "config.json")["data"]["plate"]["radius_m"]
    flow = plate_flow(read_dump(dumps[0]), read_dump(dumps[1]), radius, set_m)
    return LoadFlow(len(impacts), set_m, plate["results"]["solid_fraction"], flow)


def summary_line(f: LoadFlow) -> str:
    return (f"{f.pulses} pulses, plate set {f.set_m * 1e3:.2f} mm, swept {f.flow.swept_m3 * 1e6:.0f} cm3; solid out "
            f"from under the plate {f.flow.solid_out_m3 * 1e6:.1f} cm3 ({f.flow.particles_out} particles out, "
            f"{f.flow.particles_in} in): {f.flow.pushed_out(f.solid_fraction):.0%} of the swept volume at solid "
            f"fraction {f.solid_fraction:.4f}")


def zone_rows(f: LoadFlow) -> list[tuple[str, str, int, float, float]]:
    """(side, depth below the plate's base in cm, particles, mean dz mm, mean dr mm) per zone."""
    return [(z.side, f"{z.depth_m[0] * 100:.0f}-{z.depth_m[1] * 100:.0f}", z.particles, z.mean_dz_m * 1e3,
             z.mean_dr_m * 1e3) for z in f.flow.zones]
