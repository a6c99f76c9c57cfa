"""The DCP chain (report 4.3, Appendix C.4): drop, compact (surcharge stays), cone, load (blows)."""

from __future__ import annotations

import math

from granlab.outputs.tables import Event
from granlab.physics import analysis
from granlab.engines import bodies
from granlab.config.chain import DcpConfig
from granlab.physics.contact import effective_modulus
from granlab.physics.numerics import TimestepChoice, FreeFall, blow_timestep, hertz_contact_time
from granlab.chain.model import (BASE_SECTIONS, BODY_Z_NOW, FINAL_RESTART, Body, FineHistory, Hammer, Phase, Pulse,
                                 Scene, Stage, chain_timestep, triangle)
from granlab.chain.bed import compact_closing, compact_phases, compact_results, compaction_most_s, compaction_restarts, drop_phases, drop_results, drop_summary, more_disc_impacts

SURCHARGE_ROLES = {"surcharge_z": "z", "surcharge_vz": "vz"}
CONE_ROLES = {"cone_z": "z", "cone_vz": "vz", "cone_force": "force", "load_work": "load_work"}
ENERGY_TOLERANCE_J = 0.5  # energy growth beyond the load's work that marks a blow unstable


def penetration(scene: Scene) -> tuple[str, str]:
    """The tip's depth below its release point (mm)."""
    return ("penetration_mm", f"(v_zrelease-{scene.body_ref('cone', 'z')})*1000.0")


def surcharge(scene: Scene, z: str) -> Body:
    return scene.disc(scene.cfg.compaction(), z, SURCHARGE_ROLES)


def cone(scene: Scene, z: str) -> Body:
    """The cone-rod (report 4.3.3): steel, moves vertically, no contact with the surcharge (the
    bodies only meet particles). It is the most recent body, so it drives body_*; reaching the
    container base stops the run (the floor)."""
    c = scene.cfg.cone
    shape = bodies.Cone(c.rod_radius_m, c.apex_angle_deg, c.tip_radius_m, (c.axis_x_m, c.axis_y_m))
    return scene.body("cone", shape, c.mass_kg, z, 0.0, load=True, sets_zref=False, roles=CONE_ROLES,
                      floor=0.0)


def compact_phases_dcp(scene: Scene, parent: dict) -> list[Phase]:
    return compact_phases(scene, parent, SURCHARGE_ROLES)


def compact_at_end(scene: Scene, man: dict) -> list[Body]:
    # z is restored from the restart file (same fix ID); the number is the recorded end state
    return [surcharge(scene, repr(man["results"]["surcharge_z_m"]))]


def cone_at_end(scene: Scene, man: dict) -> list[Body]:
    r = man["results"]
    return [surcharge(scene, repr(r["surcharge_z_m"])), cone(scene, repr(r["cone_tip_z_m"]))]


def cone_phases(scene: Scene, parent: dict) -> list[Phase]:
    c = scene.cfg.cone
    p = scene.phase(1, "cone", "cone-rod released at the base of the surcharge, sinks and settles "
                    "(report 4.3.3)", c.min_time_s, c.max_time_s, [FINAL_RESTART])
    p.body_on = cone(scene, f"$({scene.body_ref('surcharge', 'z')})")
    p.defines = [("zrelease", f"$({scene.body_ref('cone', 'z')}:%.12g)"), penetration(scene)]
    return [p]


def release_vars(scene: Scene, man: dict) -> list:
    return [("zrelease", repr(man["results"]["tip_release_z_m"])), penetration(scene)]


# ---- blows ------------------------------------------------------------------------------------

def hammer_speed(cfg: DcpConfig) -> float:
    """Speed of the hammer reaching the anvil after its free fall (report 4.3.4: 8 kg, 575 mm)."""
    return FreeFall().speed_after(cfg.blows.hammer_drop_m)


def hammer_window(cfg: DcpConfig) -> float:
    """How long the hammer stays on the anvil: three Hertz contact times of the steel faces
    (reduced mass of hammer and cone-rod; Johnson 1985, ch. 11), to sample its force finely."""
    b, steel = cfg.blows, cfg.wall.material()
    meff = b.hammer_mass_kg * cfg.cone.mass_kg / (b.hammer_mass_kg + cfg.cone.mass_kg)
    return 3.0 * hertz_contact_time(meff, b.hammer_face_radius_m, effective_modulus(steel, steel),
                                    hammer_speed(cfg))


