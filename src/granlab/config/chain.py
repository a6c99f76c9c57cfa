"""Typed, validated configuration of a test chain (stage files in ``stages/``).

A stage file is TOML with one table per concept; every key states its unit in
its name (``_m``, ``_kg``, ``_s``, ``_n``, ``_pa``) and maps onto a PFC macro
variable of report Appendix C where there is one (``pfc`` metadata). Loading
refuses unknown keys, wrong types and out-of-range values with a message that
names the key and the allowed range, before any simulation starts.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar, get_type_hints

from granlab.physics.contact import Material
from granlab.errors import ConfigError
from granlab.physics.mixture import MAX_CLASSES, class_counts
from granlab.physics.numerics import FreeFall

INF = math.inf


def spec(default: Any, low: float | None = None, high: float | None = None, *, units: str = "",
         pfc: str = "", doc: str = "", open_low: bool = False, choices: tuple[str, ...] = ()) -> Any:
    """A configuration field with its allowed range (or choices), units and PFC macro name."""
    meta = {"low": low, "high": high, "units": units, "pfc": pfc, "doc": doc, "open_low": open_low,
            "choices": choices}
    if isinstance(default, (list, tuple)):
        return field(default=tuple(default), metadata=meta)
    return field(default=default, metadata=meta)


@dataclass(frozen=True)
class MaterialSection:
    youngs_modulus_pa: float = spec(29e9, 0, INF, open_low=True, units="Pa", pfc="hlg_E_b")
    poisson_ratio: float = spec(0.15, 0.0, 0.5, units="-", pfc="hlg_nu_b")
    density_kg_m3: float = spec(2650.0, 0, INF, open_low=True, units="kg/m3", pfc="prop density")

    def material(self) -> Material:
        return Material(self.youngs_modulus_pa, self.poisson_ratio, self.density_kg_m3)


@dataclass(frozen=True)
class WallMaterialSection(MaterialSection):
    youngs_modulus_pa: float = spec(210e9, 0, INF, open_low=True, units="Pa", pfc="hlg_E_w")
    poisson_ratio: float = spec(0.3, 0.0, 0.5, units="-", pfc="hlg_nu_w")
    density_kg_m3: float = spec(7850.0, 0, INF, open_low=True, units="kg/m3")


TANGENTIAL_RULES = ("memo", "incremental", "demp")


@dataclass(frozen=True)
class ContactSection:
    friction_particle: float = spec(0.4, 0.0, 10.0, units="-", pfc="hlg_fric_bb")
    friction_wall: float = spec(0.3, 0.0, 10.0, units="-", pfc="hlg_fric_bw")
    damping_alpha: float = spec(0.07, 0.0, 2.0, units="-", pfc="hlg_dcon")
    pair_style: str = spec("auto", units="-", choices=("auto", "granular", "hill"),
                           doc="particle contacts: auto = granlab/hill, the report's law (memo, Appendix D; LIGGGHTS: "
                               "its Hertz 'gran' model); granular = LAMMPS pair granular when dry "
                               "(granlab/hill with moisture); hill = granlab/hill")
    tangential_rule: str = spec("memo", units="-", choices=TANGENTIAL_RULES,
                                doc="granlab's contacts (granlab/hill, the bodies): memo = report App. D eqs. "
                                    "11-12 (PFC3D); incremental = LAMMPS mindlin's order; demp = report 9.5.1 "
                                    "(docs/contact-law.md)")


@dataclass(frozen=True)
class OutputSection:
    """What a run writes besides its histories; not a stage input."""

    dump_interval_s: float = spec(0.0, 0.0, 100.0, units="s",
                                  doc="particle dump (id type radius x v f) this often; 0 = none")
    snapshot: bool = spec(True, doc="a PNG of the cut through the cylinder at the end of each stage")


MOISTURE_MODELS = ("none", "exponential", "liquid_bridge", "suction", "hybrid")


@dataclass(frozen=True)
class MoistureSection:
    """Moisture between particles from compaction on (report Chapters 5-7, DESIGN 2)."""

    model: str = spec("none", units="-", choices=MOISTURE_MODELS,
                      doc="exponential: PFC form; liquid_bridge: Model I; suction: Model II; hybrid: Model III")
    fmax_n: float = spec(0.0, 0.0, 1e6, units="N", pfc="hlg_Fmmax", doc="exponential: force at contact")
    rm_m: float = spec(0.0, 0.0, 1.0, units="m", pfc="hlg_Rm", doc="exponential: decay length; 0 = volume-averaged radius")
    scr_m: float = spec(0.0, 0.0, 1.0, units="m", pfc="hlg_Scr", doc="exponential: critical half separation")
    tau_kpa: float = spec(0.0, 0.0, 1e5, units="kPa",
                          doc="suction, hybrid: tau_DEM,eq; 0 = from the Model II inputs below")
    moisture_volumetric: float = spec(0.0, 0.0, 1.0, units="-", doc="Model II: volumetric moisture w_v")
    silt_pct: float = spec(0.0, 0.0, 100.0, units="%", doc="Model II: silt in the sand-silt-clay fines")
    clay_pct: float = spec(0.0, 0.0, 100.0, units="%", doc="Model II: clay")
    organic_pct: float = spec(0.0, 0.0, 100.0, units="%", doc="Model II: organic matter")
    bulk_density_g_cm3: float = spec(1.59, 0.0, 3.0, open_low=True, units="g/cm3",
                                     doc="Model II: bulk density (1.59 reproduces report Table 4)")
    suction_scale: float = spec(5.0, 0.0, 1e3, open_low=True, units="-",
                                doc="Model II: R_DEM / R_prototype (report eq. 18)")
    friction_fines: float = spec(0.0, 0.0, 10.0, units="-",
                                 doc="hybrid (Model III): particle friction standing for the fines; 0 = contact.friction_particle")
    moisture_gravimetric: float = spec(0.0, 0.0, 1.0, units="-", doc="Model I: gravimetric moisture w_g")
    surface_tension_n_m: float = spec(7.56, 0.0, 1e4, units="N/m",
                                      doc="Model I: gamma_DEM (report eq. 13: 7.56 = 10 mm model, 1 mm prototype)")
    contact_angle_rad: float = spec(0.0, 0.0, 1.5, units="rad", doc="Model I: contact angle")
    bridge_volume_m3: float = spec(0.0, 0.0, 1e-3, units="m3",
                                   doc="Model I: volume per bridge; 0 = from moisture_gravimetric and the dropped bed")
    bridge_law: str = spec("exponential", units="-", choices=("exponential", "toroidal"),
                           doc="Model I in the pair style: the PFC macros' exponential form with the bridge's "
                               "Fmax and Scr (fast), or the toroidal bridge itself (about 100 x slower)")
    bridge_count: str = spec("pairs", units="-", choices=("pairs", "ends"),
                             doc="Model I: what shares the water: pairs = each near pair once; ends = each "
                                 "particle's near pairs summed, every bridge counted twice (reproduces the "
                                 "report's 8 % example, App. C: Scr 1.06 mm, Fmax 0.225 N; docs/validation.md)")
    bridges: str = spec("reach", units="-", choices=("reach", "contact"),
                        doc="reach: every pair within the moisture reach attracts (DEMP-3D, the report's "
                            "models); contact: a pair once it has touched, until rupture (PFC3D, report 9.5.1)")
    friction_force: str = spec("net", units="-", choices=("net", "elastic"),
                               doc="the normal force of the Coulomb limit: net = elastic minus the moisture "
                                   "(memo eq. 11, report eqs. 8, 22); elastic = the solid contact's own force, "
                                   "which carries the bridge's pull (suction as an effective stress)")
    body_contacts: str = spec("moist", units="-", choices=("moist", "dry"),
                              doc="moist: the lid, plate, surcharge, cone and (container.walls = hill) the "
                                  "container take the particles' moisture term too (the PFC macros give it "
                                  "to every contact, ball-wall included: report App. C, memo Table 1); "
                                  "dry: their contacts carry none")
    added: str = spec("after_drop", units="-", choices=("after_drop", "after_compaction"),
                      doc="after_drop: the dry bed is moistened, then compacted (report 4.2.2, 4.3.2); "
                          "after_compaction: compacted dry, moistened before the plate or cone (the "
                          "moisture's effect on the bed's response apart from its effect on compaction)")

    def check(self) -> None:
        need = {"exponential": ("fmax_n", "scr_m"), "liquid_bridge": (), "suction": (), "hybrid": ()}
        for key in need.get(self.model, ()):
            if getattr(self, key) <= 0.0:
                raise ConfigError(f"moisture.{key}: must be > 0 for moisture.model = '{self.model}'")
        if self.model in ("suction", "hybrid") and self.tau_kpa <= 0.0 and self.moisture_volumetric <= 0.0:
            raise ConfigError(f"moisture.model = '{self.model}': give moisture.tau_kpa (> 0) or the Model II "
                              "inputs (moisture.moisture_volumetric > 0, silt_pct, clay_pct, ...)")
        if self.model == "liquid_bridge" and self.bridge_volume_m3 <= 0.0 and self.moisture_gravimetric <= 0.0:
            raise ConfigError("moisture.model = 'liquid_bridge': give moisture.bridge_volume_m3 (> 0) or "
                              "moisture.moisture_gravimetric (> 0)")
        if self.silt_pct + self.clay_pct > 100.0:
            raise ConfigError("moisture.silt_pct + moisture.clay_pct must be <= 100 (the rest is sand)")


@dataclass(frozen=True)
class MixtureSection:
    count: int = spec(14662, 1, 10_000_000, units="-", pfc="dp_natm")
    radii_m: tuple[float, ...] = spec((0.011, 0.0065, 0.0035), 0, 1.0, open_low=True, units="m",
                                      pfc="dp_rad1..dp_rad5")
    volume_fractions: tuple[float, ...] = spec((0.15, 0.46, 0.39), 0, 1.0, open_low=True, units="-",
                                               pfc="dp_vol1frac..dp_vol5frac")
    polydispersity: float = spec(0.10, 0.0, 0.5, units="-", doc="radius uniform in r (1 +- p)")

    def check(self) -> None:
        n = len(self.radii_m)
        if not 1 <= n <= MAX_CLASSES:
            raise ConfigError(f"mixture.radii_m: {n} size classes given; allowed 1 to {MAX_CLASSES}")
        if len(self.volume_fractions) != n:
            raise ConfigError(f"mixture.volume_fractions: {len(self.volume_fractions)} values for {n} "
                              "radii; give one volume fraction per radius")
        total = sum(self.volume_fractions)
        if abs(total - 1.0) > 1e-6:
            raise ConfigError(f"mixture.volume_fractions: sum is {total:.6g}; they must sum to 1")

    def counts(self) -> list[int]:
        return class_counts(self.count, self.radii_m, self.volume_fractions, self.polydispersity)

    @property
    def max_radius_m(self) -> float:
        return max(self.radii_m) * (1.0 + self.polydispersity)

    @property
    def min_radius_m(self) -> float:
        return min(self.radii_m) * (1.0 - self.polydispersity)

    def mean_volume_m3(self) -> float:
        c = self.counts()
        v = sum(n * 4.0 / 3.0 * math.pi * r**3 * (1 + self.polydispersity**2)
                for n, r in zip(c, self.radii_m))
        return v / self.count


@dataclass(frozen=True)
class ContainerSection:
    radius_m: float = spec(0.13, 0, 10.0, open_low=True, units="m", pfc="dp_cylrad")
    walls: str = spec("hill", units="-", choices=("hill", "granular"),
                      doc="the base and cylinder: hill = the report's ball-wall law (memo: a wall is flat, "
                          "R_eff the particle's; contact.tangential_rule; the moisture per "
                          "moisture.body_contacts) in fix granlab/body; granular = LAMMPS fix wall/gran "
                          "(mindlin, the cylinder's curvature in R_eff, dry). LIGGGHTS keeps its own")


# What a bed needs to carry a plate or cone test, at the report's solid fraction after compaction
# (Table 13: 0.60-0.65): at least BED_LAYERS of its largest particles deep, and the plate's or
# cone's rim at least one largest particle's diameter from the wall. The presets: paper LWD 7.4
# layers and 30 mm from the wall for 24.2 mm particles, demo LWD 4.6 layers and 12.5 mm for 11 mm;
# the demo with 120 particles (1.2 layers) loses the plate through the bed.
BED_LAYERS = 3.0
BED_SOLID_FRACTION = 0.6


@dataclass(frozen=True)
class NumericsSection:
    timestep_s: float = spec(0.0, 0.0, 1e-3, units="s", doc="a fixed time step; 0 = chosen from the scene (DESIGN 5)")
    max_timestep_s: float = spec(1e-6, 0.0, 1e-3, units="s", pfc="set dt max",
                                 doc="the chosen time step is at most this (the report's macros: 1 us); 0 = no cap")
    rayleigh_fraction: float = spec(0.2, 0, 1.0, open_low=True, units="-",
                                    doc="dt as a fraction of the Rayleigh time of the smallest particle")
    steps_per_contact: float = spec(20.0, 1.0, 1e6, units="-",
                                    doc="at least this many steps per Hertz contact at the impact speed")
    seed: int = spec(20140601, 1, 2**31 - 1, units="-", doc="random seed of the suspended packing")
    neighbor_skin_m: float = spec(0.0, 0.0, 1.0, units="m", doc="0 = 20 % of the smallest radius")
    check_interval_s: float = spec(0.005, 0, 1.0, open_low=True, units="s",
                                   doc="interval of the settling check")
    history_interval_s: float = spec(1e-4, 0, 1.0, open_low=True, units="s",
                                     doc="interval between history samples")
    max_overlap_fraction: float = spec(0.1, 0, 1.0, open_low=True, units="-",
                                       doc="stop as unstable beyond this overlap / particle radius")
    engine: str = spec("lammps", units="-", choices=("lammps", "liggghts"),
                       doc="the DEM engine: LAMMPS (granlab's plugin) or Debian's LIGGGHTS-PUBLIC 3.8 "
                           "(dry LWD chain; bodies as meshes moved by a tracker atom)")
    accept_small_scene: bool = spec(False, doc="run a scene below the test's limits (the bed at least "
                                    f"{BED_LAYERS:g} largest particles deep, the plate's or cone's rim a largest "
                                    "particle's diameter from the wall): test scenes, not tests")
    checkpoint_interval_s: float = spec(0.05, 0.0, 100.0, units="s",
                                        doc="a settling phase (the drop) writes a restart this often, "
                                            "so a killed run resumes inside it; 0 = off")


# the stages a replica can start from (their starting bed disturbed): every stage after a drop
REPLICA_STAGES = ("lwd-compact", "lwd-plate", "lwd-load", "dcp-compact", "dcp-cone", "dcp-load")


@dataclass(frozen=True)
class ReplicaSection:
    """A disturbed copy of a run (granlab run --replicas): every particle of the bed a stage starts
    from moved by up to amplitude_m in each direction, so that the spread of the copies' results
    measures the chaos floor (sensitivity to round-off) of that stage and the ones after it."""

    stage: str = spec("none", units="-", choices=("none",) + REPLICA_STAGES,
                      doc="the stage whose starting bed is disturbed; none = the run itself")
    amplitude_m: float = spec(1e-9, 0.0, 1e-3, open_low=True, units="m",
                              doc="largest move of a particle in each direction (uniform)")
    seed: int = spec(1, 1, 2**30, units="-", doc="random seed of the moves")


@dataclass(frozen=True)
class SettleSection:
    """The report's settling criterion (4.2.1, 4.2.3; DESIGN 3)."""

    height_rate_m_s: float = spec(1e-3, 0, 1.0, open_low=True, units="m/s")
    velocity_rate_m_s2: float = spec(1e-3, 0, 10.0, open_low=True, units="m/s2")
    body_speed_m_s: float = spec(1e-3, 0, 1.0, open_low=True, units="m/s")
    window_s: float = spec(0.1, 0, 10.0, open_low=True, units="s",
                           doc="the conditions must hold over this span of checks (physics/settling.py)")
    fixed_durations: bool = spec(False, doc="run every stage for its full cap (the report's fixed durations)")


