"""Cross-checks (DESIGN 6): the same two-body scenes on LAMMPS and on the reference
kernel at several time steps, against the analytic values where they exist.

Each scene is described once from the chain configuration (materials, damping, friction) and
run by both engines; each observable gives one row: scene, observable, dt, analytic, LAMMPS,
kernel, their relative differences, and each engine's wall time.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from granlab.engines import bodies, formats, lammps
from granlab.physics import moisture as moist
from granlab.config.chain import ChainConfig
from granlab.physics.contact import effective_modulus, effective_shear_modulus, hill_coefficients, lammps_coeffs, sphere_mass
from granlab.engines.decks import preamble
from granlab.kernel.dem import Bed, ConeRod, Disc, Kernel, Law, Moisture
from granlab.kernel.twobody import head_on_pair
from granlab.physics.numerics import hertz_contact_time, hertz_max_overlap
from granlab.engines import liggghts
from granlab.engines.decks import render
from granlab.engines.plugin import plugin_path
from granlab.studies.bare import bare_deck
from granlab.chain.deck import suspended_particles
from granlab.chain.registry import STAGES
from granlab.chain.model import Scene
from granlab.run.manifest import stage_scene
from granlab.physics.contact import with_tangential_model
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


def run_kernel(cfg: ChainConfig, scene: Impact, dt: float, convention: str = "memo") -> Trace:
    p, other, alpha, mu = materials(cfg, scene)
    law = kernel_law(cfg, other, alpha, mu)
    x, v = initial_state(scene)
    n = len(x)
    bed = Bed(x, v, np.zeros((n, 3)), np.full(n, RADIUS_M), np.full(n, sphere_mass(RADIUS_M, p.density_kg_m3)))
    k = Kernel(bed, law, law, dt=dt, base=scene.kind == "wall", gravity=0.0, convention=convention)
    overlap: list[float] = []
    started = time.perf_counter()
    k.run(duration(cfg, scene), every=1, sample=lambda k: overlap.append(gap_overlap(scene, k.bed.x)))
    return Trace(np.array(overlap), final_velocity(scene, bed.v), bed.w[-1].copy(), time.perf_counter() - started)


def gap_overlap(scene: Impact, x: np.ndarray) -> float:
    return 2 * RADIUS_M - (x[1, 0] - x[0, 0]) if scene.kind == "pair" else RADIUS_M - x[0, 2]


def final_velocity(scene: Impact, v: np.ndarray) -> np.ndarray:
    return (v[1] - v[0]) if scene.kind == "pair" else v[0].copy()


def run_lammps(cfg: ChainConfig, scene: Impact, dt: float, workdir: Path) -> Trace:
    """The same impact with LAMMPS pair granular / fix wall/gran (the mapping of physics/contact.py)."""
    p, other, alpha, mu = materials(cfg, scene)
    args = lammps_coeffs(p, other, alpha, mu).pair_args()
    x, v = initial_state(scene)
    atoms = "\n".join(f"create_atoms 1 single {a[0]!r} {a[1]!r} {a[2]!r}\nset atom {i + 1} vx {b[0]!r} vy {b[1]!r} "
                      f"vz {b[2]!r}" for i, (a, b) in enumerate(zip(x.tolist(), v.tolist())))
    over = "2*{r}-(x[2]-x[1])" if scene.kind == "pair" else "{r}-z[1]"
    steps = int(round(duration(cfg, scene) / dt))
    deck = preamble() + f"""
