"""The cross-check scenes run on each engine: LAMMPS, the reference kernel (memo's or LAMMPS's
conventions) and LIGGGHTS."""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from pathlib import Path

import numpy as np

from granlab.engines import formats, lammps
from granlab.config.chain import ChainConfig
from granlab.physics.contact import effective_modulus, effective_shear_modulus, lammps_coeffs, sphere_mass
from granlab.engines.decks import COLUMN_SPLIT
from granlab.kernel.dem import Bed, Kernel, Moisture
from granlab.engines import liggghts
from granlab.engines.decks import render
from granlab.engines.plugin import plugin_path
from granlab.studies.bare import bare_deck
from granlab.chain.deck import suspended_particles
from granlab.chain.registry import STAGES
from granlab.chain.model import Body, Scene
from granlab.run.manifest import stage_scene
from granlab.physics.contact import with_tangential_model
from granlab.studies.crosscheck.scenes import BedState, CapillaryComparison, CapillaryPair, Impact, LoadedBody, LoadedState, MOIST_FMAX_N, MOIST_SCENES, MOIST_SCR_M, MoistRelease, RADIUS_M, Row, SCENES, TIMESTEPS_S, Trace, analytic, bed_laws, bed_state, duration, final_velocity, gap_overlap, initial_state, kernel_law, loaded_state, materials, moist_observables, observables, rest_z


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


def impact_deck(cfg: ChainConfig, scene: Impact, dt: float, x, v) -> str:
    p, other, alpha, mu = materials(cfg, scene)
    over = "2*{r}-(x[2]-x[1])" if scene.kind == "pair" else "{r}-z[1]"
    return render("crosscheck_impact.lmp.j2", {
        "plugin_path": None, "processors": COLUMN_SPLIT, "spheres": list(zip(x.tolist(), v.tolist())),
        "diameter": 2 * RADIUS_M, "density": p.density_kg_m3, "pair_args": lammps_coeffs(p, other, alpha, mu).pair_args(),
        "wall": scene.kind == "wall", "dt": dt, "overlap": over.format(r=repr(RADIUS_M)),
        "steps": int(round(duration(cfg, scene) / dt))})


def run_lammps(cfg: ChainConfig, scene: Impact, dt: float, workdir: Path) -> Trace:
    """The same impact with LAMMPS pair granular / fix wall/gran (the mapping of physics/contact.py)."""
    x, v = initial_state(scene)
    deck = impact_deck(cfg, scene, dt, x, v)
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
    deck = render("crosscheck_moist.lmp.j2", {
        "plugin_path": str(plugin_path()), "processors": COLUMN_SPLIT, "second_x": 2.0 * RADIUS_M + scene.gap,
        "diameter": 2 * RADIUS_M, "density": p.density_kg_m3, "skin": 2.5 * MOIST_SCR_M, "fmax": MOIST_FMAX_N,
        "radius": RADIUS_M, "scr": MOIST_SCR_M, "dt": dt, "steps": int(round(scene.duration(cfg) / dt)),
        "pair_args": (f"{effective_modulus(p, p)!r} {effective_shear_modulus(p, p)!r} {cfg.contact.damping_alpha!r} "
                      f"{cfg.contact.friction_particle!r}")})
    started = time.perf_counter()
    lammps.run_commands(deck, workdir).close()
    wall = time.perf_counter() - started
    return np.loadtxt(workdir / "gap.txt", comments="#", ndmin=1), wall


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
        "skin": c.skin + (bridge.rupture_m if bridge else 0.0), "classes": n,
        **liggghts.material_tables(cfg, n, cfg.contact.damping_alpha), "capillary": capillary,
        "radius": c.container_radius, "gravity": c.gravity, "dt": scene.dt, "steps": scene.steps(seconds)})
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
    return Kernel(bed, pp, pw, dt=scene.dt, rc=cfg.container.radius_m, gravity=scene.common.gravity,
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


def body_deck(scene, body: LoadedBody, z0: float, vz0: float, steps: int, loaded: bool, after: str = "") -> str:
    """granlab's body (fix granlab/body) on the bare particles, its height traced to body.txt."""
    b = scene.body("body", body.shape, body.mass_kg, "", vz0, load=loaded)
    every = max(1, steps // 2000)
    fix = ((f"variable load equal {body.deck_force()}\n" if loaded else "")
           + f"fix body all granlab/body {b.args} z {z0!r}\n"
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
    # the chain's LIGGGHTS body with the crosscheck's two deck variables (no fix granlab/body args)
    loaded = Body("body", body.shape, "", repr(z0), vz0, (("body_z", "v_body_1"), ("body_vz", "v_body_2")), mesh)
    steps = scene.steps(body.seconds)
    deck = render("liggghts_body.lig.j2", {
        "skin": c.skin, "classes": n, **liggghts.material_tables(cfg, n, cfg.contact.damping_alpha),
        "radius": c.container_radius, "gravity": c.gravity, "dt": scene.dt, "steps": steps,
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


def compare_capillary(cfg: ChainConfig, workdir: Path, pair: CapillaryPair = CapillaryPair()) -> CapillaryComparison:
    rows = capillary_liggghts(cfg, workdir, pair)
    gap, force = rows[:, 0], rows[:, 1]
    broken = gap[force == 0.0]
    return CapillaryComparison(gap, force, pair.model_one(gap), float(broken.min()) if len(broken) else math.nan,
                               pair.rupture_m)
