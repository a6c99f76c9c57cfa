"""The typed model of a stage (report 4.2, 4.3, Appendix C): a Stage (its parent, the sections
its result depends on, how it builds its phases and reads its results), its Phases and what they
place (Body, Pulse, Hammer, Riders, Checkpoint), and the Scene, which computes every number a
stage's deck needs from the configuration (time step, contact law, neighbour lists, checks)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from granlab import __version__
from granlab.physics import settling
from granlab.engines import bodies, formats, lammps
from granlab.outputs import tables as outputs
from granlab.config.chain import ChainConfig, Compaction
from granlab.physics.contact import Material, effective_modulus, effective_shear_modulus, lammps_coeffs
from granlab.errors import ConfigError, StageOrderError
from granlab.physics.mixture import column_height, sample_radii
from granlab.physics.moisture import PairMoisture, pair_moisture
from granlab.physics.numerics import GRAVITY, TimestepChoice, choose_timestep, FreeFall
from granlab.engines.liggghts import MeshBody, tracker_id


DECK = "deck.lmp"
PLAN = "plan.json"   # the phases a deck will run, with their caps (chain.deck.plan; the progress line)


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
    bodies_at_end: Callable[["Scene", dict], list["Body"]] = lambda scene, parent: []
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
    pulse_timestep: Callable[[ChainConfig], TimestepChoice] | None = None   # dt while a blow's force acts
    # the most simulated time the stage may take (every phase to its cap), and the restart files
    # it keeps (one per phase and its final one, a checkpoint while it runs): run/estimate.py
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


# passes of the bed-surface search: each takes in the particles in flight within the band above
# the surface of the pass before (a splash resting on another in flight)
SURFACE_PASSES = 3


def chain_timestep(cfg: ChainConfig) -> TimestepChoice:
    """dt of the preparation stages (DESIGN 5): Rayleigh time of the smallest particle and the
    Hertz contact at the fastest impact (the dropped column, the compaction disc)."""
    comp = cfg.compaction()
    column = cfg.mixture.count * cfg.mixture.mean_volume_m3() / (
        cfg.drop.suspended_solid_fraction * math.pi * cfg.container.radius_m**2)
    impact_speed = max(FreeFall().speed_after(column), FreeFall().speed_after(comp.lift_m) + comp.initial_speed_m_s)
    n = cfg.numerics
    return choose_timestep(cfg.mixture.min_radius_m, cfg.particle.material(), cfg.wall.material(),
                           impact_speed, n.rayleigh_fraction, n.steps_per_contact, n.timestep_s, n.max_timestep_s)


@dataclass
class Body:
    """A rigid body against the particles: fix granlab/body's arguments (on LIGGGHTS a mesh moved by
    a tracker atom), where it starts and the deck variables it drives. ``z`` is a deck expression
    (a body carried on from a restart takes its state from there)."""

    id: str
    shape: bodies.Shape
    args: str                                  # fix granlab/body's: shape, mass, speed, contact law
    z: str
    vz: float
    vars: tuple[tuple[str, str], ...]          # (deck variable, the body's quantity it reads)
    mesh: MeshBody | None = None               # LIGGGHTS only


@dataclass(frozen=True)
class Pulse:
    """A triangular load on the newest body from t0 (report 4.2.4, 4.3.4): peak (N), rise and fall
    (s); z0 is the body's height at its start, ``vars`` what the deck follows under it."""

    peak: float
    rise: float
    fall: float
    t0: str
    z0: str
    vars: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Hammer:
    """The DCP hammer falling on the anvil of body ``id`` (report 4.3.4): fix granlab/body's
    hammer arguments (mass, face radius, steel modulus, alpha, speed at the anvil)."""

    id: str
    load: str                                  # the deck's name of the body's load
    args: str


@dataclass(frozen=True)
class FineHistory:
    """History rows every ``every`` steps for the first ``steps`` of a phase (a blow's pulse), at
    time step ``dt`` (0: the scene's); ``covers``: the scene's steps that stretch of time stands
    for in the phase's minimum and cap."""

    steps: int
    covers: int
    every: int = 1
    dt: float = 0.0


