"""Where the plate's set went, read from a run directory: the placed plate's bed and the load's
(their bed.dump), the plate's set from the load's events, for `granlab report` and
benchmarks/plate_flow.py (granlab.physics.plate_flow); pulse by pulse from the load's impact
restarts, each written out as a bed by LAMMPS."""

from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

from granlab.chain.registry import STAGES
from granlab.engines import lammps
from granlab.engines.decks import lammps_quote
from granlab.engines.plugin import plugin_path
from granlab.outputs.snapshot import read_dump
from granlab.physics.plate_flow import PlateFlow, plate_flow
from granlab.run.manifest import manifest, stage_scene
from granlab.run.runs import resolve_config
from granlab.rundir import read_json
from granlab.studies.bare import bare_deck


@dataclass(frozen=True)
class LoadFlow:
    pulses: int
    set_m: float            # how far the plate ended the load below where it began
    solid_fraction: float   # under the placed plate
    flow: PlateFlow


@dataclass(frozen=True)
class _Load:
    """What every flow of one load shares: the placed plate's bed, the pulses, the plate."""

    before: dict
    impacts: list[dict]
    radius_m: float
    solid_fraction: float

    def flow(self, pulse: int, bed: Path) -> LoadFlow:
        impacts = self.impacts[:pulse]
        set_m = impacts[0]["body_z_start_m"] - impacts[-1]["body_z_m"]
        return LoadFlow(pulse, set_m, self.solid_fraction,
                        plate_flow(self.before, read_dump(bed), self.radius_m, set_m))


def _load(rundir: Path) -> _Load | None:
    """A run's complete LWD load with the placed plate's bed (None when it has none, or its
    stages no bed.dump)."""
    plate, load = manifest(rundir / "lwd-plate"), manifest(rundir / "lwd-load")
    dumps = [rundir / "lwd-plate" / "bed.dump", rundir / "lwd-load" / "bed.dump"]
    if not all(m and m.get("status") == "complete" for m in (plate, load)) or not all(p.exists() for p in dumps):
        return None
    impacts = [e for e in load["events"] if str(e.get("tag", "")).startswith("impact")]
    return _Load(read_dump(dumps[0]), impacts, read_json(rundir / "config.json")["data"]["plate"]["radius_m"],
                 plate["results"]["solid_fraction"])


def load_flow(rundir: Path) -> LoadFlow | None:
    """The flow of a run's complete LWD load (None when it has none, or its stages no bed.dump)."""
    load = _load(rundir)
    return load.flow(len(load.impacts), rundir / "lwd-load" / "bed.dump") if load else None


def pulse_flows(rundir: Path) -> list[LoadFlow]:
    """The flow after each pulse of a complete load: each impact_N.restart's particles written out
    by LAMMPS (a run of no steps on the stage's scene, bare walls; the plugin reads its pair
    style and bodies), then as load_flow."""
    load = _load(rundir)
    if load is None:
        return []
    scene = stage_scene(STAGES["lwd-load"], resolve_config(rundir, "lwd", None, (), ()), rundir)
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for n in range(1, len(load.impacts) + 1):
            restart = (rundir / "lwd-load" / f"impact_{n}.restart").resolve()
            if not restart.exists():
                continue
            (work / "deck.lmp").write_text(bare_deck(scene, f"read_restart {lammps_quote(restart)}", 0,
                                                     plugin=str(plugin_path()),
                                                     after=f"write_dump all custom pulse_{n}.dump id radius x y z"))
            lammps.run_deck(f"lwd-load pulse {n}'s bed", work, "deck.lmp", lammps.Launch())
            out.append(load.flow(n, work / f"pulse_{n}.dump"))
    return out


def summary_line(f: LoadFlow) -> str:
    return (f"{f.pulses} pulses, plate set {f.set_m * 1e3:.2f} mm, swept {f.flow.swept_m3 * 1e6:.0f} cm3; solid out "
            f"from under the plate {f.flow.solid_out_m3 * 1e6:.1f} cm3 ({f.flow.particles_out} particles out, "
            f"{f.flow.particles_in} in): {f.flow.pushed_out(f.solid_fraction):.0%} of the swept volume at solid "
            f"fraction {f.solid_fraction:.4f}")


def zone_rows(f: LoadFlow) -> list[tuple[str, str, int, float, float]]:
    """(side, depth below the plate's base in cm, particles, mean dz mm, mean dr mm) per zone."""
    return [(z.side, f"{z.depth_m[0] * 100:.0f}-{z.depth_m[1] * 100:.0f}", z.particles, z.mean_dz_m * 1e3,
             z.mean_dr_m * 1e3) for z in f.flow.zones]
