"""fix granlab/body's global vector by name (src/granlab/plugin/fix_granlab_body.cpp,
compute_vector: one case per name, in this order; tests/test_bodies.py checks the two agree).
The decks index it from 1: f_ID[1] is the body's height."""

from __future__ import annotations

BODY_VECTOR = ("z", "vz", "force", "force_x", "force_y", "load", "contacts", "max_overlap",
               "max_overlap_fraction", "load_work", "hammer_gap", "hammer_vz", "kinetic_energy",
               "potential_energy")


def index(name: str) -> int:
    """The deck's (1-based) index of a body quantity."""
    return BODY_VECTOR.index(name) + 1
