"""The cross-check scenes and what is measured on them: two-body impacts, moist releases, small beds
settling, a body loaded on a bed, a liquid bridge pulled apart; their observables and analytic
values."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from granlab.engines import bodies, formats
from granlab.physics import moisture as moist
from granlab.config.chain import ChainConfig
from granlab.physics.contact import effective_modulus, effective_shear_modulus, hill_coefficients, sphere_mass
from granlab.kernel.dem import Bed, ConeRod, Disc, Law
from granlab.kernel.twobody import head_on_pair
from granlab.physics.numerics import hertz_contact_time, hertz_max_overlap
from granlab.config.chain import MoistureSection


TIMESTEPS_S = (2e-6, 1e-6, 5e-7, 2.5e-7)


RADIUS_M = 0.005          # 10 mm granite spheres


@dataclass(frozen=True)
class Row:
    scene: str
    observable: str
    dt_s: float
    analytic: float
    lammps: float
    kernel: float
    lammps_s: float
    kernel_s: float
    kernel_lammps_rules: float = math.nan   # the kernel with LAMMPS's sliding rule and lever arms
    liggghts: float = math.nan              # LIGGGHTS-PUBLIC, when asked for (--engines)
    liggghts_s: float = math.nan

    @property
    def liggghts_vs_kernel(self) -> float:
        return self.liggghts / self.kernel - 1.0 if self.kernel else math.nan

    @property
    def lammps_vs_kernel_lammps_rules(self) -> float:
        return self.lammps / self.kernel_lammps_rules - 1.0 if self.kernel_lammps_rules else math.nan

    @property
    def kernel_vs_analytic(self) -> float:
        return self.kernel / self.analytic - 1.0 if self.analytic else math.nan

    @property
    def lammps_vs_kernel(self) -> float:
        return self.lammps / self.kernel - 1.0 if self.kernel else math.nan


@dataclass(frozen=True)
class Impact:
    """A two-body impact: 'pair' (two free spheres head-on) or 'wall' (a sphere on the steel
    base), at a speed and an incidence angle from the normal."""

    kind: str
    speed: float
    angle_deg: float = 0.0
    alpha: float | None = None        # None: the configuration's damping

    def name(self) -> str:
        a = f", {self.angle_deg:g} deg" if self.angle_deg else ""
        damping = "elastic" if self.alpha == 0.0 else "damped"
        return f"{self.kind} {self.speed:g} m/s{a}, {damping}"


@dataclass
class Trace:
    overlap: np.ndarray          # per step
    velocity: np.ndarray         # final velocity of the moving sphere (pair: the separation)
    omega: np.ndarray
    wall_s: float


def materials(cfg: ChainConfig, scene: Impact):
    p, w = cfg.particle.material(), cfg.wall.material()
    other = p if scene.kind == "pair" else w
    alpha = cfg.contact.damping_alpha if scene.alpha is None else scene.alpha
    mu = cfg.contact.friction_particle if scene.kind == "pair" else cfg.contact.friction_wall
    return p, other, alpha, mu


def kernel_law(cfg: ChainConfig, other, alpha: float, mu: float) -> Law:
    """The kernel's contact law of granite against ``other`` (DESIGN 2)."""
    p = cfg.particle.material()
    return Law(effective_modulus(p, other), effective_shear_modulus(p, other), alpha, mu)


def bed_laws(cfg: ChainConfig) -> tuple[Law, Law]:
    """Particle-particle and particle-wall laws of the chain's configuration."""
    c = cfg.contact
    return (kernel_law(cfg, cfg.particle.material(), c.damping_alpha, c.friction_particle),
            kernel_law(cfg, cfg.wall.material(), c.damping_alpha, c.friction_wall))


def initial_state(scene: Impact):
    """Positions and velocities: touching at the start, approaching at the speed (and angle)."""
    r = RADIUS_M
    a = math.radians(scene.angle_deg)
    vn, vt = scene.speed * math.cos(a), scene.speed * math.sin(a)
    if scene.kind == "pair":
        return np.array([[0.0, 0.0, 0.0], [2 * r + 1e-9, 0.0, 0.0]]), np.array([[0.5 * vn, 0.0, 0.0],
                                                                                   [-0.5 * vn, 0.0, 0.0]])
    return np.array([[0.0, 0.0, r + 1e-9]]), np.array([[vt, 0.0, -vn]])