def blow_speed(cfg: DcpConfig) -> float:
    """Largest cone-rod speed a blow can give: impulse / mass (triangle) or an elastic hit."""
    b, m = cfg.blows, cfg.cone.mass_kg
    if b.model == "hammer":
        return 2.0 * b.hammer_mass_kg / (b.hammer_mass_kg + m) * hammer_speed(cfg)
    return 0.5 * b.peak_force_n * (b.rise_time_s + b.fall_time_s) / m


def pulse_timestep(cfg: DcpConfig) -> TimestepChoice:
    """dt while the blow's force acts (the triangle's pulse, the hammer on the anvil): its stiffest
    contacts resolved (physics/numerics.blow_timestep; blows.timestep_s)."""
    b = cfg.blows
    rise = b.rise_time_s if b.model == "triangle" else hammer_window(cfg) / 6.0
    return blow_timestep(cfg.mixture.min_radius_m, cfg.particle.material(), cfg.wall.material(),
                         cfg.cone.tip_radius_m, cfg.numerics.max_overlap_fraction, blow_speed(cfg), rise,
                         cfg.numerics.steps_per_contact, chain_timestep(cfg).dt_s, b.timestep_s)


def load_timestep(cfg: DcpConfig) -> TimestepChoice:
    """dt of the blows once the force has gone (blows.after_pulse_timestep): the chain's, whose
    criteria (DESIGN 5: Rayleigh time, the Hertz contact at the column's fall speed, far above the
    cone-rod's after a blow) then hold as in the cone stage, or the pulse's throughout; never finer
    than the pulse's."""
    pulse = pulse_timestep(cfg)
    chain = chain_timestep(cfg)
    if cfg.blows.after_pulse_timestep == "pulse" or pulse.dt_s >= chain.dt_s:
        return pulse
    return chain


def pulse(scene: Scene, t0: str, z0: str = BODY_Z_NOW) -> Pulse | None:
    b = scene.cfg.blows
    if b.model == "hammer":
        return None  # the hammer of an extended blow has long left the anvil
    return triangle(b.peak_force_n, b.rise_time_s, b.fall_time_s, t0, z0)


def load_phases(scene: Scene, parent: dict) -> list[Phase]:
    cfg = scene.cfg
    b = cfg.blows
    steel = cfg.wall.material()
    window = hammer_window(cfg) if b.model == "hammer" else b.rise_time_s + b.fall_time_s
    phases = []
    for i in range(1, b.blows + 1):
        restarts = [f"blow_{i}.restart"] + ([FINAL_RESTART] if i == b.blows else [])
        p = scene.phase(i, f"blow{i}", f"DCP blow {i} ({b.model}, report 4.3.4)", window + b.min_time_s,
                        b.blow_time_s, restarts)
        p.fine = fine_history(scene, window, pulse_timestep(cfg).dt_s)
        p.window_s = b.rest_window_s    # the rest after the blow (0: settle.window_s)
        if b.model == "hammer":
            p.hammer = Hammer("cone", scene.body_ref("cone", "load"),
                              f"{b.hammer_mass_kg!r} {b.hammer_face_radius_m!r} "
                              f"{effective_modulus(steel, steel)!r} {cfg.contact.damping_alpha!r} "
                              f"{hammer_speed(cfg)!r}")
        else:
            p.load = pulse(scene, "$(time:%.12g)")
        phases.append(p)
    return phases


def fine_history(scene: Scene, window: float, pulse_dt: float) -> FineHistory:
    """The blow's force window (and two steps beyond) at the pulse's dt, every step recorded: the
    trapezoid rule on the history then integrates the piecewise-linear load exactly."""
    steps = math.ceil(window / pulse_dt - 1e-9) + 2
    if pulse_dt == scene.dt:
        return FineHistory(steps, steps)
    return FineHistory(steps, scene.steps(steps * pulse_dt), dt=pulse_dt)


def compact_results_dcp(cfg: DcpConfig, events: list[Event], history) -> dict:
    return dict(compact_results(cfg, events, history), surcharge_z_m=events[-1]["zref_m"])


def cone_results(cfg: DcpConfig, events: list[Event], history) -> dict:
    """Cone placement (report 4.3.3): where the tip was released and how far it sank."""
    e = events[-1]
    release = events[0]["body_z_start_m"]
    return {"surcharge_z_m": e["zref_m"], "tip_release_z_m": release, "cone_tip_z_m": e["body_z_m"],
            "initial_penetration_mm": (release - e["body_z_m"]) * 1e3}