@dataclass(frozen=True)
class DropSection:
    max_time_s: float = spec(3.0, 0, 100.0, open_low=True, units="s", doc="cap of the drop stage")
    min_time_s: float = spec(0.05, 0.0, 100.0, units="s")
    suspended_solid_fraction: float = spec(0.25, 0, 0.35, open_low=True, units="-",
                                           doc="solid fraction of the suspended column")
    initial_speed_m_s: float = spec(0.1, 0.0, 10.0, units="m/s", doc="random initial velocity components")


def max_disc_impacts():
    """The compaction disc's cap on its drops (LWD lid, DCP surcharge)."""
    return spec(12, 1, 100, units="-", doc="more impacts, one at a time, while the solid fraction still grows")


def disc_growth_tolerance():
    """When the compaction disc stops: DESIGN 3, the solid fraction grows < 0.001 per impact."""
    return spec(0.001, 0.0, 1.0, units="-", doc="compacted: the last impact raised the solid fraction by less")


@dataclass(frozen=True)
class CompactSection:
    lid_mass_kg: float = spec(15.0, 0, 1e4, open_low=True, units="kg", pfc="cp_lidm")
    lid_lift_m: float = spec(0.02, 0.0, 1.0, units="m", pfc="cp_lidz_lift")
    lid_initial_speed_m_s: float = spec(0.0, -10.0, 10.0, units="m/s", pfc="cp_lidv_initial",
                                        doc="downward positive")
    lid_thickness_m: float = spec(0.02, 0, 1.0, open_low=True, units="m")
    impact_time_s: float = spec(0.5, 0, 100.0, open_low=True, units="s", pfc="cp_impacttime",
                                doc="cap of one lid drop")
    impacts: int = spec(4, 1, 100, units="-", doc="at least (report 4.2.2, 7.2.1)")
    max_impacts: int = max_disc_impacts()
    growth_tolerance: float = disc_growth_tolerance()
    settle_time_s: float = spec(0.5, 0.0, 100.0, units="s", pfc="cycle 500000",
                                doc="cap of the settling after the lid is removed")