def duration(cfg: ChainConfig, scene: Impact) -> float:
    p, other, _, _ = materials(cfg, scene)
    m = sphere_mass(RADIUS_M, p.density_kg_m3)
    meff, reff = (0.5 * m, 0.5 * RADIUS_M) if scene.kind == "pair" else (m, RADIUS_M)
    return 1.5 * hertz_contact_time(meff, reff, effective_modulus(p, other), scene.speed)


def gap_overlap(scene: Impact, x: np.ndarray) -> float:
    return 2 * RADIUS_M - (x[1, 0] - x[0, 0]) if scene.kind == "pair" else RADIUS_M - x[0, 2]


def final_velocity(scene: Impact, v: np.ndarray) -> np.ndarray:
    return (v[1] - v[0]) if scene.kind == "pair" else v[0].copy()


def observables(cfg: ChainConfig, scene: Impact, trace: Trace, dt: float) -> dict[str, float]:
    """Maximum overlap, contact time, normal restitution; for oblique impacts the tangential
    rebound ratio and the spin (omega R / incoming tangential speed)."""
    out = {"max overlap (m)": float(trace.overlap.max()),
           "contact time (s)": float(np.count_nonzero(trace.overlap > 0.0) * dt)}
    a = math.radians(scene.angle_deg)
    vn_in, vt_in = scene.speed * math.cos(a), scene.speed * math.sin(a)
    out["restitution"] = float((trace.velocity[0] if scene.kind == "pair" else trace.velocity[2]) / vn_in)
    if scene.angle_deg:
        out["tangential rebound"] = float(trace.velocity[0] / vt_in)
        out["spin"] = float(trace.omega[1] * RADIUS_M / vt_in)
    return out


def analytic(cfg: ChainConfig, scene: Impact) -> dict[str, float]:
    """Hertz maximum overlap and contact time (elastic), and the restitution of the damping law
    from the one-dimensional equation of motion integrated finely (DESIGN 2; Johnson 1985, ch. 11)."""
    p, other, alpha, _ = materials(cfg, scene)
    m = sphere_mass(RADIUS_M, p.density_kg_m3)
    meff, reff = (0.5 * m, 0.5 * RADIUS_M) if scene.kind == "pair" else (m, RADIUS_M)
    eeff = effective_modulus(p, other)
    vn = scene.speed * math.cos(math.radians(scene.angle_deg))
    out = {}
    if alpha == 0.0:
        out["max overlap (m)"] = hertz_max_overlap(meff, reff, eeff, vn)
        out["contact time (s)"] = hertz_contact_time(meff, reff, eeff, vn)
    c = hill_coefficients(eeff, effective_shear_modulus(p, other), reff, meff, alpha)
    out["restitution"] = head_on_pair(c, meff, vn, 1e-9).velocity[0] / vn
    return out


SCENES = (Impact("pair", 1.0, alpha=0.0), Impact("pair", 0.1, alpha=0.0), Impact("pair", 1.0),
          Impact("pair", 3.0), Impact("wall", 1.0, alpha=0.0), Impact("wall", 1.0),
          Impact("wall", 1.0, 20.0), Impact("wall", 1.0, 45.0), Impact("wall", 1.0, 70.0))


# the report's PFC example for 8 % moisture (DESIGN 2), Rm the sphere radius
MOIST_FMAX_N, MOIST_SCR_M = 0.225111633, 0.001064675


@dataclass(frozen=True)
class MoistRelease:
    """Two 10 mm granite spheres at rest, the gap given as a fraction of the rupture gap 2 Scr."""

    gap_fraction: float

    def name(self) -> str:
        side = "inside" if self.gap_fraction < 1.0 else "outside"
        return f"moist pair, gap {self.gap_fraction:g} x 2Scr ({side})"

    @property
    def gap(self) -> float:
        return self.gap_fraction * 2.0 * MOIST_SCR_M

    def duration(self, cfg: ChainConfig) -> float:
        # twice the time to close the gap under the full Fmax (relative acceleration 2 Fmax / m)
        m = sphere_mass(RADIUS_M, cfg.particle.density_kg_m3)
        return 2.0 * math.sqrt(self.gap * m / MOIST_FMAX_N)