region box block -0.05 0.05 -0.05 0.05 -0.05 0.05
create_box 1 box
{atoms}
set group all diameter {2 * RADIUS_M!r}
set group all density {p.density_kg_m3!r}
pair_style granular
pair_coeff * * {args}
{"fix base all wall/gran granular " + args + " zplane 0.0 NULL" if scene.kind == "wall" else ""}
fix integrate all nve/sphere
timestep {dt!r}
variable overlap equal {over.format(r=repr(RADIUS_M))}
fix record all print 1 "${{overlap}}" file overlap.txt screen no
run {steps}
"""
    started = time.perf_counter()
    lmp = lammps.run_commands(deck, workdir)
    wall = time.perf_counter() - started
    vel = np.array(lmp.numpy.extract_atom("v")[: len(x)], dtype=float)
    omega = np.array(lmp.numpy.extract_atom("omega")[: len(x)], dtype=float)
    lmp.close()
    overlap = np.loadtxt(workdir / "overlap.txt", comments="#", ndmin=1)
    return Trace(overlap, final_velocity(scene, vel), omega[-1], wall)


def run_liggghts(cfg: ChainConfig, scene: Impact, dt: float, workdir: Path) -> Trace:
    """The same impact on LIGGGHTS-PUBLIC (pair gran hertz, tangential history; the damping as the
    restitution that gives alpha, liggghts.restitution_for_alpha)."""
    alpha = cfg.contact.damping_alpha if scene.alpha is None else scene.alpha
    x, v = initial_state(scene)
    over = "2*{r}-(x[2]-x[1])" if scene.kind == "pair" else "{r}-z[1]"
    steps = int(round(duration(cfg, scene) / dt))
    deck = render("liggghts_impact.lig.j2", {
        "title": scene.name(), "skin": 0.2 * RADIUS_M, **liggghts.material_tables(cfg, 1, alpha),
        "diameter": 2 * RADIUS_M, "density": cfg.particle.density_kg_m3,
        "atoms": [dict(x=a[0], y=a[1], z=a[2], vx=b[0], vy=b[1], vz=b[2]) for a, b in zip(x.tolist(), v.tolist())],
        "wall": scene.kind == "wall", "dt": dt, "steps": steps, "overlap": over.format(r=repr(RADIUS_M))})
    (workdir / "impact.lig").write_text(deck)
    started = time.perf_counter()
    liggghts.run_deck(scene.name(), workdir, "impact.lig")
    wall = time.perf_counter() - started
    final = formats.last_frame(workdir / "final.dump")
    order = np.argsort(final.column("id"))
    v, w = final.columns_of("vx", "vy", "vz")[order], final.columns_of("omegax", "omegay", "omegaz")[order]
    overlap = np.loadtxt(workdir / "overlap.txt", comments="#", ndmin=1)
    return Trace(overlap, final_velocity(scene, v), w[-1], wall)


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


# ---- a moist pair released at rest: the attraction inside the law, both engines ----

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


def moist_kernel(cfg: ChainConfig, scene: MoistRelease, dt: float) -> tuple[np.ndarray, float]:
    law = bed_laws(cfg)[0]
    m = sphere_mass(RADIUS_M, cfg.particle.density_kg_m3)
    x = np.array([[0.0, 0.0, 0.0], [2.0 * RADIUS_M + scene.gap, 0.0, 0.0]])
    bed = Bed(x, np.zeros((2, 3)), np.zeros((2, 3)), np.full(2, RADIUS_M), np.full(2, m))
    k = Kernel(bed, law, law, dt=dt, base=False, gravity=0.0,
               moisture=Moisture("exponential", fmax=MOIST_FMAX_N, rm=RADIUS_M, scr=MOIST_SCR_M))
    gaps: list[float] = [scene.gap]      # step 0, as LAMMPS's fix print writes it
    started = time.perf_counter()
    k.run(scene.duration(cfg), every=1, sample=lambda k: gaps.append(k.bed.x[1, 0] - k.bed.x[0, 0] - 2 * RADIUS_M))
    return np.array(gaps), time.perf_counter() - started


def moist_lammps(cfg: ChainConfig, scene: MoistRelease, dt: float, workdir: Path) -> tuple[np.ndarray, float]:
    """The same pair on LAMMPS with pair granlab/hill (the exponential form inside the law)."""
    p = cfg.particle.material()
    steps = int(round(scene.duration(cfg) / dt))
    deck = preamble(str(plugin_path())) + f"""