@dataclass(frozen=True)
class PlateSection:
    radius_m: float = spec(0.1, 0, 10.0, open_low=True, units="m", pfc="ap_platerad")
    mass_kg: float = spec(15.0, 0, 1e4, open_low=True, units="kg", pfc="ap_platem")
    thickness_m: float = spec(0.02, 0, 1.0, open_low=True, units="m")
    release_gap_m: float = spec(0.001, 0.0, 0.1, units="m", doc="released from rest this far above the surface")
    max_time_s: float = spec(2.0, 0, 100.0, open_low=True, units="s", pfc="cycle 2000000")


@dataclass(frozen=True)
class LoadSection:
    peak_force_n: float = spec(6280.0, 0.0, 1e7, units="N", doc="6.28 kN = 0.2 MPa on a 0.1 m plate")
    rise_time_s: float = spec(0.02, 0, 10.0, open_low=True, units="s")
    fall_time_s: float = spec(0.02, 0, 10.0, open_low=True, units="s")
    impact_time_s: float = spec(0.5, 0, 100.0, open_low=True, units="s", pfc="lwd_impacttime")
    impacts: int = spec(6, 1, 100, units="-", doc="at least; the first ones seat the plate")
    averaged_impacts: int = spec(3, 1, 100, units="-", doc="Delta = mean peak of the last N impacts")
    max_impacts: int = spec(16, 1, 100, units="-",
                            doc="more impacts, one at a time, while the last N peaks are not steady")
    # 5 %: at 10 % a moist demo plate still sinking 213, 189, 180 um passed as steady (report
    # 4.2.4: "no significant change in the deflection from loading round to the next")
    steady_tolerance: float = spec(0.05, 0.0, 10.0, units="-",
                                   doc="steady: each of the last N peaks within this fraction of their mean")
    rest_window_s: float = spec(0.0, 0.0, 10.0, units="s",
                                doc="each pulse's rest is judged over this span of checks; 0 = settle.window_s")
    seated_set_fraction: float = spec(0.0, 0.0, 10.0, units="-",
                                      doc="steady also needs each of the last N pulses to leave the plate lower by at "
                                          "most this fraction of its peak; 0 = not asked (the report's rule)")
    soil_poisson_ratio: float = spec(0.35, 0.0, 0.5, units="-", doc="nu_s of eq. 6")
    plate_rigidity_factor: float = spec(0.79, 0, 10.0, open_low=True, units="-", doc="D of eq. 6")