def moist_observables(gap: np.ndarray, dt: float) -> dict[str, float]:
    """From the surface gap per step: when the spheres first touch, how deep, the final gap."""
    touching = np.flatnonzero(gap < 0.0)
    return {"time to contact (s)": float(touching[0] * dt) if len(touching) else math.nan,
            "max overlap (m)": float(max(0.0, -gap.min())), "final gap (m)": float(gap[-1])}


MOIST_SCENES = (MoistRelease(0.75), MoistRelease(1.05))


@dataclass(frozen=True)
class BedState:
    mean_z_m: float
    fill_height_m: float          # highest particle top
    solid_fraction: float         # particle volume / cylinder volume up to the fill height
    max_speed_m_s: float
    wall_s: float
    steps: int = 0

    @property
    def ms_per_step(self) -> float:
        return 1e3 * self.wall_s / self.steps if self.steps else math.nan


def bed_state(cfg: ChainConfig, final_dump: Path, wall_s: float) -> BedState:
    """The same measures for every engine, from its final dump (id radius x y z vx vy vz)."""
    a = formats.last_frame(final_dump)
    r, z, v = a.column("radius"), a.column("z"), a.columns_of("vx", "vy", "vz")
    top = float(np.max(z + r))
    sf = float(np.sum(4.0 / 3.0 * math.pi * r**3) / (math.pi * cfg.container.radius_m**2 * top))
    return BedState(float(np.mean(z)), top, sf, float(np.max(np.linalg.norm(v, axis=1))), wall_s)


@dataclass(frozen=True)
class LoadedBody:
    """A chain's body loaded by one triangular pulse on the small bed: the LWD plate (report
    4.2.4; a disc, dims radius and thickness) or the DCP cone-rod (report 4.3.3-4.3.4; dims rod
    radius, apex angle in degrees, tip radius), released on the highest point under its
    footprint; run for the pulse and after_s more."""

    kind: str                      # disc | cone
    dims: tuple[float, ...]
    mass_kg: float
    peak_n: float
    rise_s: float
    fall_s: float
    after_s: float
    test: str = "lwd"              # the chain whose scenes it runs in

    @classmethod
    def plate(cls, cfg) -> "LoadedBody":
        c, p = cfg.load, cfg.plate
        return cls("disc", (p.radius_m, p.thickness_m), p.mass_kg, c.peak_force_n, c.rise_time_s, c.fall_time_s,
                   0.25 * (c.rise_time_s + c.fall_time_s))

    @classmethod
    def cone(cls, cfg, after_s: float = 0.01) -> "LoadedBody":
        """One triangular blow (blows.model 'triangle'), followed for after_s."""
        c, b = cfg.cone, cfg.blows
        return cls("cone", (c.rod_radius_m, c.apex_angle_deg, c.tip_radius_m), c.mass_kg, b.peak_force_n,
                   b.rise_time_s, b.fall_time_s, after_s, "dcp")

    @property
    def footprint_m(self) -> float:
        return self.dims[0]

    @property
    def seconds(self) -> float:
        return self.rise_s + self.fall_s + self.after_s

    @property
    def shape(self) -> bodies.Shape:
        """The body's shape (the cone on the cylinder's axis)."""
        return bodies.Disc(*self.dims) if self.kind == "disc" else bodies.Cone(*self.dims)

    def force(self, t: float) -> float:
        """The applied (downward) force at time t (report 4.2.4, 4.3.4)."""
        if t < self.rise_s:
            return self.peak_n * t / self.rise_s
        return self.peak_n * max(0.0, (self.rise_s + self.fall_s - t) / self.fall_s)

    def deck_force(self) -> str:
        r, f = self.rise_s, self.fall_s
        return (f'"{self.peak_n!r}*((time<{r!r})*time/{r!r}+(time>={r!r})*(time<{r + f!r})*'
                f'({r + f!r}-time)/{f!r})"')

    def kernel_body(self, z0: float, vz0: float):
        if self.kind == "disc":
            return Disc(self.dims[0], self.mass_kg, z0, vz0, load=self.force, thickness=self.dims[1])
        return ConeRod(*self.dims, self.mass_kg, z0, vz0, load=self.force)