region box block -0.05 0.05 -0.05 0.05 -0.05 0.05
create_box 1 box
create_atoms 1 single 0.0 0.0 0.0
create_atoms 1 single {2.0 * RADIUS_M + scene.gap!r} 0.0 0.0
set group all diameter {2 * RADIUS_M!r}
set group all density {p.density_kg_m3!r}
neighbor {2.5 * MOIST_SCR_M!r} bin
neigh_modify delay 0 every 1 check yes
pair_style granlab/hill moisture exponential {MOIST_FMAX_N!r} {RADIUS_M!r} {MOIST_SCR_M!r}
pair_coeff * * {effective_modulus(p, p)!r} {effective_shear_modulus(p, p)!r} {cfg.contact.damping_alpha!r} {cfg.contact.friction_particle!r}
fix integrate all nve/sphere
timestep {dt!r}
variable gap equal x[2]-x[1]-{2 * RADIUS_M!r}
fix record all print 1 "${{gap}}" file gap.txt screen no
run {steps}
"""
    started = time.perf_counter()
    lammps.run_commands(deck, workdir).close()
    wall = time.perf_counter() - started
    return np.loadtxt(workdir / "gap.txt", comments="#", ndmin=1), wall


MOIST_SCENES = (MoistRelease(0.75), MoistRelease(1.05))


def moist_rows(cfg: ChainConfig, scene: MoistRelease, dt: float, workdir: Path) -> list[Row]:
    (lg, lw), (kg, kw) = moist_lammps(cfg, scene, dt, workdir), moist_kernel(cfg, scene, dt)
    lo, ko = moist_observables(lg, dt), moist_observables(kg, dt)
    return [Row(scene.name(), name, dt, scene.gap if name == "final gap (m)" and scene.gap_fraction >= 1.0
                else math.nan, lo[name], ko[name], lw, kw) for name in ko]


def crosscheck(cfg: ChainConfig, workdir: Path, scenes=SCENES, timesteps=TIMESTEPS_S,
               with_liggghts: bool = False, moist_scenes=MOIST_SCENES) -> list[Row]:
    rows = []
    workdir.mkdir(parents=True, exist_ok=True)
    for scene in scenes:
        ref = analytic(cfg, scene)
        for dt in timesteps:
            lt, kt = run_lammps(cfg, scene, dt, workdir), run_kernel(cfg, scene, dt)
            lo, ko = observables(cfg, scene, lt, dt), observables(cfg, scene, kt, dt)
            kl = observables(cfg, scene, run_kernel(cfg, scene, dt, "lammps"), dt)
            gt = run_liggghts(cfg, scene, dt, workdir) if with_liggghts else None
            go = observables(cfg, scene, gt, dt) if gt else {}
            for name in ko:
                # the restitution of an oblique impact is not the head-on value
                exact = ref.get(name, math.nan) if not (scene.angle_deg and name == "restitution") else math.nan
                rows.append(Row(scene.name(), name, dt, exact, lo[name], ko[name], lt.wall_s, kt.wall_s, kl[name],
                                go.get(name, math.nan), gt.wall_s if gt else math.nan))
    for scene in moist_scenes:
        for dt in timesteps:
            rows += moist_rows(cfg, scene, dt, workdir)
    return rows


def write_csv(rows: list[Row], path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["scene", "observable", "dt_s", "analytic", "lammps", "kernel", "kernel_lammps_rules",
                    "kernel_vs_analytic", "lammps_vs_kernel", "lammps_vs_kernel_lammps_rules", "lammps_wall_s",
                    "kernel_wall_s", "liggghts", "liggghts_vs_kernel", "liggghts_wall_s"])
        for r in rows:
            w.writerow([r.scene, r.observable, r.dt_s, r.analytic, r.lammps, r.kernel, r.kernel_lammps_rules,
                        r.kernel_vs_analytic, r.lammps_vs_kernel, r.lammps_vs_kernel_lammps_rules, r.lammps_s,
                        r.kernel_s, r.liggghts, r.liggghts_vs_kernel, r.liggghts_s])


def table(rows: list[Row]) -> str:
    lig = any(not math.isnan(r.liggghts) for r in rows)
    head = (f"{'scene':28s} {'observable':20s} {'dt us':>6s} {'analytic':>12s} {'LAMMPS':>12s} {'kernel':>12s} "
            f"{'K/A-1':>9s} {'L/K-1':>9s} {'L/K*-1':>9s} {'L s':>6s} {'K s':>6s}"
            + (f" {'LIGGGHTS':>12s} {'G/K-1':>9s} {'G s':>6s}" if lig else ""))
    lines = [head]
    for r in rows:
        lines.append(f"{r.scene:28s} {r.observable:20s} {r.dt_s * 1e6:6.2f} {r.analytic:12.6g} {r.lammps:12.6g} "
                     f"{r.kernel:12.6g} {r.kernel_vs_analytic:9.2e} {r.lammps_vs_kernel:9.2e} "
                     f"{r.lammps_vs_kernel_lammps_rules:9.2e} {r.lammps_s:6.2f} {r.kernel_s:6.2f}"
                     + (f" {r.liggghts:12.6g} {r.liggghts_vs_kernel:9.2e} {r.liggghts_s:6.2f}" if lig else ""))
    lines.append("K/A: kernel against analytic; L/K: LAMMPS against the kernel (memo law); L/K*: against the kernel "
                 "with LAMMPS's sliding rule and lever arms" + ("; G/K: LIGGGHTS against the kernel" if lig else ""))
    return "\n".join(lines)


def plot(rows: list[Row], path: Path) -> bool:
    """Relative error against dt per observable (PNG); False when matplotlib is absent."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    fig, ax = plt.subplots(figsize=(8, 5))
    keys = sorted({(r.scene, r.observable) for r in rows})
    for scene, obs in keys:
        sel = [r for r in rows if (r.scene, r.observable) == (scene, obs)]
        dts = [r.dt_s * 1e6 for r in sel]
        err = [abs(r.lammps_vs_kernel) + 1e-16 for r in sel]
        ax.loglog(dts, err, marker="o", label=f"{scene}: {obs}")
    ax.set_xlabel("dt (us)")
    ax.set_ylabel("|LAMMPS / kernel - 1|")
    ax.legend(fontsize=5)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def rows_as_dicts(rows: list[Row]) -> list[dict]:
    return [dict(asdict(r), kernel_vs_analytic=r.kernel_vs_analytic, lammps_vs_kernel=r.lammps_vs_kernel)
            for r in rows]


