"""The LWD chain (report 4.2, Appendix C.3): drop, compact (lid), plate, load (6 impacts)."""

from __future__ import annotations

import dataclasses
import warnings

from granlab.outputs.tables import Event
from granlab.physics import analysis
from granlab.engines import bodies
from granlab.config.chain import LwdConfig
from granlab.physics.numerics import FreeFall
from granlab.chain.model import BODY_Z_NOW, BASE_SECTIONS, FINAL_RESTART, Body, Phase, Pulse, Scene, Stage, triangle
from granlab.chain.bed import compact_closing, compact_phases, compaction_most_s, compaction_restarts, compact_results, more_disc_impacts, drop_phases, drop_results, drop_summary


PLATE_ROLES = {"load_work": "load_work"}    # the load's work on the plate (J): the LWD's energy check


def plate(scene: Scene, z: str) -> Body:
    """The LWD plate (report 4.2.3); on LIGGGHTS (a mesh body) the load's work is not kept."""
    c = scene.cfg.plate
    return scene.body("plate", bodies.Disc(c.radius_m, c.thickness_m), c.mass_kg, z, 0.0, load=True,
                      roles=PLATE_ROLES if scene.engine == "lammps" else None)


def plate_phases(scene: Scene, parent: dict) -> list[Phase]:
    c = scene.cfg.plate
    wedge_warning(scene.cfg)
    check = scene.check_steps * scene.dt
    p = scene.phase(1, "plate", "plate released from rest on the surface (report 4.2.3)",
                    2.0 * FreeFall().time_to(c.release_gap_m) + 2.0 * check, c.max_time_s, [FINAL_RESTART])
    p.body_on = plate(scene, f"$(c_surface+{c.release_gap_m!r})")
    return [p]


def wedge_warning(cfg: LwdConfig) -> None:
    """A particle wider than the gap between the plate's rim and the cylinder wall can wedge
    there and carry the plate, with nothing under its face (the report's scene: 30 mm gap, 24.2 mm
    largest particle). Measured on the former demo scene (12.5 mm gap, 13 and 22 mm particles):
    the plate hung on one 13.6 mm particle at the wall, rang for the whole pause after each pulse
    and gave Delta from 60 to 780 um on the same bed."""
    gap, widest = cfg.container.radius_m - cfg.plate.radius_m, 2.0 * cfg.mixture.max_radius_m
    if gap < widest:
        warnings.warn(f"the gap between the plate's rim and the cylinder wall ({gap * 1e3:.1f} mm, "
                      f"container.radius_m - plate.radius_m) is narrower than the largest particle "
                      f"({widest * 1e3:.1f} mm): one wedged there can carry the plate; widen the "
                      "container or make the plate smaller")


def plate_slab(cfg) -> float:
    """Where the released plate is above the bed: a particle in flight there is under it (and
    counts for the surface); one higher up lands on the plate's top face (report 4.2.3)."""
    return cfg.plate.release_gap_m + cfg.plate.thickness_m


def plate_at_end(scene: Scene, parent: dict) -> list[Body]:
    # z is restored from the restart file (same fix ID); the number here is the recorded end state
    return [plate(scene, repr(parent["results"]["plate_z_m"]))]


def pulse(scene: Scene, t0: str, z0: str = BODY_Z_NOW) -> Pulse:
    c = scene.cfg.load
    return dataclasses.replace(triangle(c.peak_force_n, c.rise_time_s, c.fall_time_s, t0, z0),
                               vars=(("deflection_um", "(v_z0-v_body_z)*1.0e6"),))


def load_phases(scene: Scene, parent: dict) -> list[Phase]:
    """Every pulse the stage may run (load.max_impacts); it runs load.impacts of them, then one
    more at a time until the peaks are steady (more_impacts)."""
    c = scene.cfg.load
    phases = []
    for i in range(1, c.max_impacts + 1):
        p = scene.phase(i, f"impact{i}", f"LWD load pulse {i} (report 4.2.4)", c.rise_time_s + c.fall_time_s,
                        c.impact_time_s, [f"impact_{i}.restart"])
        p.load = pulse(scene, "$(time:%.12g)")
        p.window_s = c.rest_window_s    # the rest after the pulse (0: settle.window_s)
        phases.append(p)
    return phases


def more_impacts(cfg: LwdConfig, events: list[Event], history) -> int:
    """Pulses still to run after the completed ones: report 4.2 step 2(b), loading is applied
    until the peak deflection is relatively unchanging from one application to the next."""
    c, done = cfg.load, len(events)
    if done < c.impacts:
        return c.impacts - done
    if done >= c.max_impacts:
        return 0
    peaks = analysis.pulse_peak_deflections_um(history, [e["phase"] for e in events])
    return 0 if settled_plate(cfg, peaks, analysis.pulse_sets_um(events)) else 1


def settled_plate(cfg: LwdConfig, peaks: list[float], sets: list[float]) -> bool:
    """The stopping rule: the last N peaks steady (report 4.2 step 2(b)) and, where
    load.seated_set_fraction asks it, the plate seated under each of those N pulses."""
    c = cfg.load
    return (analysis.steady(peaks, c.averaged_impacts, c.steady_tolerance)
            and (c.seated_set_fraction == 0.0
                 or analysis.seated(peaks, sets, c.averaged_impacts, c.seated_set_fraction)))


def plate_results(cfg: LwdConfig, events: list[Event], history) -> dict:
    return {"plate_z_m": events[-1]["body_z_m"]}


