"""The stages every chain shares: the dry drop (report 4.2.1, 4.3.1) and the compaction by a
disc dropped until the bed stops densifying (report 4.2.2, 4.3.2), then lifted off (LWD lid) or
left on the bed (DCP surcharge)."""

from __future__ import annotations

import warnings


from granlab.outputs.tables import Event
from granlab.physics import analysis, settling
from granlab.config.chain import ChainConfig, Compaction
from granlab.physics.numerics import GRAVITY, FreeFall
from granlab.chain.model import FINAL_RESTART, Phase, Riders, Scene

# The disc is let go this far above where it lands, at the speed of its fall from the lift
# height (report 4.2.2, 4.3.2: cp_lidz_lift, cp_lidv_initial): the fall above touches nothing and
# is free fall to round-off, so the bed is not stepped through it (DESIGN 5, model only what a
# scene needs). As the plate's release gap (plate.release_gap_m).
RELEASE_GAP_M = 0.001


def drop_phases(scene: Scene, parent: dict) -> list[Phase]:
    c = scene.cfg.drop
    return [scene.phase(1, "drop", "dry particles fall and settle (report 4.2.1, 4.3.1)", c.min_time_s,
                        c.max_time_s, [FINAL_RESTART], terms=settling.BED_AT_REST)]


def compact_phases(scene: Scene, parent: dict, roles: dict[str, str] | None = None) -> list[Phase]:
    """Drops of the compaction disc from its lift height (report 4.2.2, 4.3.2): every drop the
    stage may run (max_impacts; it runs at least `impacts`, then one more at a time while the
    solid fraction grows, more_disc_impacts); then the LWD lid is lifted off, the DCP surcharge
    stays on the bed, and the bed settles (compact_closing: these phases follow the last drop
    run)."""
    c = scene.cfg.compaction()
    check = scene.check_steps * scene.dt
    fall = FreeFall(c.initial_speed_m_s)
    gap = release_gap_m(c)
    skipped = skipped_fall_s(c)     # the drop's clock starts this far into the fall
    release_vz = -fall.speed_after(c.lift_m - gap)
    # the disc needs to fall the lift height and rebound (up and down again at its landing
    # speed) before settling can be judged
    min_time = fall.time_to(c.lift_m) + fall.speed_after(c.lift_m) / GRAVITY + 2.0 * check - skipped
    phases = []
    rider_top = f"{scene.body_ref(c.name, 'z')}+{c.thickness_m!r}"  # the disc's top face
    for i in range(1, c.max_impacts + 1):
        start = "c_surface" if i == 1 else scene.body_ref(c.name, "z")
        p = scene.phase(i, f"impact{i}", f"{c.name} drop {i} (report 4.2.2, 4.3.2)", min_time,
                        c.impact_time_s - skipped, [f"impact_{i}.restart"])
        p.body_on = scene.disc(c, f"$({start}+{gap!r})", roles, placement=f"impact{i}", vz=release_vz)
        if i > 1:
            # particles that came to rest on the disc's top face (splashes) rise and fall with it:
            # lifted through them, the disc would enclose them (the paper DCP bed, impact 5)
            p.riders = Riders(rider_top, gap, release_vz)
        phases.append(p)
    n = c.max_impacts
    if not c.stays:
        # the lid lifted off the bed; what rests on its top face leaves with it (left behind, a
        # stone on the surface would seat the plate on itself)
        off = scene.phase(n + 1, "lid_off", f"{c.name} lifted off the bed", 0.0, 0.0, ["lid_off.restart"])
        off.fixed = True    # no time passes: the removal itself
        off.body_off = phases[-1].body_on
        off.carried_off = Riders(rider_top, None)
        phases.append(off)
    what = f"{c.name} left on the bed, bed settles" if c.stays else "bed settles"
    # the bed settles as after the drop (report 4.2.2: "allow the system to settle once again"),
    # the DCP surcharge on it at rest too
    phases.append(scene.phase(len(phases) + 1, "settle", what, 2.0 * check, max(c.settle_time_s, 2.0 * check),
                              ["settled.restart", FINAL_RESTART], terms=settling.BED_AT_REST + (settling.BODY,)))
    return phases


def release_gap_m(c: Compaction) -> float:
    """How far above the bed the disc is let go: RELEASE_GAP_M, or its lift if that is less."""
    return min(RELEASE_GAP_M, c.lift_m)


def skipped_fall_s(c: Compaction) -> float:
    """The part of each disc drop not stepped: its free fall from the lift height down to its
    release gap."""
    return FreeFall(c.initial_speed_m_s).time_to(c.lift_m - release_gap_m(c))


def compaction_most_s(cfg: ChainConfig) -> float:
    """Every disc drop the compaction may run, each to its cap, and the settling to its cap."""
    c = cfg.compaction()
    return c.max_impacts * c.impact_time_s + c.settle_time_s


def compaction_restarts(cfg: ChainConfig) -> int:
    return cfg.compaction().max_impacts + 3    # the drops', the lid's removal, the settled bed, final


def compact_closing(cfg: ChainConfig) -> int:
    """The phases after the last disc drop: the lid's removal (LWD) and the settling."""
    return 1 if cfg.compaction().stays else 2


def more_disc_impacts(cfg: ChainConfig, events: list[Event], history) -> int:
    """Drops still to run after the completed ones: report 4.2.2 / 7.2.1, at least four impacts
    "to ensure the system is sufficiently compacted"; DESIGN 3: until the solid fraction grows
    by less than compaction.growth_tolerance per impact."""
    c, done = cfg.compaction(), len(events)
    if done < c.impacts:
        return c.impacts - done
    if done >= c.max_impacts:
        return 0
    return 0 if analysis.compacted([e["solid_fraction"] for e in events], c.growth_tolerance) else 1


def drop_results(cfg: ChainConfig, events: list[Event], history) -> dict:
    """The dropped bed has one atom type per size class (a drop recorded without it: config/migrations.py)."""
    return {"atom_types": len(cfg.mixture.radii_m)}


def drop_summary(res: dict, test: str) -> dict:
    """Fill height and solid fraction after the dry drop (report 4.2.1, 4.3.1)."""
    drop = res.get(f"{test}-drop")
    return {"fill_height_after_drop_m": drop["surface_m"],
            "solid_fraction_after_drop": drop["solid_fraction"]} if drop else {}


def compact_results(cfg: ChainConfig, events: list[Event], history) -> dict:
    """Per impact: solid fraction below the disc and its height (report 4.2.2, 4.3.2)."""
    c = cfg.compaction()
    impacts = events[:len(events) - compact_closing(cfg)]
    solid = [e["solid_fraction"] for e in impacts]
    compacted = analysis.compacted(solid, c.growth_tolerance)
    if not compacted and len(impacts) >= max(2, c.max_impacts):    # one drop shows no growth
        warnings.warn(f"{c.section}: the solid fraction still grew by {solid[-1] - solid[-2]:.4f} in the last of "
                      f"{len(impacts)} impacts ({c.section}.max_impacts = {c.max_impacts}; "
                      f"{c.section}.growth_tolerance = {c.growth_tolerance})")
    results = {"solid_fraction_per_impact": solid, "disc_z_per_impact_m": [e["body_z_m"] for e in impacts],
               "impacts": len(impacts), "compacted": compacted}
    if not c.stays:
        # removed with the lid after its last impact (phase_end counts the atoms before that)
        results["particles_carried_off"] = impacts[-1]["atoms"] - events[-1]["atoms"]
    return results