# ---- a small bed settling in the cylinder, the same particles on each engine (issues 5, 8) ----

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


def settle_lammps(cfg: ChainConfig, workdir: Path, data: str, scene, seconds: float) -> BedState:
    """The bed on LAMMPS: the drop stage's bare deck (pair granular, the cylinder and the base,
    gravity; bench.bare_deck); a moist scene with its pair granlab/hill."""
    (workdir / "particles.data").write_text(data)
    deck = bare_deck(scene, "read_data particles.data", scene.steps(seconds),
                     after="write_dump all custom final.dump id radius x y z vx vy vz modify sort id",
                     plugin=str(plugin_path()) if scene.moisture else None)
    (workdir / "settle.lmp").write_text(deck)
    started = time.perf_counter()
    lammps.run_commands(deck, workdir).close()
    return bed_state(cfg, workdir / "final.dump", time.perf_counter() - started)


def settle_liggghts(cfg: ChainConfig, workdir: Path, data: str, scene, seconds: float) -> BedState:
    """The same bed on LIGGGHTS-PUBLIC (Hertz with the restitution that gives alpha); a moist
    scene (Model I) with its easo/capillary/viscous model of the same bridge volume."""
    n = len(cfg.mixture.radii_m)
    (workdir / "particles.data").write_text(liggghts.stage_data(data, n))
    c = scene.common
    bridge = CapillaryPair.of_bed(cfg) if scene.moisture else None
    capillary = bridge.liggghts(cfg.mixture.min_radius_m) if bridge else None
    deck = render("liggghts_settle.lig.j2", {
        "skin": c["skin"] + (bridge.rupture_m if bridge else 0.0), "classes": n,
        **liggghts.material_tables(cfg, n, cfg.contact.damping_alpha), "capillary": capillary,
        "radius": c["container_radius"], "gravity": c["gravity"], "dt": scene.dt, "steps": scene.steps(seconds)})
    (workdir / "settle.lig").write_text(deck)
    started = time.perf_counter()
    liggghts.run_deck("small-bed settling", workdir, "settle.lig")
    return bed_state(cfg, workdir / "final.dump", time.perf_counter() - started)


def bed_from_data(data: str) -> Bed:
    """A LAMMPS data file of spheres (read_data / write_data) as the kernel's bed."""
    d = formats.read_sphere_data(data)
    r = 0.5 * d.diameter
    return Bed(d.position, d.velocity, d.omega, r, d.density * 4.0 / 3.0 * math.pi * r**3)


def perturbed_data(data: str, eps_m: float, seed: int) -> str:
    """The same data file with every particle moved by eps_m times a standard normal deviate
    in each direction: the state an engine would reach after a round-off-sized disturbance."""
    head, rest = data.split("Atoms # sphere")
    atoms, tail = rest.split("Velocities")
    rng = np.random.default_rng(seed)
    lines = []
    for ln in atoms.strip("\n").splitlines():
        c = ln.split()
        if len(c) >= 7:
            c[4:7] = [repr(float(v) + eps_m * float(d)) for v, d in zip(c[4:7], rng.standard_normal(3))]
        lines.append(" ".join(c))
    return head + "Atoms # sphere\n\n" + "\n".join(ln for ln in lines if ln) + "\n\nVelocities" + tail


def bed_kernel(cfg: ChainConfig, bed: Bed, scene, discs=(), convention: str = "memo") -> Kernel:
    pp, pw = bed_laws(cfg)
    return Kernel(bed, pp, pw, dt=scene.dt, rc=cfg.container.radius_m, gravity=scene.common["gravity"],
                  discs=list(discs), convention=convention)


