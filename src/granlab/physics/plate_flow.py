"""Where the plate's set goes: how the bed moved between the placed plate and the end of the load,
by zone (under the plate or beside it, by depth below the plate's base), and the volume balance
of the cylinder the plate swept against the solid that left the cylinder below it. The report's
Fig. 86 shows the deflection that stays after each impact; this says what the bed did to make it
(compaction below the plate, or the bed pushed out from under it into the gap to the wall)."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

Bed = dict[int, tuple[float, float, float, float]]   # id -> (radius, x, y, z), as snapshot.read_dump

DEPTHS_M = (0.05, 0.11)   # layer bounds below the plate's base: the top layer, the middle, the rest


@dataclass(frozen=True)
class Zone:
    """The particles that began in one zone and how far they moved on average."""

    side: str            # "under" (r < plate radius at the start) or "beside"
    depth_m: tuple[float, float]
    particles: int
    mean_dz_m: float     # up positive
    mean_dr_m: float     # away from the axis positive


@dataclass(frozen=True)
class PlateFlow:
    zones: tuple[Zone, ...]
    plate_base_m: float          # the top of the bed under the plate when it was placed
    swept_m3: float              # pi R^2 x the plate's set over the load
    solid_out_m3: float          # solid volume that left the cylinder r < R (net of what came in)
    particles_out: int
    particles_in: int

    def pushed_out(self, solid_fraction: float) -> float:
        """The share of the swept cylinder that the solid pushed out from under the plate fills
        at the bed's solid fraction (1: the set is all lateral flow, none of it compaction)."""
        return self.solid_out_m3 / solid_fraction / self.swept_m3 if self.swept_m3 > 0.0 else math.nan


def plate_flow(before: Bed, after: Bed, plate_radius_m: float, set_m: float,
               depths_m: tuple[float, ...] = DEPTHS_M) -> PlateFlow:
    """The bed's flow over a load: ``before`` the bed under the placed plate, ``after`` at the
    load's end (the same particle ids), ``set_m`` how far the plate ended below where it began."""
    if set(before) != set(after):
        raise ValueError("the two beds hold different particles: give the placed plate's bed.dump and the "
                         "load's of the same run")
    ids = sorted(before)
    r0 = {i: math.hypot(before[i][1], before[i][2]) for i in ids}
    r1 = {i: math.hypot(after[i][1], after[i][2]) for i in ids}
    base = max(before[i][3] + before[i][0] for i in ids if r0[i] < plate_radius_m)
    bounds = (0.0, *depths_m, math.inf)
    zones = []
    for side in ("under", "beside"):
        for top, bottom in itertools.pairwise(bounds):
            inside = [i for i in ids if (r0[i] < plate_radius_m) == (side == "under")
                      and top <= base - before[i][3] < bottom]
            n = len(inside)
            zones.append(Zone(side, (top, bottom), n,
                              sum(after[i][3] - before[i][3] for i in inside) / n if n else math.nan,
                              sum(r1[i] - r0[i] for i in inside) / n if n else math.nan))
    volume = {i: 4.0 / 3.0 * math.pi * before[i][0] ** 3 for i in ids}
    out = [i for i in ids if r0[i] < plate_radius_m <= r1[i]]
    came = [i for i in ids if r1[i] < plate_radius_m <= r0[i]]
    return PlateFlow(tuple(zones), base, math.pi * plate_radius_m ** 2 * set_m,
                     sum(volume[i] for i in out) - sum(volume[i] for i in came), len(out), len(came))