def load_results(cfg: DcpConfig, events: list[Event], history) -> dict:
    """Penetration per blow from the tip position at its start and end, DPI = their mean
    (report 4.3.4), the force each blow applied and its impulse, and the stability audit."""
    blows = list(range(1, cfg.blows.blows + 1))
    pen = analysis.penetrations_mm(events)
    # the hammer is part of the system (its energy is in the bodies' terms); the triangle is input
    excess = [analysis.energy_excess_j(history, p, external_work=cfg.blows.model == "triangle") for p in blows]
    grown = [(p, e) for p, e in zip(blows, excess) if e > ENERGY_TOLERANCE_J]
    unstable = ({"unstable": f"kinetic + potential energy grew {grown[0][1]:.3g} J beyond the work of the "
                 f"load in blow {grown[0][0]}; lower blows.timestep_s"} if grown else {})
    first = history.iloc[0]
    return {"surcharge_z_m": events[-1]["zref_m"], "cone_tip_z_m": events[-1]["body_z_m"],
            "tip_release_z_m": float(first["cone_tip_z_m"] + first["penetration_mm"] / 1e3),
            "penetrations_mm": pen, "dpi_mm": analysis.dpi_mm(pen),
            "peak_force_n": analysis.per_phase(history, blows, "load_n", "max"),
            "impulse_n_s": [analysis.impulse_n_s(history, p) for p in blows],
            "max_overlap_fraction": float(history["max_overlap_fraction"].max()),
            "load_work_j": [analysis.phase_change(history, p, "load_work_j") for p in blows],
            "energy_excess_j": excess, **unstable}


def summary(res: dict, cfg: DcpConfig) -> dict:
    """The DCP chain's key numbers (report Table 14 quantities)."""
    out = drop_summary(res, "dcp")
    if "dcp-compact" in res:
        # report 4.3.2, Table 14: fill height (the surcharge's base) and solid fraction below it
        # at the end of its last drop, as the LWD's below the lid (4.2.2; one definition for both
        # chains); after the settling that follows, named as such
        c = res["dcp-compact"]
        out["fill_height_m"] = c["disc_z_per_impact_m"][-1]
        out["fill_height_after_settling_m"] = c["surcharge_z_m"]
        out["solid_fraction"] = {"after_compaction": c["solid_fraction_per_impact"][-1],
                                 "after_settling": c["solid_fraction"]}
        out["solid_fraction_per_surcharge_impact"] = c["solid_fraction_per_impact"]
    if "dcp-cone" in res:
        out.setdefault("solid_fraction", {})["after_cone"] = res["dcp-cone"]["solid_fraction"]
        out["initial_penetration_mm"] = res["dcp-cone"]["initial_penetration_mm"]
    if "dcp-load" in res:
        r = res["dcp-load"]
        for k in ("penetrations_mm", "dpi_mm", "peak_force_n", "impulse_n_s", "max_overlap_fraction"):
            out[k] = r[k]
        out["blow_model"] = cfg.blows.model
    return out


TEST = "dcp"
CHAIN = ["dcp-drop", "dcp-compact", "dcp-cone", "dcp-load"]
STAGES = (
    Stage("dcp-drop", None, BASE_SECTIONS, drop_phases, template="drop.lmp.j2", results=drop_results),
    Stage("dcp-compact", "dcp-drop", BASE_SECTIONS + ("moisture", "surcharge"), compact_phases_dcp,
          bodies_at_end=compact_at_end, results=compact_results_dcp, compaction=True,
          more_phases=more_disc_impacts, closing=compact_closing, most_s=compaction_most_s,
          restarts_kept=compaction_restarts),
    Stage("dcp-cone", "dcp-compact", BASE_SECTIONS + ("moisture", "surcharge", "cone"), cone_phases,
          bodies_at_end=cone_at_end, inherits_bodies=True, results=cone_results, stage_vars=release_vars,
          most_s=lambda cfg: cfg.cone.max_time_s),
    Stage("dcp-load", "dcp-cone", BASE_SECTIONS + ("moisture", "surcharge", "cone", "blows"), load_phases,
          bodies_at_end=cone_at_end, inherits_bodies=True, results=load_results, timestep=load_timestep,
          pulse_timestep=pulse_timestep,
          timestep_key="blows.timestep_s", pulse=pulse, impact_restart="blow", stage_vars=release_vars,
          most_s=lambda cfg: cfg.blows.blows * cfg.blows.blow_time_s, restarts_kept=lambda cfg: cfg.blows.blows + 1),
)
