"""Stage machinery shared by the LWD and DCP chains (report 4.2, 4.3, Appendix C).

A stage is: build its deck context from the configuration (every number is
computed here), render, run through the engine boundary, parse, record. Each
stage reads its parent's final restart and writes its own, plus one restart
after each impact. Stages run in a scratch directory beside the final one and
replace it only when complete, so a failed stage leaves the previous outputs
and restarts intact. The chains themselves (phases, bodies, results) live in
``lwd.py`` and ``dcp.py``.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
import warnings
import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from . import __version__, analysis, bodies, dumps, engine, migrations, outputs, progress, settling, viewing
from .config import ChainConfig, Compaction, as_dict
from .contact import Material, effective_modulus, effective_shear_modulus, lammps_coeffs
from .decks import COLUMN_SPLIT, render
from .errors import ConfigError, InstabilityError, LammpsRunError, StageOrderError, without_source
from .mixture import column_height, sample_radii, suspend
from .moisture import pair_moisture
from .numerics import GRAVITY, TimestepChoice, choose_timestep, free_fall_speed, free_fall_time
from .plugin import plugin_path
from .rundir import atomic_write_text, diff_keys, read_json, sha256_file, write_json

DECK = "deck.lmp"
FINAL_RESTART = "final.restart"
BASE_SECTIONS = ("particle", "wall", "contact", "mixture", "container", "numerics", "settle", "drop")
GUARD_INTERVAL_S = 1e-5   # the overlap guard looks this often (DESIGN 5)
FLIGHT_FRACTION = 0.005   # at most 0.5 % of the solid volume in flight (splashes) in a settled bed


@dataclass(frozen=True)
class Stage:
    name: str
    parent: str | None
    sections: tuple[str, ...]            # configuration sections the stage's result depends on
    phases: Callable[["Scene", dict], list["Phase"]]
    bodies_at_end: Callable[["Scene", dict], list[dict]] = lambda scene, parent: []
    template: str = "chained.lmp.j2"
    inherits_bodies: bool = False        # the parent's bodies carry on (same fix IDs, restored state)
    results: Callable[[ChainConfig, list, object], dict] = lambda cfg, events, history: {}
    surface_radius: Callable[[ChainConfig], float] = lambda cfg: cfg.container.radius_m
    # particles in flight this close above the bed still count for its surface: the body placed
    # there must not start inside one (default: the lifted lid or surcharge and splashes)
    surface_band: Callable[[ChainConfig], float] = lambda cfg: (4.0 * cfg.mixture.max_radius_m
                                                                + cfg.compaction().lift_m)
    timestep: Callable[[ChainConfig], TimestepChoice] | None = None   # own dt (DCP blows)
    timestep_key: str = "numerics.timestep_s"                           # the key that sets it
    # the most simulated time the stage may take (every phase to its cap), and the restart files
    # it keeps (one per phase and its final one, a checkpoint while it runs): estimate.py
    most_s: Callable[[ChainConfig], float] = lambda cfg: cfg.drop.max_time_s
    restarts_kept: Callable[[ChainConfig], int] = lambda cfg: 2
    pulse: Callable[["Scene", str], dict | None] | None = None       # load of an extended impact
    impact_restart: str = "impact"       # restart after impact N: {impact_restart}_N.restart
    stage_vars: Callable[["Scene", dict], list] = lambda scene, parent: []
    compaction: bool = False             # the lid's or the surcharge's drops
    # phases still to run after the completed ones (cfg, events, history); None: all of them in
    # one deck. A stage that decides as it goes (the LWD pulses until steady) runs its phases a
    # few at a time, each deck continuing from the last phase's restart
    more_phases: Callable[[ChainConfig, list, object], int] | None = None
    # phases that close such a stage after as many decided phases as it ran (the lid's removal,
    # the settling after the compaction): the last ones of its phase list, renumbered
    closing: Callable[[ChainConfig], int] = lambda cfg: 0

    @property
    def test(self) -> str:
        return self.name.split("-")[0]

    def moist(self, cfg: ChainConfig) -> bool:
        """Moisture on: every stage after the dry drop (report 4.2.2), or after the compaction."""
        if self.parent is None or cfg.moisture.model == "none":
            return False
        return not (self.compaction and cfg.moisture.added == "after_compaction")


STAGES: dict[str, Stage] = {}
# passes of the bed-surface search: each takes in the particles in flight within the band above
# the surface of the pass before (a splash resting on another in flight)
SURFACE_PASSES = 3


def register(*stages: Stage) -> None:
    for s in stages:
        STAGES[s.name] = s


def chain_timestep(cfg: ChainConfig) -> TimestepChoice:
    """dt of the preparation stages (DESIGN 5): Rayleigh time of the smallest particle and the
    Hertz contact at the fastest impact (the dropped column, the compaction disc)."""
    comp = cfg.compaction()
    column = cfg.mixture.count * cfg.mixture.mean_volume_m3() / (
        cfg.drop.suspended_solid_fraction * math.pi * cfg.container.radius_m**2)
    impact_speed = max(free_fall_speed(column), free_fall_speed(comp.lift_m) + comp.initial_speed_m_s)
    n = cfg.numerics
    return choose_timestep(cfg.mixture.min_radius_m, cfg.particle.material(), cfg.wall.material(),
                           impact_speed, n.rayleigh_fraction, n.steps_per_contact, n.timestep_s, n.max_timestep_s)


@dataclass
class Phase:
    """One phase of a stage's deck (a drop, an impact, a blow, a placement, a settling): what the
    deck runs, when it ends, what it places or removes and what it writes."""

    index: int
    tag: str
    what: str
    fixed: bool                          # runs its full cap (no settling test)
    min_steps: int
    max_steps: int
    max_checks: int                      # settling checks between min_steps and max_steps
    restarts: list[str]                  # what it writes at its end
    terms: tuple[str, ...] = settling.BODY_AT_REST
    body_on: dict | None = None          # the body it places (Scene.body)
    body_off: dict | None = None         # the body it takes off
    walls_after_off: tuple = ()          # LIGGGHTS: the meshes left once body_off is gone
    load: dict | None = None             # a triangular load on the newest body
    hammer: dict | None = None           # the DCP's falling hammer
    fine: dict | None = None             # history every step for a while (a blow's pulse)
    defines: list = field(default_factory=list)   # variables evaluated once at its start
    checkpoint: dict | None = None       # restarts every so often inside it
    t_start: str | None = None           # a resumed phase's start time and body height
    z_start: str | None = None
    riders: dict | None = None           # what rests on a disc's top face (lid drops)
    carried_off: dict | None = None      # what leaves with the lid
    opening_run: bool = True             # a setup before its first step
    window: object = None                # its settling window (settling.Window)
    window_state: dict | None = None     # a resumed window's values
    sums: dict = field(default_factory=dict)     # the bodies' energies summed (the audit)
    bodies: list = field(default_factory=list)   # ids of the bodies present


@dataclass
class Scene:
    """Numbers shared by every phase of one stage (DESIGN 2 and 5)."""

    cfg: ChainConfig
    timestep: TimestepChoice | None = None
    moist: bool = False                  # moisture on (every stage after the dry drop)
    atom_types: int = 0                  # of the dropped bed (0: one per size class, as a new drop)
    bed: Callable[[], tuple] | None = None   # (radii, positions) of the dropped bed, for Model I
    dt: float = 0.0
    common: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        cfg = self.cfg
        p, w = cfg.particle.material(), cfg.wall.material()
        self.timestep = self.timestep or chain_timestep(cfg)
        self.dt = self.timestep.dt_s
        pw = lammps_coeffs(p, w, cfg.contact.damping_alpha, cfg.contact.friction_wall)
        n = cfg.numerics
        self.check_steps = max(1, round(n.check_interval_s / self.dt))
        self.history_steps = max(1, round(n.history_interval_s / self.dt))
        self.moisture = (pair_moisture(cfg.moisture, self.radii(), self.dropped_bed, cfg.particle.density_kg_m3)
                         if self.moist else None)
        pair_style, pair_args = self.contact_law()
        # the reach widens the list unless bridged pairs beyond the dry list are held
        reach = self.moisture.reach_m if self.moisture and not self.moisture.held else 0.0
        self.common = {
            "granlab_version": __version__,
            "dt": self.dt,
            # a bed of one size class has one atom type: granlab/hill then uses a size-based list
            # and needs the moisture reach in the skin; with several, per-type cut-offs hold it
            "skin": (n.neighbor_skin_m or 0.2 * cfg.mixture.min_radius_m)
                    + (reach if self.particle_types == 1 else 0.0),
            **neighbour_lists(self.particle_types, bool(self.moisture and self.moisture.held)),
            "pair_style": pair_style,
            "pair_args": pair_args,
            "moisture_note": self.moisture.note if self.moisture else "none (dry)",
            "wall_args": pw.pair_args(),    # bare LAMMPS's walls (bench.py)
            "container_fix": self.container_fix("cylinder", pw),
            "base_fix": self.container_fix("plane", pw),
            "container_radius": cfg.container.radius_m,
            "gravity": GRAVITY,
            "check_steps": self.check_steps,
            "check_dt": self.check_steps * self.dt,
            "history_steps": self.history_steps,
            "guard_steps": max(1, round(GUARD_INTERVAL_S / self.dt)),
            "guard_limit": n.max_overlap_fraction,
            # splashes: particles holding this fraction of the solid may still be in flight when a
            # phase has settled
            "flight_fraction": FLIGHT_FRACTION,
            "done_marker": engine.DONE_MARKER,
            "dump_steps": self.steps(cfg.output.dump_interval_s) if cfg.output.dump_interval_s else 0,
            "bed_dump": BED_DUMP,
            "history_title": outputs.history_title(cfg.test),
            "history_print": outputs.history_print(cfg.test),
        }

    def container_fix(self, shape: str, pw) -> str:
        """The fix of one of the container's walls (container.walls): granlab/body's plane or
        cylinder under the report's ball-wall law (memo eqs. 15, 17: flat, R_eff = particle
        radius), or LAMMPS's fix wall/gran with pw's mapping (contact.py)."""
        cfg = self.cfg
        if cfg.container.walls == "granular" or self.engine != "lammps":
            where = f"zcylinder {cfg.container.radius_m!r}" if shape == "cylinder" else "zplane 0.0 NULL"
            return f"wall/gran granular {pw.pair_args()} {where}"
        form = f"cylinder {cfg.container.radius_m!r}" if shape == "cylinder" else "plane"
        return f"granlab/body {form} z 0.0 {self.contact_args('wall')}"

    def contact_args(self, material: str) -> str:
        """fix granlab/body's contact law against the particles: memo eq. 15 moduli, alpha, the wall
        friction (C.3, C.4), the overlap guard, the tangential rule, the moisture when on."""
        p, m, c = self.cfg.particle.material(), self.material(material), self.cfg.contact
        moist = " moisture pair" if self.moisture and self.cfg.moisture.body_contacts == "moist" else ""
        return (f"hertz {effective_modulus(p, m)!r} {effective_shear_modulus(p, m)!r} {c.damping_alpha!r} "
                f"{c.friction_wall!r} guard {self.cfg.numerics.max_overlap_fraction!r} "
                f"tangential {c.tangential_rule}{moist}")

    def radii(self) -> np.ndarray:
        return mixture_radii(self.cfg)[0]

    def dropped_bed(self) -> tuple:
        if self.bed is None:
            raise ConfigError("moisture.model = 'liquid_bridge' with moisture.moisture_gravimetric needs the "
                              "dropped bed (run the drop stage first) or moisture.bridge_volume_m3")
        return self.bed()

    @property
    def law_used(self) -> str:
        """The particles' contact law this stage runs, as its stage.json records it (LIGGGHTS
        translates pair granular into its own Hertz-Mindlin model: liggghts.dialect)."""
        if self.engine == "liggghts":
            return "LIGGGHTS pair gran model hertz tangential history"
        return self.common["pair_style"]

    def contact_law(self) -> tuple[str, str]:
        """pair_style and pair_coeff of the particle contacts (DESIGN 1-2): granlab/hill, the
        report's law (memo, Appendix D), unless a dry stage asks for LAMMPS granular or runs on
        LIGGGHTS (which translates pair granular into its Hertz model: liggghts.dialect)."""
        cfg = self.cfg
        p = cfg.particle.material()
        friction = self.friction_particle()
        granular = cfg.contact.pair_style == "granular" or (cfg.contact.pair_style == "auto" and self.engine != "lammps")
        if self.moisture is None and granular:
            return "granular", self.granular_args()
        style = ("granlab/hill" + (f" moisture {self.moisture.args}" if self.moisture else "")
                 + f" tangential {cfg.contact.tangential_rule}")
        return style, (f"{effective_modulus(p, p)!r} {effective_shear_modulus(p, p)!r} "
                       f"{cfg.contact.damping_alpha!r} {friction!r}")

    def friction_particle(self) -> float:
        return (self.moisture.friction if self.moisture else None) or self.cfg.contact.friction_particle

    def granular_args(self) -> str:
        """pair_coeff of LAMMPS pair granular for the particles (contact.py's mapping of the law)."""
        p = self.cfg.particle.material()
        return lammps_coeffs(p, p, self.cfg.contact.damping_alpha, self.friction_particle()).pair_args()

    def steps(self, seconds: float) -> int:
        return max(0, math.ceil(seconds / self.dt - 1e-9))

    def phase(self, index: int, tag: str, what: str, min_time: float, cap: float, restarts: list[str],
              terms: tuple[str, ...] = settling.BODY_AT_REST, fixed: bool | None = None) -> "Phase":
        """A settling phase: at least min_time, at most cap; in between it ends once the report's
        conditions ``terms`` hold over the settling window (settling.py)."""
        min_time = min(min_time, cap)
        check = self.check_steps * self.dt
        return Phase(index, tag, what, self.cfg.settle.fixed_durations if fixed is None else fixed,
                     self.steps(min_time), self.steps(cap), max(0, math.ceil((cap - min_time) / check - 1e-9)),
                     restarts, terms=terms)

    @property
    def window_checks(self) -> int:
        """Checks in the settling window (settle.window_s), at least 2."""
        return max(2, round(self.cfg.settle.window_s / (self.check_steps * self.dt)))

    def window(self, terms: tuple[str, ...], bodies: list[str]) -> settling.Window:
        s = self.cfg.settle
        return settling.window(self.window_checks, self.check_steps * self.dt, terms,
                               [self.body_ref(b, "z") for b in bodies],
                               settling.Thresholds(s.height_rate_m_s, s.velocity_rate_m_s2, s.body_speed_m_s))

    def material(self, which: str) -> Material:
        return self.cfg.particle.material() if which == "particle" else self.cfg.wall.material()

    @property
    def engine(self) -> str:
        return self.cfg.numerics.engine

    def body_ref(self, ident: str, quantity: str) -> str:
        """The deck's name of a body's quantity (bodies.BODY_VECTOR: z, vz, force, ...); on
        LIGGGHTS the body macro's variable of the same index."""
        k = bodies.index(quantity)
        return f"f_{ident}[{k}]" if self.engine == "lammps" else f"v_{ident}_{k}"

    def body(self, ident: str, shape: bodies.Shape, mass: float, z: str, vz: float, *, material: str = "wall",
             load: bool = False, sets_zref: bool = True, roles: dict[str, str] | None = None,
             floor: float | None = None, placement: str = "") -> dict:
        """A rigid body against the particles: memo eq. 15 moduli, wall friction (C.3, C.4).

        ``shape`` is its shape (bodies.Disc, bodies.Cone); ``roles`` names the deck variables the body
        drives (name -> its quantity in bodies.BODY_VECTOR). The most recently defined body drives body_*.
        ``placement`` tells apart the placements of a body placed again (the lid's impacts; on
        LIGGGHTS its mesh's fix ID, which a restart holding the same ID would put back in place).
        """
        args = (f"{shape.args} mass {mass!r} vz {vz!r} gravity {GRAVITY!r} {self.contact_args(material)}"
                + (" load v_load" if load else "") + (f" floor {floor!r}" if floor is not None else ""))
        variables = [("body_z", self.body_ref(ident, "z")), ("body_vz", self.body_ref(ident, "vz")),
                     ("body_force", self.body_ref(ident, "force"))]
        variables += [(name, self.body_ref(ident, q)) for name, q in (roles or {}).items()]
        if sets_zref:
            variables.append(("zref", self.body_ref(ident, "z")))
        out = {"id": ident, "shape": shape, "args": args, "z": z, "vz": vz, "vars": variables}
        if self.engine == "liggghts":
            out["mesh"] = self.mesh(ident, shape, mass, load, placement, material)
        return out

    def mesh(self, ident: str, shape: bodies.Shape, mass: float, load: bool, placement: str, material: str):
        """The body as a LIGGGHTS mesh and tracker atom (liggghts.MeshBody): the shape's own
        numbers; the cone's rod reaches half the suspended column above its tip (above the
        surcharge for the whole test, inside the box)."""
        from .liggghts import MeshBody, tracker_id
        dims = shape.dims + ((0.5 * suspended_column(self.cfg),) if shape.kind == "cone" else ())
        # its atom type carries its material: the steel's, or the particles' (the DCP surcharge)
        steel = self.particle_types + 1
        return MeshBody(ident, shape.kind, dims, mass, tracker_id(self.cfg), 1 if material == "particle" else steel,
                        GRAVITY, f"{ident}_{placement}" if placement else ident, loaded=load, axis=shape.axis)

    @property
    def particle_types(self) -> int:
        return self.atom_types or len(self.cfg.mixture.radii_m)

    def disc(self, comp: Compaction, z: str, roles: dict[str, str] | None = None, placement: str = "") -> dict:
        """The compaction disc (LWD lid, DCP surcharge), as wide as the cylinder."""
        shape = bodies.Disc(self.cfg.container.radius_m, comp.thickness_m)
        return self.body(comp.name, shape, comp.mass_kg, z, -comp.initial_speed_m_s, material=comp.material,
                         roles=roles, placement=placement)


def body_sums(scene: Scene, active: list[str]) -> dict[str, str]:
    """Deck expressions summed over the bodies present in a phase (the energy audit)."""
    def total(quantity: str) -> str:
        return "+".join(scene.body_ref(b, quantity) for b in active) or "0"
    return {"body_ke": total("kinetic_energy"), "body_pe": total("potential_energy")}


def mark_active_bodies(scene: Scene, phases: list[Phase], persistent: list[dict]) -> None:
    """Each phase learns which bodies are present while it runs."""
    active = [b["id"] for b in persistent]
    for p in phases:
        if p.body_on and p.body_on["id"] not in active:
            active.append(p.body_on["id"])
        p.sums = body_sums(scene, active)
        p.bodies = list(active)
        p.window = scene.window(p.terms, active)
        if p.body_off:
            active.remove(p.body_off["id"])


# ---- the stages every chain shares: dry drop and compaction by a disc ------------------------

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
    # the disc needs to fall the lift height and rebound before settling can be judged
    min_time = 2.0 * free_fall_time(c.lift_m) + 2.0 * check
    phases = []
    rider_top = f"{scene.body_ref(c.name, 'z')}+{c.thickness_m!r}"  # the disc's top face
    for i in range(1, c.max_impacts + 1):
        start = "c_surface" if i == 1 else scene.body_ref(c.name, "z")
        p = scene.phase(i, f"impact{i}", f"{c.name} drop {i} (report 4.2.2, 4.3.2)", min_time,
                        c.impact_time_s, [f"impact_{i}.restart"])
        p.body_on = scene.disc(c, f"$({start}+{c.lift_m!r})", roles, placement=f"impact{i}")
        if i > 1:
            # particles that came to rest on the disc's top face (splashes) rise with it: lifted
            # through them, the disc would enclose them (the paper DCP bed, impact 5)
            p.riders = {"top": rider_top, "lift": c.lift_m}
        phases.append(p)
    n = c.max_impacts
    if not c.stays:
        # the lid lifted off the bed; what rests on its top face leaves with it (left behind, a
        # stone on the surface would seat the plate on itself)
        off = scene.phase(n + 1, "lid_off", f"{c.name} lifted off the bed", 0.0, 0.0, ["lid_off.restart"])
        off.fixed = True    # no time passes: the removal itself
        off.body_off = phases[-1].body_on
        off.carried_off = {"top": rider_top, "lift": None}
        phases.append(off)
    what = f"{c.name} left on the bed, bed settles" if c.stays else "bed settles"
    # the bed settles as after the drop (report 4.2.2: "allow the system to settle once again"),
    # the DCP surcharge on it at rest too
    phases.append(scene.phase(len(phases) + 1, "settle", what, 2.0 * check, max(c.settle_time_s, 2.0 * check),
                              ["settled.restart", FINAL_RESTART], terms=settling.BED_AT_REST + (settling.BODY,)))
    return phases


def compaction_most_s(cfg: ChainConfig) -> float:
    """Every disc drop the compaction may run, each to its cap, and the settling to its cap."""
    c = cfg.compaction()
    return c.max_impacts * c.impact_time_s + c.settle_time_s


def compaction_restarts(cfg: ChainConfig) -> int:
    return cfg.compaction().max_impacts + 3    # the drops', the lid's removal, the settled bed, final


def compact_closing(cfg: ChainConfig) -> int:
    """The phases after the last disc drop: the lid's removal (LWD) and the settling."""
    return 1 if cfg.compaction().stays else 2


def more_disc_impacts(cfg: ChainConfig, events: list[dict], history) -> int:
    """Drops still to run after the completed ones: report 4.2.2 / 7.2.1, at least four impacts
    "to ensure the system is sufficiently compacted"; DESIGN 3: until the solid fraction grows
    by less than compaction.growth_tolerance per impact."""
    c, done = cfg.compaction(), len(events)
    if done < c.impacts:
        return c.impacts - done
    if done >= c.max_impacts:
        return 0
    return 0 if analysis.compacted([e["solid_fraction"] for e in events], c.growth_tolerance) else 1


def drop_results(cfg: ChainConfig, events: list[dict], history) -> dict:
    """The dropped bed has one atom type per size class (older drops: one type)."""
    return {"atom_types": len(cfg.mixture.radii_m)}


def drop_summary(res: dict, test: str) -> dict:
    """Fill height and solid fraction after the dry drop (report 4.2.1, 4.3.1)."""
    drop = res.get(f"{test}-drop")
    return {"fill_height_after_drop_m": drop["surface_m"],
            "solid_fraction_after_drop": drop["solid_fraction"]} if drop else {}


def compact_results(cfg: ChainConfig, events: list[dict], history) -> dict:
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


BODY_Z_NOW = "$(v_body_z:%.12g)"  # the body's height when the deck reaches this line


def triangle(peak: float, rise: float, fall: float, t0: str, z0: str) -> dict:
    """The triangular load pulse of report 4.2.4 / 4.3.4, starting at t0."""
    return {"peak": peak, "rise": rise, "fall": fall, "t0": t0, "z0": z0, "vars": []}


# ---- manifests ------------------------------------------------------------------------------

# settings that change how a run is kept, not its results: not part of a stage's inputs
NOT_INPUTS = {"numerics": ("checkpoint_interval_s", "accept_small_scene")}


def stage_inputs(cfg: ChainConfig, stage: Stage) -> dict:
    full = as_dict(cfg)
    sections = [k for k in stage.sections if k != "moisture" or stage.moist(cfg)]
    if cfg.replica.stage == stage.name:     # a replica's disturbed stage (the ones before are the run's)
        sections.append("replica")
    inputs = {k: {key: v for key, v in full[k].items() if key not in NOT_INPUTS.get(k, ())} for k in sections}
    return migrations.without_added_keys(inputs)


def recorded_inputs(rec: dict) -> dict | None:
    """A manifest's inputs as this version states them (migrations.without_added_keys: a run made
    while such a key was stated stays valid)."""
    inputs = rec.get("inputs")
    return None if inputs is None else migrations.without_added_keys(inputs)


def manifest(stage_dir: Path) -> dict | None:
    path = stage_dir / "stage.json"
    return read_json(path) if path.exists() else None


def complete_with(rundir: Path, cfg: ChainConfig, name: str) -> dict | None:
    """The stage's manifest if it is complete with the inputs this configuration gives it."""
    man = manifest(rundir / name)
    return man if man and man.get("status") == "complete" and recorded_inputs(man) == stage_inputs(cfg, STAGES[name]) else None


def check_parent(rundir: Path, stage: Stage, cfg: ChainConfig) -> dict:
    """The parent's manifest, after checking it is complete, unedited and made with these inputs."""
    if stage.parent is None:
        return {}
    pdir = rundir / stage.parent
    man = manifest(pdir)
    how = f"run 'granlab stage {stage.parent} --run {rundir}' first"
    if man is None:
        raise StageOrderError(f"stage {stage.name} needs {stage.parent}, which is missing in {rundir}; {how}")
    if man.get("status") != "complete":
        raise StageOrderError(f"stage {stage.name} needs {stage.parent}, which is {man.get('status')} in "
                              f"{rundir}; {how}")
    expected = stage_inputs(cfg, STAGES[stage.parent])
    changed = diff_keys(recorded_inputs(man), expected)
    if changed:
        raise StageOrderError(f"stage {stage.name}: {stage.parent} in {rundir} was made with different "
                              f"parameters: {'; '.join(changed[:5])}; rerun {stage.parent} or use a new --run")
    restart = pdir / FINAL_RESTART
    if not restart.exists() or sha256_file(restart) != man["final_restart_sha256"]:
        raise StageOrderError(f"stage {stage.name}: {restart} is missing or was changed after "
                              f"{stage.parent} completed; rerun {stage.parent}")
    return man


# ---- running --------------------------------------------------------------------------------

@dataclass(frozen=True)
class StageResult:
    name: str
    stage_dir: Path
    manifest: dict
    skipped: bool = False


def prepare(stage: Stage, scene: Scene, parent: dict, extend_s: float = 0.0,
            own: dict | None = None, resume: int = 0, checkpoint: dict | None = None,
            upto: int | None = None, closing_after: int | None = None) -> dict[str, str]:
    """Every file the stage needs in its directory, as text, before anything runs (dry runs, tests).

    ``resume = k`` continues a killed run of the stage (or its own last deck) after its k-th
    phase, from that phase's restart in the stage's own directory; with ``checkpoint`` (a
    checkpoint.json record) from inside phase k + 1. ``upto``: the deck ends after that phase
    (default: the stage's first decision, all phases for most stages); ``closing_after = n``:
    the stage's closing phases follow its n-th (Stage.closing)."""
    cfg = scene.cfg
    files: dict[str, str] = {}
    ctx = dict(scene.common, stage=stage.name, plugin_path=str(plugin_path()),
               surface_radius=stage.surface_radius(cfg), surface_band=stage.surface_band(cfg),
               surface_passes=surface_passes(SURFACE_PASSES),
               history_mode="append" if extend_s or resume or checkpoint else "file",
               # a deck that continues the stage adds its frames to the stage's dump
               dump_append=" append yes" if extend_s or resume or checkpoint else "")
    rmax = cfg.mixture.max_radius_m
    half = cfg.container.radius_m + 2.0 * rmax
    restarted = bool(extend_s or resume or checkpoint)
    fresh_drop = stage.parent is None and not restarted
    if fresh_drop:
        files["particles.data"], column = suspended_particles(cfg, half)
        ctx["zcap"] = column + 2.0 * rmax
        ctx["data_file"] = "particles.data"
    else:
        start = own or parent
        # splash height: above the settled bed, or (resuming the drop itself) above its column
        ctx["zcap"] = (1.5 * start["results"]["surface_m"] + cfg.compaction().lift_m if start
                       else suspended_column(cfg)) + 2.0 * rmax
        ctx["parent_restart"] = FINAL_RESTART if extend_s else f"../{stage.parent}/{FINAL_RESTART}"
    # what carries over from the state we start from: its bodies (same fix IDs, restored from
    # the restart) and its stage-level variables
    if extend_s:
        ctx["persistent_bodies"] = stage.bodies_at_end(scene, own)
        ctx["stage_vars"] = stage.stage_vars(scene, own)
        ctx["phases"] = [extension_phase(stage, scene, own, extend_s)]
    else:
        before = STAGES[stage.parent] if stage.inherits_bodies else None
        ctx["persistent_bodies"] = before.bodies_at_end(scene, parent) if before else []
        ctx["stage_vars"] = before.stage_vars(scene, parent) if before else []
        ctx["phases"] = stage.phases(scene, parent)
        if closing_after is not None:
            ctx["phases"] = closed_after(ctx["phases"], closing_after, stage.closing(cfg))
    mark_active_bodies(scene, ctx["phases"], ctx["persistent_bodies"])
    mark_checkpoints(ctx["phases"], scene)
    files[progress.PLAN] = plan(ctx["phases"], ctx["persistent_bodies"], scene.dt)
    if not extend_s:
        ctx["phases"] = ending_at(ctx["phases"], upto if upto is not None else first_deck(stage, cfg))
    if resume or checkpoint:
        done = ctx["phases"][:resume]
        ctx["persistent_bodies"] = bodies_after(done, ctx["persistent_bodies"])
        ctx["parent_restart"] = checkpoint["restart"] if checkpoint else done[-1].restarts[0]
        ctx["phases"] = ctx["phases"][resume:]
        if checkpoint:
            ctx["phases"][0] = resumed_phase(ctx["phases"][0], checkpoint, scene)
    # a replica's stage starts from its parent's bed with every particle moved (config.ReplicaSection);
    # its own restarts already hold the moved bed
    ctx["disturbance"] = (disturbance(cfg.replica) if cfg.replica.stage == stage.name and not restarted else None)
    ctx.update(engine_context(scene, fresh_drop, ctx["zcap"]))
    if scene.engine == "liggghts":
        from . import liggghts
        if fresh_drop:
            files["particles.data"] = liggghts.stage_data(files["particles.data"], scene.particle_types)
        files.update(liggghts.place_meshes(ctx["phases"], ctx["persistent_bodies"]))
    deck = render(stage.template if not restarted else "chained.lmp.j2", ctx)
    files[DECK] = deck if scene.engine == "lammps" else liggghts.dialect(deck)
    return files


def disturbance(r) -> dict:
    """The deck's moves of a replica's starting bed: each coordinate by amplitude_m times a
    uniform deviate in [-1, 1], its own seed per direction (LAMMPS's atom-style random(); the
    moves depend on the ranks' split of the atoms, not only on the seed)."""
    return {"amplitude": r.amplitude_m, "moves": [(c, 3 * r.seed + k) for k, c in enumerate("xyz")]}


def first_deck(stage: Stage, cfg: ChainConfig) -> int:
    """How many phases a fresh deck runs: all of them, or as many as the stage asks for before
    any result of its own."""
    return stage.more_phases(cfg, [], None) if stage.more_phases else 10**6


def closed_after(phases: list[Phase], n: int, closing: int) -> list[Phase]:
    """The first n phases, then the closing ones (the last ``closing`` of the list) numbered on.
    A closing phase that takes a body off takes the placement the first n made last (the lid of
    the last impact run, not of the last one the stage could have run: on LIGGGHTS each
    placement is its own mesh)."""
    head, tail = phases[:n], phases[len(phases) - closing:]

    def placed_last(body: dict | None) -> dict | None:
        if body is None:
            return None
        return next((p.body_on for p in reversed(head) if p.body_on and p.body_on["id"] == body["id"]),
                    body)

    return head + [dataclasses.replace(p, index=n + 1 + k, body_off=placed_last(p.body_off))
                   for k, p in enumerate(tail)]


def phases_run(stage: Stage, cfg: ChainConfig, phases: list[Phase], events: list[dict]) -> list[Phase]:
    """The phase list the completed events belong to: closed after the decided phases once a
    closing phase has run."""
    closing = stage.closing(cfg)
    tags = {p.tag for p in phases[len(phases) - closing:]} if closing else set()
    decided = next((k for k, e in enumerate(events) if e["tag"] in tags), None)
    return phases if decided is None else closed_after(phases, decided, closing)


def next_deck(stage: Stage, cfg: ChainConfig, phases: list[Phase], events: list[dict], history) -> tuple[int, int | None]:
    """For a stage that decides as it goes: how many phases it has run when the next deck ends,
    and, once it closes, after how many decided phases (Stage.more_phases, Stage.closing)."""
    closing = stage.closing(cfg)
    run = phases_run(stage, cfg, phases, events)
    if run is not phases:    # closing: the rest of the closing phases
        decided = len(run) - closing
        return decided + closing, decided
    more = stage.more_phases(cfg, events, history)
    if more or not closing:
        return len(events) + more, None
    return len(events) + closing, len(events)


def ending_at(phases: list[Phase], upto: int) -> list[Phase]:
    """The phases up to ``upto``; the last one run writes the stage's final restart."""
    phases = phases[:upto]
    last = phases[-1]
    if FINAL_RESTART not in last.restarts:
        phases[-1] = dataclasses.replace(last, restarts=last.restarts + [FINAL_RESTART])
    return phases


def neighbour_lists(atom_types: int, held_bridges: bool) -> dict:
    """LAMMPS neighbour and ghost style (issues 7, 4). A bed of several size classes bins its
    neighbours and sends its ghosts per atom type ('neighbor multi', 'comm_modify mode multi'): a
    small particle's ghost layer is its own largest touching distance, not the largest
    particle's (paper DCP bed, 2 ranks: 2434 ghosts per rank instead of 3538), and a list with
    the moisture reach is built in 26 ms instead of 38 on the paper LWD bed (1 rank). Resumes
    continue bit for bit on 1 and 2 ranks (a second setup at the resume point would not: see
    resumed_phase). One type, or bridges held beyond the dry list (partners are ghosts out to
    the moisture reach, which the per-type ghost cut-offs would not carry): one bin size, one
    ghost cut-off."""
    multi = atom_types > 1 and not held_bridges
    return {"neighbor_style": "multi" if multi else "bin", "comm_mode": "multi" if multi else "single"}


def engine_context(scene: Scene, fresh_drop: bool, zcap: float) -> dict:
    """What the deck templates take from the engine: its base template and body macros, the
    group of the particles and their contact count (LAMMPS: granlab/guard's), the MPI
    decomposition (a falling column or a settled bed; LIGGGHTS runs on one rank)."""
    if scene.engine == "liggghts":
        from .liggghts import stage_context
        return stage_context(scene.cfg, scene.particle_types, fresh_drop, 0.5 * zcap)
    return {"base_template": "base.lmp.j2", "body_macros": "macros.lmp.j2", "particles": "all",
            "contacts": "f_guard", "radius": "radius", "dump_time": " time yes", "restart_keeps_store_state": True,
            # every stage split across the cylinder (x-y): the height split of a settled bed is
            # faster on bare LAMMPS (benchmarks/rank_speedup.py --split bed) but a 2-rank chain
            # split that way expanded its bed during compaction (not found why; decks.BED_SPLIT)
            "check_pre": "pre no ", "processors": COLUMN_SPLIT}


def plan(phases: list[Phase], persistent: list[dict], dt: float) -> str:
    """plan.json: the phases a deck runs (caps, bodies present) and the bodies' shapes, for the
    progress line and the body meshes of the viewer output."""
    present = persistent + [p.body_on for p in phases if p.body_on]
    return json.dumps({"phases": [{"index": p.index, "what": p.what, "max_s": p.max_steps * dt,
                                   "bodies": p.bodies} for p in phases],
                       "shapes": {b["id"]: b["shape"].args for b in present}})


def checkpointable(p: Phase) -> bool:
    """A settling phase whose state is all in a restart: no body placed, no load, nothing evaluated
    once at its start (the drop, the settling after compaction)."""
    return not (p.fixed or p.body_on or p.body_off or p.load or p.hammer or p.fine
                or p.defines)


def mark_checkpoints(phases: list[Phase], scene: Scene) -> None:
    every = scene.cfg.numerics.checkpoint_interval_s
    for p in phases:
        if every > 0 and checkpointable(p):
            p.checkpoint = {"every": max(1, round(every / (scene.check_steps * scene.dt))), "previous": None}


def resumed_phase(p: Phase, ck: dict, scene: Scene) -> Phase:
    """Phase p continued from its checkpoint: what is left of its minimum time and of its checks;
    it keeps its start time and body height for its event."""
    left = max(0, p.min_steps - scene.steps(ck["t_s"] - ck["t_start_s"]))
    return dataclasses.replace(p, min_steps=left, max_checks=max(0, p.max_checks - ck["checks"]),
                checkpoint=dict(p.checkpoint, previous=ck["restart"]),
                t_start=repr(ck["t_start_s"]), z_start=repr(ck["body_z_start_m"]),
                # the settling window goes on as it was (a checkpoint written before the window
                # was kept starts a new one)
                window_state=ck.get("window"),
                # checkpoints come after the minimum time: the deck's opening setup stands for the
                # one the uninterrupted run did after writing it. A second setup there changes the
                # order in which per-type bins sum the forces (measured: 7e-18 N at once, a tiny
                # drop 0.16 m apart at its end); with one setup resumes continue bit for bit.
                opening_run=left > 0)


def bodies_after(phases: list[Phase], persistent: list[dict]) -> list[dict]:
    """The bodies present after these phases (each as last defined): they carry on from a restart."""
    active = {b["id"]: b for b in persistent}
    for p in phases:
        if p.body_on:
            active[p.body_on["id"]] = p.body_on
        if p.body_off:
            active.pop(p.body_off["id"], None)
    # their state (z, vz, history) comes from the restart; z here is only a placeholder
    return [dict(b, z="0.0") for b in active.values()]


def suspended_column(cfg: ChainConfig) -> float:
    """Height of the suspended column of the drop (report 4.2.1; the drop's splash height)."""
    return column_height(mixture_radii(cfg)[0], cfg.container.radius_m, cfg.drop.suspended_solid_fraction)


def mixture_radii(cfg: ChainConfig) -> tuple[np.ndarray, np.random.Generator]:
    """The particles' radii of the run's seed (report 4.2.1), and the generator after drawing them
    (the suspended packing goes on with it)."""
    m = cfg.mixture
    rng = np.random.default_rng(cfg.numerics.seed)
    return sample_radii(rng, m.counts(), m.radii_m, m.polydispersity), rng


def extension_phase(stage: Stage, scene: Scene, own: dict, seconds: float) -> Phase:
    """Continue the stage's last phase for ``seconds`` (PFC: restore; cycle N; save)."""
    last = own["events"][-1]
    p = scene.phase(last["phase"], "extend", f"extension of {last['tag']} by {seconds} s", seconds, seconds,
                    [FINAL_RESTART], fixed=True)
    if stage.pulse is not None:
        # the impact goes on: its load keeps its start time (zero after the pulse), its restart
        # is rewritten
        p.restarts = [f"{stage.impact_restart}_{last['phase']}.restart", FINAL_RESTART]
        p.load = stage.pulse(scene, repr(last["t_start_s"]), repr(last["body_z_start_m"]))
    return p


def suspended_particles(cfg: ChainConfig, half_width: float) -> tuple[str, float]:
    """LAMMPS data file of the suspended packing (report 4.2.1, 4.3.1) and the column height."""
    m = cfg.mixture
    radii, rng = mixture_radii(cfg)
    s = suspend(rng, radii, cfg.container.radius_m, cfg.drop.suspended_solid_fraction,
                gap_m=0.05 * m.min_radius_m, speed_m_s=cfg.drop.initial_speed_m_s)
    rmax = m.max_radius_m
    zhi = 2.0 * s.column_height_m + 0.2
    types = size_class(s.radius, m.radii_m)
    lines = [f"granlab suspended packing seed {cfg.numerics.seed} (SI units; one atom type per size class)", "",
             f"{len(radii)} atoms", f"{len(m.radii_m)} atom types", "",
             f"{-half_width!r} {half_width!r} xlo xhi", f"{-half_width!r} {half_width!r} ylo yhi",
             f"{-2.0 * rmax!r} {zhi!r} zlo zhi", "", "Atoms # sphere", ""]
    rho = cfg.particle.density_kg_m3
    lines += [f"{i + 1} {t} {2.0 * r!r} {rho!r} {x!r} {y!r} {z!r}"
              for i, (t, r, (x, y, z)) in enumerate(zip(types.tolist(), s.radius.tolist(), s.position.tolist()))]
    lines += ["", "Velocities", ""]
    lines += [f"{i + 1} {vx!r} {vy!r} {vz!r} 0 0 0" for i, (vx, vy, vz) in enumerate(s.velocity.tolist())]
    return "\n".join(lines) + "\n", s.column_height_m


BED_DUMP = "bed.dump"   # every stage's final particles: id radius x y z (Model I, viewing)


def read_bed(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Radii and positions of a stage's final particles (its bed.dump; for a stage made before
    granlab wrote one, from its final restart)."""
    if not path.exists():
        restart = path.parent / FINAL_RESTART
        if not restart.exists():
            raise StageOrderError(f"{path} is missing: rerun the stage {path.parent.name}")
        with tempfile.TemporaryDirectory() as tmp:
            deck = (f"atom_style sphere\nread_restart {str(restart)!r}\nwrite_dump all custom bed.dump id radius "
                    f"x y z modify sort id\nprint \"{engine.DONE_MARKER}\"\n")
            (Path(tmp) / DECK).write_text(deck)
            engine.run_deck("bed", Path(tmp), DECK, engine.Launch(np=2))
            return read_bed(Path(tmp) / BED_DUMP)
    bed = dumps.last_frame(path)
    return bed.column("radius"), bed.columns_of("x", "y", "z")


def size_class(radius: np.ndarray, nominal: tuple[float, ...]) -> np.ndarray:
    """Atom type of each particle: 1 + the index of the nearest nominal radius (mixture.radii_m).
    Types let granlab/hill give each pair of classes its own neighbour cut-off (moisture reach)."""
    r = np.asarray(nominal, dtype=float)
    return 1 + np.argmin(np.abs(radius[:, None] / r[None, :] - 1.0), axis=1)


def stage_scene(stage: Stage, cfg: ChainConfig, rundir: Path | None = None) -> Scene:
    """The scene of a stage: its own time step (blows), moisture after the dry drop (its decks
    are the same on any number of MPI ranks)."""
    drop_dir = rundir / f"{stage.test}-drop" if rundir is not None else None
    drop = manifest(drop_dir) if drop_dir is not None and stage.parent else None
    return Scene(cfg, stage.timestep(cfg) if stage.timestep else None, moist=stage.moist(cfg),
                 atom_types=(drop or {}).get("results", {}).get("atom_types", 1) if drop else 0,
                 bed=(lambda: read_bed(drop_dir / BED_DUMP)) if drop_dir is not None else None)


def surface_passes(n: int) -> list[tuple[int, str, str]]:
    """(pass, the surface it starts from, its compute) of the bed-surface search; the last is
    c_surface."""
    return [(k, "v_surface_rest" if k == 1 else f"v_surface{k - 1}", "surface" if k == n else f"surface{k}")
            for k in range(1, n + 1)]


def stage_results(stage: Stage, cfg: ChainConfig, events: list[dict], history) -> dict:
    """The stage's key numbers, from the deck's own events and its history. A phase that ended
    by its cap is named (``ended_by_cap``) and warned of: what follows it was not at rest."""
    last = events[-1]
    capped = settling.capped_phases(events)
    res = {"surface_m": last["surface_m"], "solid_fraction": last["solid_fraction"],
           "end_reasons": [e["reason"] for e in events], "t_end_s": last["t_end_s"],
           "at_rest": not capped, "ended_by_cap": [e["tag"] for e in capped]}
    for e in capped:
        warnings.warn(f"{stage.name}: phase {e['tag']} ended by its cap at t = {e['t_end_s']:.4g} s before the "
                      f"report's settling conditions held over the last {cfg.settle.window_s:g} s"
                      f"{settling.describe_rates(e.get('rates'))}; what follows it is not at rest: raise "
                      f"{settling.cap_key(stage.name, e['tag'], cfg.compaction().section)}")
    return dict(res, **stage.results(cfg, events, history))


def run_stage(rundir: Path, name: str, cfg: ChainConfig, launch: engine.Launch, extend_s: float = 0.0,
              on_start=None) -> StageResult:
    """Run one stage into its directory; the warnings it raised are kept in its manifest (status,
    report) and shown as usual. ``on_start()`` is called once the stage's inputs are checked and
    its decks render, before anything is written into the run directory."""
    caught: list = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            return _run_stage(rundir, name, cfg, launch, extend_s, caught, on_start)
    finally:   # outside the catch: shown as usual
        for w in caught:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def _run_stage(rundir: Path, name: str, cfg: ChainConfig, launch: engine.Launch, extend_s: float,
               caught: list, on_start=None) -> StageResult:
    stage = STAGES[name]
    parent = check_parent(rundir, stage, cfg)
    scene = stage_scene(stage, cfg, rundir)
    final_dir = rundir / name
    own = manifest(final_dir)
    if extend_s:
        if own is None or own.get("status") != "complete":
            raise StageOrderError(f"--extend: stage {name} is not complete in {rundir}; run it first")
        changed = diff_keys(recorded_inputs(own), stage_inputs(cfg, stage))
        if changed:
            raise StageOrderError(f"--extend: stage {name} was made with different parameters: "
                                  f"{'; '.join(changed[:5])}")
    prepare(stage, scene, parent)    # every number renders (a non-finite one is refused) before a write
    rundir.mkdir(parents=True, exist_ok=True)
    if on_start:
        on_start()
    inputs = stage_inputs(cfg, stage)
    resumed = None if extend_s else resume_point(rundir, stage, scene, parent, inputs)
    for stale in rundir.glob(f".{name}.*"):  # scratch left by a killed run of this stage
        if resumed is None or stale != resumed.work:
            shutil.rmtree(stale, ignore_errors=True)
    resumed = resumed or ResumePoint(Path(tempfile.mkdtemp(dir=rundir, prefix=f".{name}.")), 0, 0.0, None)
    work, done, spent = resumed.work, resumed.done, resumed.spent_s
    try:
        if extend_s:
            shutil.copytree(final_dir, work, dirs_exist_ok=True)
        started = time.time()
        status = {"stage": name, "status": "running", "started": started, "pid": os.getpid(),
                  "launch": launch.describe(cfg.numerics.engine),
                  "inputs": inputs, "parent_final_restart_sha256": parent.get("final_restart_sha256"),
                  "extend": bool(extend_s), "wall_before_s": spent, "resumed_after_phases": done,
                  "resumed_at_s": resumed.checkpoint["t_s"] if resumed.checkpoint else None}
        write_json(work / "stage.json", dict(own or {}, **status))
        run_decks(stage, scene, parent, work, launch, extend_s, own, done, resumed.checkpoint)
        wall = time.time() - started + spent
        history = outputs.parse_history(work, stage.test)
        bad = analysis.check_finite(history)
        if bad:
            raise InstabilityError(f"stage {name}: {bad} became NaN or infinite near t = "
                                   f"{history['time_s'].iloc[-1]:.6g} s; lower numerics.timestep_s")
        outputs.write_history_csv(work, history)
        if cfg.output.dump_interval_s:
            viewing.write_body_meshes(work, stage.test, cfg.container.radius_m, history)
        if cfg.output.snapshot:
            picture(work, rundir / stage.parent if stage.parent else None, cfg, name)
        events = outputs.parse_events(work)
        results = stage_results(stage, cfg, events, history)
        if results.get("unstable"):
            raise InstabilityError(f"stage {name}: {results['unstable']}")
        man = {
            "stage": name, "status": "complete", "parent": stage.parent,
            "parent_final_restart_sha256": parent.get("final_restart_sha256"),
            "inputs": stage_inputs(cfg, stage),
            "final_restart_sha256": sha256_file(work / FINAL_RESTART),
            "granlab_version": __version__, "lammps_version": engine.lammps_version(),
            "engine": engine.engine_version(cfg.numerics.engine),
            "seed": cfg.numerics.seed, "timestep_s": scene.dt, "timestep_source": scene.timestep.source,
            "rayleigh_time_s": scene.timestep.rayleigh_s, "contact_time_s": scene.timestep.contact_time_s,
            "launch": launch.describe(cfg.numerics.engine), "events": events, "contact_law": scene.law_used,
            "container_walls": cfg.container.walls,
            "wall_time_s": wall + ((own or {}).get("wall_time_s", 0.0) if extend_s else 0.0),
            "extensions_s": ((own or {}).get("extensions_s", []) + [extend_s]) if extend_s else [],
            "resumed_after_phases": done,
            "resumed_at_s": status["resumed_at_s"],
            "warnings": sorted({str(w.message) for w in caught}),
            "results": results,
        }
        write_json(work / "stage.json", man)
        _swap_in(work, final_dir)
    except (LammpsRunError, InstabilityError) as exc:
        # keep what LAMMPS wrote for the user, beside (not over) the last good stage directory
        failed = rundir / f"{name}.failed"
        shutil.rmtree(failed, ignore_errors=True)
        work.rename(failed)
        if isinstance(exc, InstabilityError):
            raise InstabilityError(f"{exc} (outputs kept in {failed})") from None
        cause = unstable_cause(exc.error_line, scene.dt, stage.timestep_key)
        if cause:
            raise InstabilityError(f"stage {name}: {cause} (the log is in {failed / 'log.lammps'})") from None
        raise LammpsRunError(name, exc.error_line, str(failed / "log.lammps"), engine=exc.engine) from None
    except Exception:
        shutil.rmtree(work, ignore_errors=True)
        raise
    # KeyboardInterrupt / SystemExit: the scratch directory stays, with its checkpoints, and the
    # same command resumes it
    return StageResult(name, final_dir, man)


def run_decks(stage: Stage, scene: Scene, parent: dict, work: Path, launch: engine.Launch, extend_s: float,
              own: dict | None, done: int, checkpoint: dict | None) -> None:
    """The stage's deck in its scratch directory; for a stage that decides as it goes
    (Stage.more_phases), the next decks after it, each continuing from the last phase's restart,
    until the stage asks for no more phases (and has run its closing ones, Stage.closing)."""
    cfg = scene.cfg
    if stage.more_phases is None or extend_s:
        run_one_deck(stage, scene, work, launch, prepare(stage, scene, parent, extend_s, own, resume=done,
                                                          checkpoint=checkpoint))
        return
    phases = stage.phases(scene, parent)
    ran = False
    events, history = own_results(work, stage) if done else ([], None)
    while True:
        upto, closing_after = next_deck(stage, cfg, phases, events, history)
        if upto <= done:
            if not ran:
                # killed after its last phase's restart: that is the final state (a final
                # restart there may be an earlier deck's)
                last = phases_run(stage, cfg, phases, events)[done - 1].restarts[0]
                tmp = work / (FINAL_RESTART + ".tmp")
                shutil.copyfile(work / last, tmp)
                tmp.replace(work / FINAL_RESTART)
            return
        run_one_deck(stage, scene, work, launch, prepare(stage, scene, parent, extend_s, own, resume=done,
                                                          checkpoint=checkpoint, upto=upto,
                                                          closing_after=closing_after))
        ran, checkpoint = True, None
        events, history = own_results(work, stage)
        done = len(events)


def run_one_deck(stage: Stage, scene: Scene, work: Path, launch: engine.Launch, files: dict[str, str]) -> None:
    for fname, text in files.items():
        atomic_write_text(work / fname, text)
    with progress.watch(stage.name, work):
        engine.run_stage_deck(scene.cfg.numerics.engine, stage.name, work, DECK, launch)


def own_results(work: Path, stage: Stage) -> tuple[list[dict], object]:
    """The completed phases' events and the history so far, in the stage's scratch directory."""
    return outputs.parse_events(work), outputs.parse_history(work, stage.test)


@dataclass(frozen=True)
class ResumePoint:
    work: Path               # the killed run's scratch directory
    done: int                # phases (impacts, blows) it completed, with their restarts
    spent_s: float           # wall time it had spent up to the state resumed from
    checkpoint: dict | None  # a checkpoint inside phase done + 1, if it wrote one


def picture(work: Path, parent_dir: Path | None, cfg: ChainConfig, name: str) -> None:
    """snapshot.png of the stage's bed; a failure to draw is a warning, not a failed stage."""
    from .snapshot import draw
    try:
        draw(work, parent_dir, cfg.container.radius_m, f"{name}: cut through the cylinder's axis")
    except Exception as exc:  # noqa: BLE001 - matplotlib or a missing dump: the results stand
        warnings.warn(f"{name}: no snapshot.png ({exc})")


def resume_point(rundir: Path, stage: Stage, scene: Scene, parent: dict, inputs: dict) -> ResumePoint | None:
    """A killed run of this stage that can continue from its last completed phase or checkpoint.

    Only a run with the same inputs and parent restart qualifies; its events and history are
    cut back to the end of the last completed phase (whatever came after is recomputed)."""
    phases = stage.phases(scene, parent)
    for work in sorted(rundir.glob(f".{stage.name}.*")):
        rec = read_json(work / "stage.json") if (work / "stage.json").exists() else {}
        if (rec.get("status") != "running" or rec.get("extend") or recorded_inputs(rec) != inputs
                or rec.get("parent_final_restart_sha256") != parent.get("final_restart_sha256")):
            continue
        events = (work / "events.jsonl").read_text().splitlines() if (work / "events.jsonl").exists() else []
        parsed = outputs.complete_events(events)
        run = phases_run(stage, scene.cfg, phases, parsed)
        done = 0
        for phase, _ in zip(run, parsed):
            # a phase that evaluates variables once (the cone's release height) is not resumed past
            if phase.defines or not (work / phase.restarts[0]).exists():
                break
            done += 1
        ck = read_json(work / "checkpoint.json") if (work / "checkpoint.json").exists() else None
        if ck:
            ck["restart"] = f"checkpoint_{ck['step']}.restart"  # as the deck names it
        if not (ck and done < len(run) and ck["phase"] == run[done].index and ck["tag"] == run[done].tag
                and (work / ck["restart"]).exists()):
            ck = None
        if done == 0 and ck is None:
            continue
        t_end = ck["t_s"] if ck else json.loads(events[done - 1])["t_end_s"]
        atomic_write_text(work / "events.jsonl", "".join(e + "\n" for e in events[:done]))
        cut_history(work / "history.txt", t_end)
        restart = work / (ck["restart"] if ck else run[done - 1].restarts[0])
        spent = rec.get("wall_before_s", 0.0) + max(0.0, restart.stat().st_mtime - rec.get("started", 0.0))
        return ResumePoint(work, done, spent, ck)
    return None


def cut_history(path: Path, t_end: float) -> None:
    """Keep the title and the complete history rows up to t_end (the rest is recomputed)."""
    lines = path.read_text().splitlines()
    width = len(lines[0].lstrip("# ").split()) if lines else 0
    keep = [ln for ln in lines if ln.startswith("#") or
            (len(ln.split()) == width and float(ln.split()[1]) <= t_end + 1e-12)]
    atomic_write_text(path, "\n".join(keep) + "\n")


def unstable_cause(error_line: str, dt: float, key: str = "numerics.timestep_s") -> str | None:
    """The DESIGN 5 instabilities LAMMPS stops on (an overlap guard, particles lost from the box),
    with the key that lowers this stage's time step ``dt``."""
    what = without_source(error_line.split("ERROR:", 1)[-1].strip())
    remedy = f"lower the time step: {key} below the {dt:.4g} s this stage used" + (
        ", or a smaller numerics.rayleigh_fraction or numerics.max_timestep_s" if key.startswith("numerics.") else "")
    if "unstable:" in error_line:
        return f"{what.removesuffix('; lower the time step')}; {remedy}"
    if "halt condition for fix-id leak" in error_line:
        return f"particles left the container through its wall or base ({what}); {remedy}"
    if "Lost atoms" in error_line:
        return f"particles left the container ({what}); {remedy}"
    return None


def _swap_in(work: Path, final_dir: Path) -> None:
    """Replace final_dir by work; the old directory is removed only after the new one is in place."""
    old = None
    if final_dir.exists():
        old = final_dir.with_name(f".{final_dir.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        final_dir.rename(old)
    work.rename(final_dir)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