@dataclass(frozen=True)
class SurchargeSection:
    """DCP compaction by a granite surcharge disc that stays on the bed (report 4.3.2, C.4.2)."""

    mass_kg: float = spec(16.86, 0, 1e4, open_low=True, units="kg", pfc="cp_surchargem",
                          doc="600 mm of granite at solid fraction 0.6")
    lift_m: float = spec(0.02, 0.0, 1.0, units="m", pfc="cp_surchargez_lift")
    initial_speed_m_s: float = spec(0.0, -10.0, 10.0, units="m/s", pfc="cp_surchargev_initial",
                                    doc="downward positive")
    thickness_m: float = spec(0.02, 0, 1.0, open_low=True, units="m", doc="geometric thickness of the disc")
    material: str = spec("particle", units="-", choices=("particle", "wall"),
                         doc="granite like the particles (report C.4.2) or the wall steel")
    impact_time_s: float = spec(0.25, 0, 100.0, open_low=True, units="s", pfc="cp_impacttime",
                                doc="cap of one surcharge drop")
    impacts: int = spec(6, 1, 100, units="-", doc="at least (report 4.3.2, 7.3.1)")
    max_impacts: int = max_disc_impacts()
    growth_tolerance: float = disc_growth_tolerance()
    settle_time_s: float = spec(0.5, 0.0, 100.0, units="s", pfc="cycle 500000",
                                doc="cap of the settling with the surcharge left on the bed")