def load_results(cfg: LwdConfig, events: list[Event], history) -> dict:
    """Peak deflection per impact during its load, Delta and E_LWD (report 4.2.4, eq. 6); the
    largest deflection of each impact phase, settling after the pulse included, beside them."""
    c = cfg.load
    pulse_s = c.rise_time_s + c.fall_time_s
    phases = [e["phase"] for e in events]
    peaks = analysis.pulse_peak_deflections_um(history, phases)
    delta = analysis.delta_um(peaks, c.averaged_impacts)
    e_lwd = analysis.e_lwd_mpa(delta, cfg.plate.radius_m, cfg.plate_stress_pa / 1e6, c.soil_poisson_ratio,
                               c.plate_rigidity_factor)
    steady = analysis.steady(peaks, c.averaged_impacts, c.steady_tolerance)
    sets = analysis.pulse_sets_um(events)
    # seated: each of the last N pulses left the plate lower by less than its peak (it sprang
    # back), or by less than the fraction load.seated_set_fraction asks
    fraction = c.seated_set_fraction or 1.0
    seated = analysis.seated(peaks, sets, c.averaged_impacts, fraction)
    if not steady:
        warnings.warn(f"lwd-load: the last {c.averaged_impacts} peak deflections "
                      f"{', '.join(f'{p:.1f}' for p in peaks[-c.averaged_impacts:])} um are not within "
                      f"{c.steady_tolerance:.0%} of their mean after {len(peaks)} impacts "
                      f"(load.max_impacts = {c.max_impacts}); Delta is their mean")
    if not seated:
        warnings.warn(f"lwd-load: the last {c.averaged_impacts} pulses left the plate lower by "
                      f"{', '.join(f'{s:.0f}' for s in sets[-c.averaged_impacts:])} um, more than "
                      f"{fraction:g} x their peaks: the plate is still being pushed into the "
                      "bed, and Delta is not that of a seated plate (load.seated_set_fraction asks for one)")
    work = ({"load_work_j": [analysis.phase_change(history, p, "load_work_j") for p in phases]}
            if cfg.numerics.engine == "lammps" else {})
    return dict(plate_results(cfg, events, history), peak_deflections_um=peaks, delta_um=delta,
                e_lwd_mpa=e_lwd, impacts=len(peaks), steady=steady, set_per_pulse_um=sets, seated=seated,
                peak_window_s=pulse_s,
                max_deflections_um=analysis.peak_deflections_um(history, phases), **work)


def summary(res: dict, cfg: LwdConfig) -> dict:
    """The LWD chain's key numbers (report Table 13 quantities)."""
    out = drop_summary(res, "lwd")
    if "lwd-compact" in res:
        # report 4.2.2, Table 13: fill height and solid fraction below the lid at the end of the
        # last impact; after the lid's removal and the settling, below the resting surface
        out["fill_height_m"] = res["lwd-compact"]["disc_z_per_impact_m"][-1]
        out["solid_fraction"] = {"after_compaction": res["lwd-compact"]["solid_fraction_per_impact"][-1],
                                 "after_settling": res["lwd-compact"]["solid_fraction"]}
        out["surface_after_lid_removal_m"] = res["lwd-compact"]["surface_m"]
        out["solid_fraction_per_lid_impact"] = res["lwd-compact"]["solid_fraction_per_impact"]
    if "lwd-plate" in res:
        out.setdefault("solid_fraction", {})["after_plate"] = res["lwd-plate"]["solid_fraction"]
    if "lwd-load" in res:
        for k in ("peak_deflections_um", "delta_um", "e_lwd_mpa"):
            out[k] = res["lwd-load"][k]
        # manifests from before the steadiness rule lack impacts and steady; those from before
        # the peak during loading lack peak_window_s and max_deflections_um (their peaks are over
        # the whole impact phase); those from before the seating check its sets and seated
        for k in ("impacts", "steady", "peak_window_s", "max_deflections_um", "set_per_pulse_um", "seated"):
            if k in res["lwd-load"]:
                out[k] = res["lwd-load"][k]
        out["plate_stress_mpa"] = cfg.plate_stress_pa / 1e6
    return out


TEST = "lwd"
CHAIN = ["lwd-drop", "lwd-compact", "lwd-plate", "lwd-load"]
STAGES = (
    Stage("lwd-drop", None, BASE_SECTIONS, drop_phases, template="drop.lmp.j2", results=drop_results),
    Stage("lwd-compact", "lwd-drop", BASE_SECTIONS + ("moisture", "compact"), compact_phases, results=compact_results,
          compaction=True, more_phases=more_disc_impacts, closing=compact_closing, most_s=compaction_most_s,
          restarts_kept=compaction_restarts),
    Stage("lwd-plate", "lwd-compact", BASE_SECTIONS + ("moisture", "compact", "plate"), plate_phases,
          bodies_at_end=plate_at_end, results=plate_results, surface_radius=lambda cfg: cfg.plate.radius_m,
          surface_band=plate_slab, most_s=lambda cfg: cfg.plate.max_time_s),
    Stage("lwd-load", "lwd-plate", BASE_SECTIONS + ("moisture", "compact", "plate", "load"), load_phases,
          bodies_at_end=plate_at_end, inherits_bodies=True, results=load_results,
          surface_radius=lambda cfg: cfg.plate.radius_m, surface_band=plate_slab, pulse=pulse,
          more_phases=more_impacts, most_s=lambda cfg: cfg.load.max_impacts * cfg.load.impact_time_s,
          restarts_kept=lambda cfg: cfg.load.max_impacts + 1),
)
