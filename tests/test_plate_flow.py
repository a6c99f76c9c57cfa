"""Where the plate's set goes (granlab.physics.plate_flow): each zone's mean move and the volume
balance, against beds moved by hand, and on the tiny chain's load (benchmarks/plate_flow.py;
the report page's table: tests/test_report.py)."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest
from conftest import ROOT

from granlab.physics.plate_flow import plate_flow

RADIUS = 0.1          # m, the plate


def lattice() -> dict[int, tuple[float, float, float, float]]:
    """Particles of radius 5 mm on a 20 mm grid, r < 0.13 m, z 0.01 ... 0.19 m (top 0.195 m)."""
    bed, i = {}, 0
    for x in range(-6, 7):
        for y in range(-6, 7):
            if math.hypot(x * 0.02, y * 0.02) < 0.13:
                for z in range(10):
                    i += 1
                    bed[i] = (0.005, x * 0.02, y * 0.02, 0.01 + 0.02 * z)
    return bed


def test_a_bed_moved_zone_by_zone_gives_each_zone_its_own_move():
    before = lattice()
    base = 0.195
    after = {}
    for i, (rad, x, y, z) in before.items():
        under, top = math.hypot(x, y) < RADIUS, base - z < 0.05
        after[i] = (rad, x, y, z + (-0.004 if under and top else 0.012 if top else 0.0))
    flow = plate_flow(before, after, RADIUS, set_m=0.004)
    assert flow.plate_base_m == pytest.approx(base)
    moves = {(z.side, z.depth_m[0]): z.mean_dz_m for z in flow.zones}
    assert moves[("under", 0.0)] == pytest.approx(-0.004)
    assert moves[("beside", 0.0)] == pytest.approx(0.012)
    assert moves[("under", 0.05)] == moves[("beside", 0.11)] == 0.0
    assert sum(z.particles for z in flow.zones) == len(before)
    assert flow.solid_out_m3 == 0.0 and flow.particles_out == flow.particles_in == 0
    assert flow.swept_m3 == pytest.approx(math.pi * RADIUS ** 2 * 0.004)


def test_a_particle_pushed_out_from_under_the_plate_counts_its_volume():
    before = lattice()
    moved = next(i for i, p in before.items() if p[1:] == (0.08, 0.0, 0.19))   # under the plate, on top
    rad, _, _, z = before[moved]
    after = dict(before)
    after[moved] = (rad, 0.11, 0.0, z)     # across r = R, outward
    flow = plate_flow(before, after, RADIUS, set_m=0.001)
    volume = 4.0 / 3.0 * math.pi * rad ** 3
    assert (flow.particles_out, flow.particles_in) == (1, 0)
    assert flow.solid_out_m3 == pytest.approx(volume)
    assert flow.pushed_out(0.5) == pytest.approx(volume / 0.5 / (math.pi * RADIUS ** 2 * 0.001))
    top = next(z for z in flow.zones if z.side == "under" and z.depth_m[0] == 0.0)
    assert top.mean_dr_m == pytest.approx(0.03 / top.particles)


def test_beds_of_different_particles_are_refused():
    before = lattice()
    after = dict(before)
    after.pop(1)
    with pytest.raises(ValueError, match="different particles"):
        plate_flow(before, after, RADIUS, set_m=0.0)


def test_the_tiny_load_s_flow_accounts_for_every_particle(tiny_run):
    run, cfg = tiny_run
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "plate_flow.py"), str(run)],
                          capture_output=True, text=True, check=True)
    lines = proc.stdout.splitlines()
    assert lines[0].startswith(f"{run}: ") and "pulses, plate set" in lines[0]
    counts = [int(line.split(":")[1].split("particles")[0]) for line in lines[1:]]
    assert len(counts) == 6 and sum(counts) == cfg.mixture.count


def test_the_last_pulse_s_bed_written_out_by_lammps_gives_the_load_s_own_flow(tiny_run):
    from granlab.studies.flow import load_flow, pulse_flows
    run, _ = tiny_run
    pulses = pulse_flows(run)
    whole = load_flow(run)
    assert [f.pulses for f in pulses] == list(range(1, whole.pulses + 1))
    last = pulses[-1]
    assert last.set_m == whole.set_m
    assert (last.flow.particles_out, last.flow.particles_in) == (whole.flow.particles_out, whole.flow.particles_in)
    for a, b in zip(last.flow.zones, whole.flow.zones):
        assert a.particles == b.particles
        assert a.mean_dz_m == pytest.approx(b.mean_dz_m, abs=1e-7, nan_ok=True)   # an empty zone: nan