@dataclass(frozen=True)
class ConeSection:
    """The DCP cone-rod: a steel rod, a cone of the same base radius, a tip sphere (report 4.3.3)."""

    rod_radius_m: float = spec(0.01, 0, 0.1, open_low=True, units="m", pfc="ac_conerad")
    apex_angle_deg: float = spec(60.0, 10.0, 170.0, units="deg")
    tip_radius_m: float = spec(0.001, 0, 0.05, open_low=True, units="m", doc="sphere at the tip")
    mass_kg: float = spec(13.0, 0, 1e4, open_low=True, units="kg", pfc="ac_conem")
    axis_x_m: float = spec(0.0, -1.0, 1.0, units="m", doc="cone axis off the cylinder axis (report Fig. 34)")
    axis_y_m: float = spec(0.0, -1.0, 1.0, units="m")
    min_time_s: float = spec(0.02, 0.0, 100.0, units="s", doc="before settling is judged")
    max_time_s: float = spec(1.8, 0, 100.0, open_low=True, units="s", pfc="cycle 1800000")


@dataclass(frozen=True)
class BlowSection:
    """DCP blows: the report's triangular force (4.3.4) or a falling hammer (Appendix B)."""

    model: str = spec("triangle", units="-", choices=("triangle", "hammer"),
                      doc="triangle: F(t) of report 4.3.4; hammer: 8 kg hammer on an anvil (App. B)")
    peak_force_n: float = spec(105e3, 0, 1e8, open_low=True, units="N")
    rise_time_s: float = spec(5e-5, 0, 1.0, open_low=True, units="s")
    fall_time_s: float = spec(5e-5, 0, 1.0, open_low=True, units="s")
    blow_time_s: float = spec(1.5, 0, 100.0, open_low=True, units="s", pfc="dcp_impacttime",
                              doc="cap of one blow")
    min_time_s: float = spec(0.02, 0.0, 100.0, units="s", doc="after the pulse, before settling is judged")
    blows: int = spec(5, 1, 100, units="-")
    hammer_mass_kg: float = spec(8.0, 0, 1e3, open_low=True, units="kg")
    hammer_drop_m: float = spec(0.575, 0, 10.0, open_low=True, units="m")
    hammer_face_radius_m: float = spec(0.01, 0, 10.0, open_low=True, units="m",
                                       doc="curvature of the hammer-anvil Hertz contact")
    timestep_s: float = spec(0.0, 0.0, 1e-3, units="s", doc="dt while the force acts; 0 = chosen for the blow (DESIGN 5)")
    after_pulse_timestep: str = spec("chain", units="-", choices=("chain", "pulse"),
                                     doc="dt once the force has gone: the chain's, or the pulse's throughout")
    rest_window_s: float = spec(0.0, 0.0, 10.0, units="s",
                                doc="each blow's rest is judged over this span of checks; 0 = settle.window_s")


def check_pulse(section: str, rise: float, fall: float, cap_key: str, cap: float) -> None:
    if rise + fall > cap:
        raise ConfigError(f"{section}.{cap_key} = {cap:g} s must cover the pulse (rise_time_s + fall_time_s "
                          f"= {rise + fall:g} s)")