@dataclass(frozen=True)
class Riders:
    """Particles at rest on a disc's top face (above ``top``): lifted with it by ``lift`` m and
    let go at its vertical speed ``vz`` (m/s), or taken off with it (lift None)."""

    top: str
    lift: float | None
    vz: float = 0.0


@dataclass(frozen=True)
class Checkpoint:
    """A restart every ``every`` settling checks inside a phase; ``previous`` is the one it resumed
    from (deleted once a newer one is written)."""

    every: int
    previous: str | None = None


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
    body_on: Body | None = None          # the body it places (Scene.body)
    body_off: Body | None = None         # the body it takes off
    walls_after_off: tuple = ()          # LIGGGHTS: the meshes left once body_off is gone
    load: Pulse | None = None            # a triangular load on the newest body
    hammer: Hammer | None = None         # the DCP's falling hammer
    fine: FineHistory | None = None      # history every step for a while (a blow's pulse)
    defines: list = field(default_factory=list)   # variables evaluated once at its start
    checkpoint: Checkpoint | None = None   # restarts every so often inside it
    t_start: str | None = None           # a resumed phase's start time and body height
    z_start: str | None = None
    riders: Riders | None = None         # what rests on a disc's top face (lid drops)
    carried_off: Riders | None = None    # what leaves with the lid
    opening_run: bool = True             # a setup before its first step
    window_s: float = 0.0                # its settling window's span; 0: settle.window_s
    window: object = None                # its settling window (settling.Window)
    window_state: dict | None = None     # a resumed window's values
    sums: dict = field(default_factory=dict)     # the bodies' energies summed (the audit)
    bodies: list = field(default_factory=list)   # ids of the bodies present


@dataclass(frozen=True)
class DeckCommon:
    """What every deck of a stage takes from its Scene, named once: a misspelt key fails where the
    Scene builds it, not where a template renders (the templates read these names)."""

    granlab_version: str
    dt: float                      # s
    skin: float                    # m, the neighbour list's skin (the moisture reach included)
    neighbor_style: str            # bin | multi (neighbour_lists)
    comm_mode: str                 # single | multi
    pair_style: str
    pair_args: str
    moisture_note: str
    wall_args: str                 # pair granular's wall coefficients (bare LAMMPS's walls)
    container_fix: str
    base_fix: str
    container_radius: float        # m
    gravity: float                 # m/s^2
    check_steps: int               # steps between settling checks
    check_dt: float                # s between settling checks
    history_steps: int
    guard_steps: int               # steps between overlap-guard looks
    guard_limit: float             # largest overlap / radius
    flight_fraction: float         # solid volume that may still be in flight in a settled bed
    done_marker: str
    dump_steps: int                # 0: no particle dump
    bed_dump: str
    history_title: str
    history_print: str

    def as_context(self) -> dict:
        return dataclasses.asdict(self)