def settle_kernel(cfg: ChainConfig, workdir: Path, data: str, scene, seconds: float) -> BedState:
    """The same bed on the reference kernel (memo law, velocity Verlet)."""
    bed = bed_from_data(data)
    k = bed_kernel(cfg, bed, scene)
    started = time.perf_counter()
    k.run(seconds)
    wall = time.perf_counter() - started
    rows = [f"{i + 1} {ri!r} {x!r} {y!r} {z!r} {vx!r} {vy!r} {vz!r}"
            for i, (ri, (x, y, z), (vx, vy, vz)) in enumerate(zip(bed.r.tolist(), bed.x.tolist(), bed.v.tolist()))]
    (workdir / "final.dump").write_text("ITEM: ATOMS id radius x y z vx vy vz\n" + "\n".join(rows) + "\n")
    return bed_state(cfg, workdir / "final.dump", wall)


SETTLERS = {"lammps": settle_lammps, "liggghts": settle_liggghts, "kernel": settle_kernel}


def suspended_data(cfg: ChainConfig) -> str:
    """The chain's suspended packing as its drop stage writes it (a LAMMPS data file)."""
    return suspended_particles(cfg, cfg.container.radius_m + 2.0 * cfg.mixture.max_radius_m)[0]


def settle_scene(cfg: ChainConfig):
    """The drop stage's scene; moist from the start when the configuration has moisture."""
    return Scene(cfg, moist=True) if cfg.moisture.model != "none" else stage_scene(STAGES[f"{cfg.test}-drop"], cfg)


def settle_bed(cfg: ChainConfig, workdir: Path, seconds: float, engines=("lammps", "liggghts")) -> dict[str, BedState]:
    """The chain's suspended packing (its drop stage's data file) settling for a fixed time on
    each engine, at the chain's time step; with moisture (Model I, LAMMPS and LIGGGHTS) moist
    from the start."""
    scene = settle_scene(cfg)
    data = suspended_data(cfg)
    moist = scene.moisture is not None
    out = {}
    for name in engines:
        sub = workdir / (f"settle-{name}" + ("-moist" if moist else ""))
        sub.mkdir(parents=True, exist_ok=True)
        out[name] = dataclasses.replace(SETTLERS[name](cfg, sub, data, scene, seconds), steps=scene.steps(seconds))
    return out


def seed_beds(cfg: ChainConfig, workdir: Path, seconds: float, seeds: int) -> list[BedState]:
    """The same bed settled on LAMMPS from the suspended packings of other seeds (numerics.seed
    + 1, + 2, ...): the seed-to-seed spread the engines' differences are measured against."""
    out = []
    for k in range(1, seeds):
        c = dataclasses.replace(cfg, numerics=dataclasses.replace(cfg.numerics, seed=cfg.numerics.seed + k))
        out.append(settle_bed(c, workdir / f"seed{k}", seconds, ("lammps",))["lammps"])
    return out


def spread_line(label: str, beds: list[BedState]) -> str:
    """Largest minus smallest of each measure, relative to their mean."""
    def rel(f):
        v = np.array([getattr(b, f) for b in beds])
        return (v.max() - v.min()) / v.mean()
    return f"{label}: " + ", ".join(f"{f} {rel(f):.2%}" for f in ("mean_z_m", "fill_height_m", "solid_fraction"))


def bed_table(beds: dict[str, BedState], seconds: float, cfg: ChainConfig, seeds: list[BedState] = ()) -> str:
    lines = [f"small bed settling ({cfg.mixture.count} particles, cylinder radius {cfg.container.radius_m:g} m, "
             f"{seconds:g} s from the same suspended packing)",
             f"{'engine':10s} {'mean z (m)':>12s} {'fill (m)':>10s} {'solid fr.':>10s} {'max v (m/s)':>11s} "
             f"{'wall s':>7s} {'ms/step':>8s}"]
    for name, b in beds.items():
        lines.append(f"{name:10s} {b.mean_z_m:12.6g} {b.fill_height_m:10.5g} {b.solid_fraction:10.4f} "
                     f"{b.max_speed_m_s:11.3g} {b.wall_s:7.1f} {b.ms_per_step:8.4f}")
    a = beds["lammps"]
    for name, label in (("liggghts", "LIGGGHTS"), ("kernel", "kernel")):
        if name in beds:
            lines.append(f"{label} / LAMMPS - 1: " + ", ".join(
                f"{f} {getattr(beds[name], f) / getattr(a, f) - 1.0:+.2%}"
                for f in ("mean_z_m", "fill_height_m", "solid_fraction")))
    if len(beds) > 1:
        lines.append(spread_line(f"spread over the {len(beds)} engines", list(beds.values())))
    if seeds:
        lines.append(spread_line(f"spread over {len(seeds) + 1} seeds on LAMMPS", [a, *seeds]))
    return "\n".join(lines)