@dataclass(frozen=True)
class ChainConfig:
    """What both test chains share: materials, mixture, container, numerics and the dry drop."""

    test: ClassVar[str] = ""
    particle: MaterialSection = field(default_factory=MaterialSection)
    wall: WallMaterialSection = field(default_factory=WallMaterialSection)
    contact: ContactSection = field(default_factory=ContactSection)
    mixture: MixtureSection = field(default_factory=MixtureSection)
    container: ContainerSection = field(default_factory=ContainerSection)
    numerics: NumericsSection = field(default_factory=NumericsSection)
    settle: SettleSection = field(default_factory=SettleSection)
    drop: DropSection = field(default_factory=DropSection)
    moisture: MoistureSection = field(default_factory=MoistureSection)
    output: OutputSection = field(default_factory=OutputSection)
    replica: ReplicaSection = field(default_factory=ReplicaSection)

    def check(self) -> None:
        """Checks that involve more than one key."""
        self.mixture.check()
        self.moisture.check()
        c = self.compaction()
        if c.max_impacts < c.impacts:
            raise ConfigError(f"{c.section}.max_impacts = {c.max_impacts} must be >= "
                              f"{c.section}.impacts = {c.impacts}")
        landing = FreeFall(c.initial_speed_m_s).time_to(c.lift_m)
        if c.impact_time_s <= landing:
            raise ConfigError(f"{c.section}.impact_time_s = {c.impact_time_s} s ends before the {c.name}, let go "
                              f"{c.lift_m} m above the bed, lands on it ({landing:.3g} s): give a longer "
                              f"{c.section}.impact_time_s or a smaller lift")
        rc = self.container.radius_m
        if self.mixture.max_radius_m * 2.0 >= rc:
            raise ConfigError(f"mixture.radii_m: the largest particle (radius {self.mixture.max_radius_m:.4g} m "
                              f"with polydispersity) must be smaller than half container.radius_m = {rc}")
        if self.drop.min_time_s > self.drop.max_time_s:
            raise ConfigError("drop.min_time_s must be <= drop.max_time_s")
        # an absurd count: the suspended column would be more than 100 container diameters tall
        column = (self.mixture.count * self.mixture.mean_volume_m3()
                  / (self.drop.suspended_solid_fraction * math.pi * rc**2))
        if column > 200.0 * rc:
            raise ConfigError(f"mixture.count = {self.mixture.count}: the suspended column would be "
                              f"{column:.3g} m tall in a {rc} m radius container; lower the count or "
                              "widen the container")

        if self.replica.stage != "none" and not self.replica.stage.startswith(f"{self.test}-"):
            raise ConfigError(f"replica.stage = {self.replica.stage!r} is not a stage of the {self.test.upper()} "
                              f"chain; choose one of {', '.join(s for s in REPLICA_STAGES if s.startswith(self.test))}")
        if self.numerics.engine == "liggghts":
            self.check_liggghts()

    def bed_depth_m(self) -> float:
        """The compacted bed's depth to expect: the particles' volume at BED_SOLID_FRACTION."""
        return (self.mixture.count * self.mixture.mean_volume_m3()
                / (BED_SOLID_FRACTION * math.pi * self.container.radius_m**2))

    def check_scene(self, body: str, key: str, body_radius_m: float) -> None:
        """A bed that can carry the test (BED_LAYERS): refused unless numerics.accept_small_scene."""
        if self.numerics.accept_small_scene:
            return
        anyway = "or set numerics.accept_small_scene = true to run it anyway (a test scene, not a test)"
        d, depth, rc = 2.0 * self.mixture.max_radius_m, self.bed_depth_m(), self.container.radius_m
        if depth < BED_LAYERS * d:
            need = math.ceil(self.mixture.count * BED_LAYERS * d / depth)
            raise ConfigError(f"mixture.count = {self.mixture.count}: the bed would be about {depth:.3g} m deep "
                              f"(solid fraction {BED_SOLID_FRACTION:g} in container.radius_m = {rc:g}), "
                              f"{depth / d:.2g} of its largest particles ({d:.3g} m); the {body} needs at least "
                              f"{BED_LAYERS:g} under it: raise mixture.count to at least {need}, {anyway}")
        if rc - body_radius_m < d:
            raise ConfigError(f"{key} = {body_radius_m:g}: the {body}'s rim would be {rc - body_radius_m:.3g} m from "
                              f"the wall (container.radius_m = {rc:g}), less than the largest particle's diameter "
                              f"{d:.3g} m: a particle jams between them; lower {key} or widen the container, {anyway}")

    def check_liggghts(self) -> None:
        """What granlab's LAMMPS path does and LIGGGHTS-PUBLIC cannot: refused here,
        before anything runs, not approximated."""
        if self.moisture.model != "none":
            raise ConfigError(f"moisture.model = '{self.moisture.model}' needs granlab's pair granlab/hill, "
                              "which LIGGGHTS does not have: use numerics.engine = 'lammps' (or moisture "
                              "model 'none' on LIGGGHTS)")
        if self.contact.pair_style == "hill":
            raise ConfigError("contact.pair_style = 'hill' is granlab's LAMMPS pair style: on LIGGGHTS the "
                              "contacts are its Hertz 'gran' model; use 'auto' or numerics.engine = 'lammps'")
        if self.contact.tangential_rule != "memo":
            raise ConfigError(f"contact.tangential_rule = '{self.contact.tangential_rule}' applies to granlab's "
                              "own contacts; LIGGGHTS uses its own 'tangential history' rule for every contact: "
                              "leave the key at 'memo' or use numerics.engine = 'lammps'")
        if self.replica.stage != "none":
            raise ConfigError("replica.stage: disturbed replicas move the atoms with LAMMPS's atom-style "
                              "variables, which the LIGGGHTS dialect does not carry; use numerics.engine = "
                              "'lammps' (or --replica-mode seeds)")

    def compaction(self) -> "Compaction":
        raise NotImplementedError


@dataclass(frozen=True)
class Compaction:
    """The compaction disc of either chain (LWD lid, DCP surcharge), in one shape for the stages."""

    name: str
    mass_kg: float
    lift_m: float
    initial_speed_m_s: float
    thickness_m: float
    material: str
    impact_time_s: float
    impacts: int            # at least; then one at a time while the solid fraction grows
    max_impacts: int
    growth_tolerance: float
    settle_time_s: float
    stays: bool             # DCP: the surcharge stays on the bed for the rest of the test
    section: str            # the stage file's section