@dataclass
class Scene:
    """Numbers shared by every phase of one stage (DESIGN 2 and 5)."""

    cfg: ChainConfig
    timestep: TimestepChoice | None = None
    moist: bool = False                  # moisture on (every stage after the dry drop)
    atom_types: int = 0                  # of the dropped bed (0: one per size class, as a new drop)
    bed: Callable[[], tuple] | None = None   # (radii, positions) of the dropped bed, for Model I
    # computed from the above (__post_init__)
    dt: float = field(init=False, default=0.0)
    check_steps: int = field(init=False, default=0)          # steps between settling checks
    history_steps: int = field(init=False, default=0)        # steps between history rows
    moisture: PairMoisture | None = field(init=False, default=None)   # the moist pair term, when on
    common: "DeckCommon" = field(init=False, default=None)   # the deck context every phase shares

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
        self.common = DeckCommon(
            granlab_version=__version__,
            dt=self.dt,
            # a bed of one size class has one atom type: granlab/hill then uses a size-based list
            # and needs the moisture reach in the skin; with several, per-type cut-offs hold it
            skin=neighbour_skin(cfg) + (reach if self.particle_types == 1 else 0.0),
            **neighbour_lists(self.particle_types, bool(self.moisture and self.moisture.held)),
            pair_style=pair_style,
            pair_args=pair_args,
            moisture_note=self.moisture.note if self.moisture else "none (dry)",
            wall_args=pw.pair_args(),    # bare LAMMPS's walls (studies/bare.py)
            container_fix=self.container_fix("cylinder", pw),
            base_fix=self.container_fix("plane", pw),
            container_radius=cfg.container.radius_m,
            gravity=GRAVITY,
            check_steps=self.check_steps,
            check_dt=self.check_steps * self.dt,
            history_steps=self.history_steps,
            guard_steps=max(1, round(GUARD_INTERVAL_S / self.dt)),
            guard_limit=n.max_overlap_fraction,
            flight_fraction=FLIGHT_FRACTION,
            done_marker=lammps.DONE_MARKER,
            dump_steps=self.steps(cfg.output.dump_interval_s) if cfg.output.dump_interval_s else 0,
            bed_dump=BED_DUMP,
            history_title=outputs.history_title(cfg.test),
            history_print=outputs.history_print(cfg.test),
        )

    def container_fix(self, shape: str, pw) -> str:
        """The fix of one of the container's walls (container.walls): granlab/body's plane or
        cylinder under the report's ball-wall law (memo eqs. 15, 17: flat, R_eff = particle
        radius), or LAMMPS's fix wall/gran with pw's mapping (physics/contact.py)."""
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
        return self.common.pair_style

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
        """pair_coeff of LAMMPS pair granular for the particles (physics/contact.py's mapping of the law)."""
        p = self.cfg.particle.material()
        return lammps_coeffs(p, p, self.cfg.contact.damping_alpha, self.friction_particle()).pair_args()

    def steps(self, seconds: float) -> int:
        return max(0, math.ceil(seconds / self.dt - 1e-9))

    def phase(self, index: int, tag: str, what: str, min_time: float, cap: float, restarts: list[str],
              terms: tuple[str, ...] = settling.BODY_AT_REST, fixed: bool | None = None) -> "Phase":
        """A settling phase: at least min_time, at most cap; in between it ends once the report's
        conditions ``terms`` hold over the settling window (physics/settling.py)."""
        min_time = min(min_time, cap)
        check = self.check_steps * self.dt
        return Phase(index, tag, what, self.cfg.settle.fixed_durations if fixed is None else fixed,
                     self.steps(min_time), self.steps(cap), max(0, math.ceil((cap - min_time) / check - 1e-9)),
                     restarts, terms=terms)

    def window_checks(self, span_s: float = 0.0) -> int:
        """Checks in a settling window of span_s (0: settle.window_s), at least 2."""
        return max(2, round((span_s or self.cfg.settle.window_s) / (self.check_steps * self.dt)))

    def window(self, terms: tuple[str, ...], bodies: list[str], span_s: float = 0.0) -> settling.Window:
        s = self.cfg.settle
        return settling.window(self.window_checks(span_s), self.check_steps * self.dt, terms,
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
             floor: float | None = None, placement: str = "") -> Body:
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
        mesh = self.mesh(ident, shape, mass, load, placement, material) if self.engine == "liggghts" else None
        return Body(ident, shape, args, z, vz, tuple(variables), mesh)

    def mesh(self, ident: str, shape: bodies.Shape, mass: float, load: bool, placement: str, material: str):
        """The body as a LIGGGHTS mesh and tracker atom (liggghts.MeshBody): the shape's own
        numbers; the cone's rod reaches half the suspended column above its tip (above the
        surcharge for the whole test, inside the box)."""
        dims = shape.dims + ((0.5 * suspended_column(self.cfg),) if shape.kind == "cone" else ())
        # its atom type carries its material: the steel's, or the particles' (the DCP surcharge)
        steel = self.particle_types + 1
        return MeshBody(ident, shape.kind, dims, mass, tracker_id(self.cfg), 1 if material == "particle" else steel,
                        GRAVITY, f"{ident}_{placement}" if placement else ident, loaded=load, axis=shape.axis)

    @property
    def particle_types(self) -> int:
        return self.atom_types or len(self.cfg.mixture.radii_m)

    def disc(self, comp: Compaction, z: str, roles: dict[str, str] | None = None, placement: str = "",
             vz: float | None = None) -> Body:
        """The compaction disc (LWD lid, DCP surcharge), as wide as the cylinder, placed at z with
        vertical speed vz (default: its initial speed, downward)."""
        shape = bodies.Disc(self.cfg.container.radius_m, comp.thickness_m)
        return self.body(comp.name, shape, comp.mass_kg, z, -comp.initial_speed_m_s if vz is None else vz,
                         material=comp.material, roles=roles, placement=placement)