def write_bed_csv(beds: dict[str, BedState], path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["engine", "mean_z_m", "fill_height_m", "solid_fraction", "max_speed_m_s", "wall_s", "steps"])
        for name, b in beds.items():
            w.writerow([name, b.mean_z_m, b.fill_height_m, b.solid_fraction, b.max_speed_m_s, b.wall_s, b.steps])


# ---- a body loaded on the small bed, the same settled particles on each engine:
# the LWD plate under its pulse, the DCP cone-rod under one blow ----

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


def body_deck(scene, body: LoadedBody, z0: float, vz0: float, steps: int, loaded: bool, after: str = "") -> str:
    """granlab's body (fix granlab/body) on the bare particles, its height traced to body.txt."""
    b = scene.body("body", body.shape, body.mass_kg, "", vz0, load=loaded)
    every = max(1, steps // 2000)
    fix = ((f"variable load equal {body.deck_force()}\n" if loaded else "")
           + f"fix body all granlab/body {b['args']} z {z0!r}\n"
           f'fix trace all print {every} "$(time:%.12g) $(f_body[1]:%.12g) $(f_body[2]:%.12g)" '
           f"file body.txt screen no")
    return bare_deck(scene, "read_data bed.data", steps, extra=fix, after=after, plugin=str(plugin_path()))


def seated_body(cfg: ChainConfig, workdir: Path, data: str, scene, body: LoadedBody, seconds: float):
    """The body released from rest on the bed and left to seat (LAMMPS, no load): the particles
    (data file), the body's height and vertical velocity, the start of every engine."""
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "bed.data").write_text(data)
    z0 = rest_z(bed_from_data(data), body.footprint_m)
    lammps.run_commands(body_deck(scene, body, z0, 0.0, scene.steps(seconds), False,
                                  after="write_data seated.data"), workdir).close()
    _, z, vz = np.loadtxt(workdir / "body.txt", ndmin=2)[-1]
    return (workdir / "seated.data").read_text(), float(z), float(vz)


def loaded_lammps(cfg: ChainConfig, workdir: Path, data: str, scene, body: LoadedBody, z0: float,
                  vz0: float, tangential: str = "mindlin") -> LoadedState:
    """granlab's body on LAMMPS, loaded on the seated bed (particle-particle and wall contacts
    with LAMMPS's Mindlin spring `tangential`, contact.with_tangential_model)."""
    (workdir / "bed.data").write_text(data)
    deck = with_tangential_model(body_deck(scene, body, z0, vz0, scene.steps(body.seconds), True), tangential)
    (workdir / "body.lmp").write_text(deck)
    started = time.perf_counter()
    lammps.run_commands(deck, workdir).close()
    wall = time.perf_counter() - started
    return loaded_state(z0, np.loadtxt(workdir / "body.txt", ndmin=2)[:, 1], wall)


def loaded_kernel(cfg: ChainConfig, workdir: Path, data: str, scene, body: LoadedBody, z0: float,
                  vz0: float, convention: str = "memo") -> LoadedState:
    """The same body on the reference kernel on the same particles (the memo's tangential
    rules, or LAMMPS's: sliding rule and lever arms, report 9.5.1)."""
    bed = bed_from_data(data)
    kb = body.kernel_body(z0, vz0)
    k = bed_kernel(cfg, bed, scene, [kb], convention)
    z = [z0]
    started = time.perf_counter()
    k.run(body.seconds, every=10, sample=lambda kk: z.append(kk.discs[0].z))
    z.append(kb.z)
    return loaded_state(z0, np.array(z), time.perf_counter() - started)