@dataclass(frozen=True)
class LwdConfig(ChainConfig):
    """The LWD chain (report 4.2, Appendix C.3)."""

    test: ClassVar[str] = "lwd"
    compact: CompactSection = field(default_factory=CompactSection)
    plate: PlateSection = field(default_factory=PlateSection)
    load: LoadSection = field(default_factory=LoadSection)

    def check(self) -> None:
        super().check()
        rc = self.container.radius_m
        if self.plate.radius_m >= rc:
            raise ConfigError(f"plate.radius_m = {self.plate.radius_m} must be smaller than "
                              f"container.radius_m = {rc}")
        if self.load.averaged_impacts > self.load.impacts:
            raise ConfigError(f"load.averaged_impacts = {self.load.averaged_impacts} must be <= "
                              f"load.impacts = {self.load.impacts}")
        if self.load.max_impacts < self.load.impacts:
            raise ConfigError(f"load.max_impacts = {self.load.max_impacts} must be >= "
                              f"load.impacts = {self.load.impacts}")
        check_pulse("load", self.load.rise_time_s, self.load.fall_time_s, "impact_time_s", self.load.impact_time_s)
        self.check_scene("plate", "plate.radius_m", self.plate.radius_m)

    def compaction(self) -> Compaction:
        c = self.compact
        return Compaction("lid", c.lid_mass_kg, c.lid_lift_m, c.lid_initial_speed_m_s, c.lid_thickness_m,
                          "wall", c.impact_time_s, c.impacts, c.max_impacts, c.growth_tolerance, c.settle_time_s,
                          stays=False, section="compact")

    @property
    def plate_stress_pa(self) -> float:
        return self.load.peak_force_n / (math.pi * self.plate.radius_m**2)


@dataclass(frozen=True)
class DcpConfig(ChainConfig):
    """The DCP chain (report 4.3, Appendix C.4)."""

    test: ClassVar[str] = "dcp"
    surcharge: SurchargeSection = field(default_factory=SurchargeSection)
    cone: ConeSection = field(default_factory=ConeSection)
    blows: BlowSection = field(default_factory=BlowSection)

    def check(self) -> None:
        super().check()
        c, rc = self.cone, self.container.radius_m
        off = math.hypot(c.axis_x_m, c.axis_y_m)
        if c.rod_radius_m + off >= rc:
            raise ConfigError(f"cone.rod_radius_m = {c.rod_radius_m} (axis {off:g} m off centre) must lie "
                              f"inside container.radius_m = {rc}")
        if c.tip_radius_m >= c.rod_radius_m:
            raise ConfigError(f"cone.tip_radius_m = {c.tip_radius_m} must be smaller than "
                              f"cone.rod_radius_m = {c.rod_radius_m}")
        if self.numerics.engine == "liggghts":
            raise ConfigError("numerics.engine = 'liggghts' runs the LWD chain only: the DCP on LIGGGHTS (the "
                              "surcharge and the cone-rod as two mesh bodies at once) does not hold up on the "
                              "demo scene (LIGGGHTS 3.8 loses the surcharge mesh's elements, docs/cross-checks.md), and the "
                              "falling hammer (blows.model = 'hammer') has no LIGGGHTS counterpart; use "
                              "numerics.engine = 'lammps' for the DCP")
        b = self.blows
        check_pulse("blows", b.rise_time_s, b.fall_time_s, "blow_time_s", b.blow_time_s)
        if c.min_time_s > c.max_time_s:
            raise ConfigError("cone.min_time_s must be <= cone.max_time_s")
        self.check_scene("cone", "cone.rod_radius_m", c.rod_radius_m + off)

    def compaction(self) -> Compaction:
        s = self.surcharge
        return Compaction("surcharge", s.mass_kg, s.lift_m, s.initial_speed_m_s, s.thickness_m, s.material,
                          s.impact_time_s, s.impacts, s.max_impacts, s.growth_tolerance, s.settle_time_s,
                          stays=True, section="surcharge")


CONFIGS: dict[str, type[ChainConfig]] = {"lwd": LwdConfig, "dcp": DcpConfig}


# ---- loading -------------------------------------------------------------------------------

def _coerce(cls: type, name: str, value: Any, meta: dict, where: str) -> Any:
    hint = get_type_hints(cls)[name]
    key = f"{where}.{name}"
    rng = _range_text(meta)
    if hint is str:
        choices = meta.get("choices") or ()
        if not isinstance(value, str) or (choices and value not in choices):
            raise ConfigError(f"{key}: expected one of {', '.join(map(repr, choices))}, got {value!r}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected true or false, got {value!r}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key}: expected an integer{rng}, got {value!r}")
        _check_range(key, value, meta)
        return value
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key}: expected a number{rng}, got {value!r}")
        _check_range(key, float(value), meta)
        return float(value)
    if hint == tuple[float, ...]:
        if not isinstance(value, (list, tuple)) or not value:
            raise ConfigError(f"{key}: expected a list of numbers{rng}, got {value!r}")
        out = []
        for v in value:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ConfigError(f"{key}: expected a list of numbers{rng}, got element {v!r}")
            _check_range(key, float(v), meta)
            out.append(float(v))
        return tuple(out)
    raise TypeError(f"unsupported field type {hint} for {key}")