def body_sums(scene: Scene, active: list[str]) -> dict[str, str]:
    """Deck expressions summed over the bodies present in a phase (the energy audit)."""
    def total(quantity: str) -> str:
        return "+".join(scene.body_ref(b, quantity) for b in active) or "0"
    return {"body_ke": total("kinetic_energy"), "body_pe": total("potential_energy")}


def neighbour_skin(cfg: ChainConfig) -> float:
    """The list's skin before any moisture reach: numerics.neighbor_skin_m, or 20 % of the
    smallest radius (docs/performance.md: the fastest of half, once and twice that on the paper
    beds, dry and with the suction)."""
    return cfg.numerics.neighbor_skin_m or 0.2 * cfg.mixture.min_radius_m


def mark_active_bodies(scene: Scene, phases: list[Phase], persistent: list[Body]) -> None:
    """Each phase learns which bodies are present while it runs."""
    active = [b.id for b in persistent]
    for p in phases:
        if p.body_on and p.body_on.id not in active:
            active.append(p.body_on.id)
        p.sums = body_sums(scene, active)
        p.bodies = list(active)
        p.window = scene.window(p.terms, active, p.window_s)
        if p.body_off:
            active.remove(p.body_off.id)


BODY_Z_NOW = "$(v_body_z:%.12g)"  # the body's height when the deck reaches this line


def triangle(peak: float, rise: float, fall: float, t0: str, z0: str) -> Pulse:
    """The triangular load pulse of report 4.2.4 / 4.3.4, starting at t0."""
    return Pulse(peak, rise, fall, t0, z0)


def neighbour_lists(atom_types: int, held_bridges: bool) -> dict:
    """LAMMPS neighbour and ghost style (DESIGN 5, parallel runs). A bed of several size classes bins its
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


def suspended_column(cfg: ChainConfig) -> float:
    """Height of the suspended column of the drop (report 4.2.1; the drop's splash height)."""
    return column_height(mixture_radii(cfg)[0], cfg.container.radius_m, cfg.drop.suspended_solid_fraction)


def mixture_radii(cfg: ChainConfig) -> tuple[np.ndarray, np.random.Generator]:
    """The particles' radii of the run's seed (report 4.2.1), and the generator after drawing them
    (the suspended packing goes on with it)."""
    m = cfg.mixture
    rng = np.random.default_rng(cfg.numerics.seed)
    return sample_radii(rng, m.counts(), m.radii_m, m.polydispersity), rng


BED_DUMP = "bed.dump"   # every stage's final particles: id radius x y z (Model I, viewing)


def read_bed(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """Radii and positions of a stage's final particles (its bed.dump)."""
    if not path.exists():
        raise StageOrderError(f"{path} is missing: rerun the stage {path.parent.name}")
    bed = formats.last_frame(path)
    return bed.column("radius"), bed.columns_of("x", "y", "z")


def size_class(radius: np.ndarray, nominal: tuple[float, ...]) -> np.ndarray:
    """Atom type of each particle: 1 + the index of the nearest nominal radius (mixture.radii_m).
    Types let granlab/hill give each pair of classes its own neighbour cut-off (moisture reach)."""
    r = np.asarray(nominal, dtype=float)
    return 1 + np.argmin(np.abs(radius[:, None] / r[None, :] - 1.0), axis=1)