@dataclass(frozen=True)
class LoadedState:
    peak_sink_um: float       # deepest the body went below where the pulse found it
    final_sink_um: float      # at the end of the run
    wall_s: float


def rest_z(bed: Bed, radius: float) -> float:
    """The highest point of any particle under a disc of this radius (where a body is released)."""
    rim = np.maximum(np.hypot(bed.x[:, 0], bed.x[:, 1]) - radius, 0.0)
    under = rim < bed.r
    return float(np.max(bed.x[under, 2] + np.sqrt(bed.r[under] ** 2 - rim[under] ** 2)))


def loaded_state(z0: float, z: np.ndarray, wall_s: float) -> LoadedState:
    return LoadedState(float(np.max(z0 - z)) * 1e6, float(z0 - z[-1]) * 1e6, wall_s)


@dataclass(frozen=True)
class CapillaryPair:
    """Two granite spheres touching, then pulled apart at constant speed: the bridge force on
    the one at rest against the gap. Default: the report's 8 % PFC example (Scr = 1.06 mm,
    V = (2 Scr)^3, report 5.1) on an unequal 10 mm / 6 mm pair, gamma_DEM = 7.56 N/m."""

    ri: float = 5e-3
    rj: float = 3e-3
    volume_m3: float = (2 * 1.06e-3) ** 3
    theta_rad: float = 0.0
    gamma_n_m: float = 7.56
    speed_m_s: float = 0.5
    dt_s: float = 1e-6

    @property
    def liquid_content(self) -> float:
        """LIGGGHTS's surfaceLiquidContentInitial giving Vbond = 0.05 c (V_i + V_j) = V (measured:
        the value is taken as a fraction of the solid volume, not the percent its manual says)."""
        return self.volume_m3 / (0.05 * 4.0 / 3.0 * math.pi * (self.ri**3 + self.rj**3))

    @property
    def rupture_m(self) -> float:
        return moist.rupture_gap(self.volume_m3, self.theta_rad)

    @classmethod
    def of_bed(cls, cfg: ChainConfig) -> "CapillaryPair":
        """The configuration's Model I bridge between two particles of the bed's mean radius."""
        r, m = float(np.mean(cfg.mixture.radii_m)), cfg.moisture
        return cls(ri=r, rj=r, volume_m3=m.bridge_volume_m3, theta_rad=m.contact_angle_rad,
                   gamma_n_m=m.surface_tension_n_m)

    def liggghts(self, rmin: float) -> dict:
        """The easo/capillary/viscous settings (liggghts_macros.lig.j2), its cut-off past the
        rupture gap of the smallest particles."""
        return {"max_ratio": 1.0 + 2.0 * self.rupture_m / rmin, "liquid_content": self.liquid_content,
                "gamma": self.gamma_n_m, "theta_deg": math.degrees(self.theta_rad)}

    def moist(self, cfg: ChainConfig) -> ChainConfig:
        """The configuration with this bridge as its Model I moisture, formed on contact."""
        return dataclasses.replace(cfg, moisture=MoistureSection(
            model="liquid_bridge", bridge_volume_m3=self.volume_m3, contact_angle_rad=self.theta_rad,
            surface_tension_n_m=self.gamma_n_m, bridges="contact"))

    def model_one(self, gap: np.ndarray) -> np.ndarray:
        """granlab's Model I force (toroidal bridge, report eqs. 9-12) at these full gaps."""
        return np.array([moist.bridge_force(0.5 * g, self.ri, self.rj, self.volume_m3, self.theta_rad,
                                            self.gamma_n_m) for g in gap])


@dataclass(frozen=True)
class CapillaryComparison:
    gap_m: np.ndarray
    liggghts_n: np.ndarray
    model_one_n: np.ndarray
    rupture_liggghts_m: float       # first sampled gap without force
    rupture_model_one_m: float      # Lian et al. (1 + theta/2) V^(1/3)