def loaded_liggghts(cfg: ChainConfig, workdir: Path, data: str, scene, body: LoadedBody, z0: float,
                    vz0: float) -> LoadedState:
    """The same body on LIGGGHTS-PUBLIC: the chain's LIGGGHTS body (a mesh moved by its tracker
    atom, macros.lig.j2) under the same pulse."""
    n = len(cfg.mixture.radii_m)
    (workdir / "bed.data").write_text(liggghts.stage_data(data, n))
    c = scene.common
    mesh = scene.mesh("body", body.shape, body.mass_kg, True, "", "wall")
    mesh = dataclasses.replace(mesh, walls=(mesh,), fresh=(mesh.fix,))
    mesh.write_stl(workdir)
    loaded = {"id": "body", "z": repr(z0), "vz": vz0, "mesh": mesh,
              "vars": [("body_z", "v_body_1"), ("body_vz", "v_body_2")]}
    steps = scene.steps(body.seconds)
    deck = render("liggghts_body.lig.j2", {
        "skin": c["skin"], "classes": n, **liggghts.material_tables(cfg, n, cfg.contact.damping_alpha),
        "radius": c["container_radius"], "gravity": c["gravity"], "dt": scene.dt, "steps": steps,
        "load": body.deck_force(), "body": loaded, "every": max(1, steps // 2000),
        "tracker_diameter": liggghts.TRACKER_DIAMETER_M, "tracker_density": liggghts.TRACKER_DENSITY,
        "bodies_wall": liggghts.BODIES_WALL})
    (workdir / "body.lig").write_text(deck)
    started = time.perf_counter()
    liggghts.run_deck(f"{body.kind} on the small bed", workdir, "body.lig")
    wall = time.perf_counter() - started
    return loaded_state(z0, np.loadtxt(workdir / "body.txt", ndmin=2)[:, 1], wall)


LOADED = {"lammps": loaded_lammps, "kernel": loaded_kernel,
          "kernel-lammps-rules": functools.partial(loaded_kernel, convention="lammps"),
          "lammps-incremental": functools.partial(loaded_lammps, tangential="mindlin/force"),
          "liggghts": loaded_liggghts}
LOADED_ENGINES = ("lammps", "kernel", "kernel-lammps-rules")
# with LIGGGHTS: also LAMMPS with LIGGGHTS's incremental tangential spring (the measured cause)
LOADED_ENGINES_LIGGGHTS = LOADED_ENGINES + ("lammps-incremental", "liggghts")


def settled_bed_data(cfg: ChainConfig, workdir: Path, scene, seconds: float) -> str:
    """The chain's suspended packing settled on LAMMPS for a fixed time, as a data file."""
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "particles.data").write_text(suspended_data(cfg))
    lammps.run_commands(bare_deck(scene, "read_data particles.data", scene.steps(seconds),
                                  after="write_data settled.data"), workdir).close()
    return (workdir / "settled.data").read_text()


def load_scene(cfg: ChainConfig, body: LoadedBody):
    """The chain's load stage's scene (its time step)."""
    return stage_scene(STAGES[f"{body.test}-load"], cfg)


def seated_start(cfg: ChainConfig, workdir: Path, settle_s: float, seat_s: float, body: LoadedBody):
    """The chain's suspended packing settled settle_s on LAMMPS, the body released on it and
    seated seat_s: the particles (data file), the body's height and vertical velocity."""
    data = settled_bed_data(cfg, workdir / f"{body.kind}-bed", stage_scene(STAGES[f"{body.test}-drop"], cfg),
                            settle_s)
    return seated_body(cfg, workdir / f"{body.kind}-seat", data, load_scene(cfg, body), body, seat_s)


def loaded_bed(cfg: ChainConfig, workdir: Path, settle_s: float, seat_s: float, body: LoadedBody,
               engines=LOADED_ENGINES) -> dict[str, LoadedState]:
    """The body loaded on the bed settled for settle_s and seated for seat_s, on each engine
    from the same state, at the time step of the chain's load stage."""
    data, z0, vz0 = seated_start(cfg, workdir, settle_s, seat_s, body)
    scene = load_scene(cfg, body)
    out = {}
    for name in engines:
        sub = workdir / f"{body.kind}-{name}"
        sub.mkdir(parents=True, exist_ok=True)
        out[name] = LOADED[name](cfg, sub, data, scene, body, z0, vz0)
    return out


