"""The bodies of the stages (lid, plate, surcharge, cone-rod; report 4.2-4.3): their shapes as
fix granlab/body takes them, and the fix's global vector by name.

The vector's names follow src/granlab/engines/cpp/fix_granlab_body.cpp, compute_vector (one case per
name, in this order; tests/test_bodies.py checks the two agree). The decks index it from 1:
f_ID[1] is the body's height."""

from __future__ import annotations

from dataclasses import dataclass

BODY_VECTOR = ("z", "vz", "force", "force_x", "force_y", "load", "contacts", "max_overlap",
               "max_overlap_fraction", "load_work", "hammer_gap", "hammer_vz", "kinetic_energy",
               "potential_energy")


def index(name: str) -> int:
    """The deck's (1-based) index of a body quantity."""
    return BODY_VECTOR.index(name) + 1


@dataclass(frozen=True)
class Disc:
    """A solid disc on a vertical axis through the cylinder's centre: the lid, the plate, the
    surcharge (its bottom face at the body's height)."""

    radius_m: float
    thickness_m: float
    kind = "disc"

    @property
    def args(self) -> str:
        return f"disc {self.radius_m!r} {self.thickness_m!r}"

    @property
    def dims(self) -> tuple[float, ...]:
        return (self.radius_m, self.thickness_m)

    @property
    def axis(self) -> tuple[float, float]:
        return (0.0, 0.0)


@dataclass(frozen=True)
class Cone:
    """The DCP cone-rod (report 4.3.3): a rod above a cone of the same base radius blunted by a
    tip sphere; its height is the tip's lowest point. ``off_axis``: the axis (x, y) when it is
    stated (the chain's cone), None for one on the cylinder's axis with no axis argument."""

    rod_radius_m: float
    apex_angle_deg: float
    tip_radius_m: float
    off_axis: tuple[float, float] | None = None
    kind = "cone"

    @property
    def args(self) -> str:
        text = f"cone {self.rod_radius_m!r} {self.apex_angle_deg!r} {self.tip_radius_m!r}"
        return text + (f" axis {self.off_axis[0]!r} {self.off_axis[1]!r}" if self.off_axis is not None else "")

    @property
    def dims(self) -> tuple[float, ...]:
        return (self.rod_radius_m, self.apex_angle_deg, self.tip_radius_m)

    @property
    def axis(self) -> tuple[float, float]:
        return self.off_axis or (0.0, 0.0)


Shape = Disc | Cone


def shape_from_args(text: str) -> Shape:
    """The shape of a fix granlab/body's shape arguments as a deck or plan.json states them
    ('disc R H', 'cone Rrod apex Rtip [axis X Y]')."""
    words = text.split()
    if words[0] == "disc":
        return Disc(float(words[1]), float(words[2]))
    axis = (float(words[words.index("axis") + 1]), float(words[words.index("axis") + 2])) if "axis" in words else None
    return Cone(float(words[1]), float(words[2]), float(words[3]), axis)