def _range_text(meta: dict) -> str:
    low, high = meta.get("low"), meta.get("high")
    if low is None and high is None:
        return ""
    lo_b = "(" if meta.get("open_low") else "["
    hi_b = ")" if high == INF else "]"     # no value is infinite: inf bounds a range, never in it
    unit = f" {meta['units']}" if meta.get("units") and meta["units"] != "-" else ""
    return f" in {lo_b}{low:g}, {high:g}{hi_b}{unit}"


def _check_range(key: str, value: float, meta: dict) -> None:
    low, high = meta.get("low"), meta.get("high")
    if not math.isfinite(value):
        raise ConfigError(f"{key} = {value}: not a finite number; allowed{_range_text(meta)[3:]}")
    bad_low = low is not None and (value <= low if meta.get("open_low") else value < low)
    bad_high = high is not None and value > high
    if bad_low or bad_high:
        raise ConfigError(f"{key} = {value:g} is out of range; allowed {_range_text(meta)[4:]}")


def build(cls: type, data: dict, where: str = "") -> Any:
    """Make a configuration object from nested dictionaries, validating every key."""
    if not isinstance(data, dict):
        raise ConfigError(f"{where or 'config'}: expected a table, got {data!r}")
    known = {f.name: f for f in fields(cls)}  # ClassVars (the test name) are not fields
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError(f"{where + '.' if where else ''}{unknown[0]}: unknown key; known keys in "
                          f"[{where or 'top level'}] are: {', '.join(sorted(known))}")
    kwargs = {}
    for name, value in data.items():
        f = known[name]
        sub = f"{where}.{name}" if where else name
        if dataclasses.is_dataclass(f.default_factory if f.default_factory is not dataclasses.MISSING else None):
            kwargs[name] = build(f.default_factory, value, sub)
        else:
            kwargs[name] = _coerce(cls, name, value, dict(f.metadata), where)
    return cls(**kwargs)


def merge(base: dict, update: dict) -> dict:
    out = dict(base)
    for k, v in update.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def parse_set(assignment: str) -> dict:
    """``section.key=value`` (value in TOML syntax; bare words are strings) as a nested dict."""
    if "=" not in assignment:
        raise ConfigError(f"--set {assignment!r}: expected section.key=value")
    path, raw = assignment.split("=", 1)
    keys = [k.strip() for k in path.strip().split(".")]
    if not all(keys) or len(keys) < 2:
        raise ConfigError(f"--set {assignment!r}: expected section.key=value, e.g. plate.mass_kg=15")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    out: dict = {keys[-1]: value}
    for k in reversed(keys[:-1]):
        out = {k: out}
    return out


def read_toml(path: Path) -> dict:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such configuration file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: malformed TOML: {exc}") from None


def stage_dir() -> Path:
    """The stage and sweep files shipped with granlab (``stages/``)."""
    return Path(str(resources.files("granlab.stage_files")))


def stage_file(name: str) -> Path:
    """A stage file shipped with granlab (``stages/NAME.toml``)."""
    return stage_dir() / f"{name}.toml"


# preset -> stage files laid over the test's own stage file (stages/TEST.toml is "paper")
PRESETS = {"paper": (), "demo": ("{test}-demo",)}


def load_config(test: str, preset: str = "demo", files: tuple[Path, ...] = (),
                sets: tuple[str, ...] = ()) -> tuple[ChainConfig, dict]:
    """Stage file + preset + user files + --set overrides -> validated config and its raw dict."""
    if test not in CONFIGS:
        raise ConfigError(f"test {test!r}: unknown; choose one of {', '.join(CONFIGS)}")
    if preset not in PRESETS:
        raise ConfigError(f"--preset {preset!r}: unknown preset; choose one of {', '.join(PRESETS)}")
    data = read_toml(stage_file(test))
    for name in PRESETS[preset]:
        data = merge(data, read_toml(stage_file(name.format(test=test))))
    return with_overrides(test, data, files, sets)


def with_overrides(test: str, data: dict, files: tuple[Path, ...] = (),
                   sets: tuple[str, ...] = ()) -> tuple[ChainConfig, dict]:
    """Apply user files, then --set assignments, to a configuration dict; validate the result."""
    for path in files:
        data = merge(data, read_toml(Path(path)))
    for s in sets:
        data = merge(data, parse_set(s))
    cfg = build(CONFIGS[test], data)
    cfg.check()
    return cfg, data


def as_dict(cfg: Any) -> dict:
    """Plain nested dict of a configuration (tuples as lists), for manifests and HDF5."""
    def plain(v: Any) -> Any:
        return list(v) if isinstance(v, tuple) else v
    return {f.name: (as_dict(getattr(cfg, f.name)) if dataclasses.is_dataclass(getattr(cfg, f.name))
                     else plain(getattr(cfg, f.name))) for f in fields(cfg)}


def describe(cls: type, where: str = "") -> list[dict]:
    """Rows of (key, default, units, range, PFC name) for docs/parameters.md and `granlab params`."""
    rows = []
    for f in fields(cls):
        key = f"{where}.{f.name}" if where else f.name
        if f.default_factory is not dataclasses.MISSING and dataclasses.is_dataclass(f.default_factory):
            rows += describe(f.default_factory, key)
        else:
            m = f.metadata
            rng = (" / ".join(m["choices"]) if m.get("choices") else _range_text(dict(m)).replace(" in ", "", 1))
            rows.append({"key": key, "default": f.default, "units": m.get("units", ""),
                         "range": rng, "pfc": m.get("pfc", ""),
                         "doc": m.get("doc", "")})
    return rows