def loaded_table(states: dict[str, LoadedState], body: LoadedBody) -> str:
    what = (f"plate loaded on the small bed (radius {body.dims[0]:g} m" if body.kind == "disc" else
            f"cone-rod, one blow on the small bed (rod radius {body.dims[0]:g} m, apex {body.dims[1]:g} deg")
    lines = [f"{what}, {body.mass_kg:g} kg, {body.peak_n:g} N in {body.rise_s:g} + {body.fall_s:g} s, "
             f"{body.seconds:g} s in all)",
             f"{'engine':20s} {'peak sink (um)':>15s} {'final sink (um)':>16s} {'wall s':>7s}"]
    for name, p in states.items():
        lines.append(f"{name:20s} {p.peak_sink_um:15.4g} {p.final_sink_um:16.4g} {p.wall_s:7.1f}")
    a = states["lammps"]
    for name, b in states.items():
        if name != "lammps":
            lines.append(f"{name} / LAMMPS - 1: peak {b.peak_sink_um / a.peak_sink_um - 1.0:+.2%}, "
                         f"final {b.final_sink_um / a.final_sink_um - 1.0:+.2%}")
    return "\n".join(lines)


def write_loaded_csv(states: dict[str, LoadedState], path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["engine", "peak_sink_um", "final_sink_um", "wall_s"])
        for name, p in states.items():
            w.writerow([name, p.peak_sink_um, p.final_sink_um, p.wall_s])


# ---- LIGGGHTS's capillary bridge (easo/capillary/viscous) against granlab's Model I ----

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


def capillary_liggghts(cfg: ChainConfig, workdir: Path, pair: CapillaryPair) -> np.ndarray:
    """Rows (gap, force on the sphere at rest; + attractive) from LIGGGHTS."""
    rupture = pair.rupture_m
    steps = int(math.ceil(1.5 * rupture / pair.speed_m_s / pair.dt_s))
    deck = render("liggghts_capillary.lig.j2", {
        "skin": 2.0 * rupture, **liggghts.material_tables(cfg, 1, cfg.contact.damping_alpha),
        "capillary": pair.liggghts(min(pair.ri, pair.rj)), "ri": pair.ri, "rj": pair.rj,
        # touching by 10 steps' travel: the bridge forms on contact
        "start_x": pair.ri + pair.rj - 10 * pair.speed_m_s * pair.dt_s, "density": cfg.particle.density_kg_m3,
        "speed": pair.speed_m_s, "dt": pair.dt_s, "every": max(1, steps // 400), "steps": steps})
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "capillary.lig").write_text(deck)
    liggghts.run_deck("capillary pair", workdir, "capillary.lig")
    rows = np.loadtxt(workdir / "capillary.txt", comments="#", ndmin=2)
    return rows[rows[:, 0] > 0.0]


@dataclass(frozen=True)
class CapillaryComparison:
    gap_m: np.ndarray
    liggghts_n: np.ndarray
    model_one_n: np.ndarray
    rupture_liggghts_m: float       # first sampled gap without force
    rupture_model_one_m: float      # Lian et al. (1 + theta/2) V^(1/3)


def compare_capillary(cfg: ChainConfig, workdir: Path, pair: CapillaryPair = CapillaryPair()) -> CapillaryComparison:
    rows = capillary_liggghts(cfg, workdir, pair)
    gap, force = rows[:, 0], rows[:, 1]
    broken = gap[force == 0.0]
    return CapillaryComparison(gap, force, pair.model_one(gap), float(broken.min()) if len(broken) else math.nan,
                               pair.rupture_m)


def capillary_table(c: CapillaryComparison, points: int = 8) -> str:
    lines = ["liquid bridge pulled apart: LIGGGHTS easo/capillary/viscous (Soulie fit) against granlab Model I "
             "(toroidal bridge)",
             f"{'gap (mm)':>9s} {'LIGGGHTS (N)':>13s} {'Model I (N)':>12s} {'ratio':>7s}"]
    inside = np.nonzero(c.liggghts_n > 0.0)[0]
    for k in inside[np.linspace(0, len(inside) - 1, points).astype(int)] if len(inside) else []:
        ratio = c.liggghts_n[k] / c.model_one_n[k] if c.model_one_n[k] else math.nan
        lines.append(f"{1e3 * c.gap_m[k]:9.3f} {c.liggghts_n[k]:13.5g} {c.model_one_n[k]:12.5g} {ratio:7.3f}")
    lines.append(f"rupture gap: LIGGGHTS {1e3 * c.rupture_liggghts_m:.3f} mm (first sample without force), "
                 f"Model I {1e3 * c.rupture_model_one_m:.3f} mm (Lian et al.)")
    return "\n".join(lines)


def write_capillary_csv(c: CapillaryComparison, path: Path) -> None:
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["gap_m", "liggghts_n", "model_one_n"])
        w.writerows(zip(c.gap_m.tolist(), c.liggghts_n.tolist(), c.model_one_n.tolist()))
