"""The LWD stage chain (report 4.2, Appendix C.3): drop, compact, plate, load.

A stage is: build its deck context from the configuration (every number is
computed here), render, run through the engine boundary, parse, record. Each
stage reads its parent's final restart and writes its own, plus one restart
after each impact. Stages run in a scratch directory beside the final one and
replace it only when complete, so a failed stage leaves the previous outputs
and restarts intact.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from . import __version__, analysis, engine, outputs
from .config import LwdConfig, as_dict
from .contact import effective_modulus, effective_shear_modulus, lammps_coeffs
from .decks import render
from .errors import InstabilityError, LammpsRunError, StageOrderError
from .mixture import sample_radii, suspend
from .numerics import GRAVITY, choose_timestep, free_fall_speed, free_fall_time
from .plugin import plugin_path
from .rundir import atomic_write_text, diff_keys, read_json, sha256_file, write_json

DECK = "deck.lmp"
FINAL_RESTART = "final.restart"
BASE_SECTIONS = ("particle", "wall", "contact", "mixture", "container", "numerics", "settle", "drop")


@dataclass(frozen=True)
class Stage:
    name: str
    parent: str | None
    sections: tuple[str, ...]            # configuration sections the stage's result depends on
    phases: Callable[["Scene", dict], list[dict]]
    bodies_at_end: Callable[["Scene", dict], list[dict]] = lambda scene, parent: []
    template: str = "chained.lmp.j2"
    inherits_bodies: bool = False        # the parent's bodies carry on (same fix IDs, restored state)
    results: Callable[[LwdConfig, list, object], dict] = lambda cfg, events, history: {}
    surface_radius: Callable[[LwdConfig], float] = lambda cfg: cfg.container.radius_m


@dataclass
class Scene:
    """Numbers shared by every stage of one configuration (DESIGN 2 and 5)."""

    cfg: LwdConfig
    dt: float = 0.0
    timestep: object = None
    common: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        cfg = self.cfg
        p, w = cfg.particle.material(), cfg.wall.material()
        column = cfg.mixture.count * cfg.mixture.mean_volume_m3() / (
            cfg.drop.suspended_solid_fraction * math.pi * cfg.container.radius_m**2)
        impact_speed = max(free_fall_speed(column), free_fall_speed(cfg.compact.lid_lift_m) +
                           cfg.compact.lid_initial_speed_m_s)
        self.timestep = choose_timestep(cfg.mixture.min_radius_m, p, w, impact_speed,
                                        cfg.numerics.rayleigh_fraction, cfg.numerics.steps_per_contact,
                                        cfg.numerics.timestep_s)
        self.dt = self.timestep.dt_s
        pp = lammps_coeffs(p, p, cfg.contact.damping_alpha, cfg.contact.friction_particle)
        pw = lammps_coeffs(p, w, cfg.contact.damping_alpha, cfg.contact.friction_wall)
        n = cfg.numerics
        self.check_steps = max(1, round(n.check_interval_s / self.dt))
        self.common = {
            "granlab_version": __version__,
            "dt": self.dt,
            "skin": n.neighbor_skin_m or 0.2 * cfg.mixture.min_radius_m,
            "pair_args": pp.pair_args(),
            "wall_args": pw.pair_args(),
            "container_radius": cfg.container.radius_m,
            "gravity": GRAVITY,
            "check_steps": self.check_steps,
            "check_dt": self.check_steps * self.dt,
            "history_steps": max(1, round(n.history_interval_s / self.dt)),
            "tol_height_rate": cfg.settle.height_rate_m_s,
            "tol_velocity_rate": cfg.settle.velocity_rate_m_s2,
            "tol_body_speed": cfg.settle.body_speed_m_s,
            "done_marker": engine.DONE_MARKER,
            "history_title": outputs.HISTORY_TITLE,
            "history_print": outputs.HISTORY_PRINT,
        }

    def steps(self, seconds: float) -> int:
        return max(0, math.ceil(seconds / self.dt - 1e-9))

    def phase(self, index: int, tag: str, what: str, min_time: float, cap: float, restarts: list[str],
              **extra) -> dict:
        """A settling phase: at least min_time, at most cap (DESIGN 3 criterion in between)."""
        min_time = min(min_time, cap)
        check = self.check_steps * self.dt
        return {"index": index, "tag": tag, "what": what, "fixed": self.cfg.settle.fixed_durations,
                "min_steps": self.steps(min_time), "max_steps": self.steps(cap),
                "max_checks": max(1, math.ceil((cap - min_time) / check)), "restarts": restarts,
                "body_on": None, "body_off": None, "load": None, **extra}

    def body(self, ident: str, radius: float, thickness: float, mass: float, z: str, vz: float,
             load: bool = False) -> dict:
        """A steel body (lid, plate) against granite particles: memo eq. 15 moduli, wall friction."""
        p, w = self.cfg.particle.material(), self.cfg.wall.material()
        return {"id": ident, "radius": radius, "thickness": thickness, "mass": mass, "z": z, "vz": vz,
                "eeff": effective_modulus(p, w), "geff": effective_shear_modulus(p, w),
                "alpha": self.cfg.contact.damping_alpha, "mu": self.cfg.contact.friction_wall, "load": load}

    def plate(self, z: str) -> dict:
        c = self.cfg.plate
        return self.body("plate", c.radius_m, c.thickness_m, c.mass_kg, z, 0.0, load=True)


# ---- the four stages ------------------------------------------------------------------------

def drop_phases(scene: Scene, parent: dict) -> list[dict]:
    c = scene.cfg.drop
    return [scene.phase(1, "drop", "dry particles fall and settle (report 4.2.1)", c.min_time_s,
                        c.max_time_s, [FINAL_RESTART])]


def compact_phases(scene: Scene, parent: dict) -> list[dict]:
    c = scene.cfg.compact
    check = scene.check_steps * scene.dt
    # the lid needs to fall the lift height and rebound before settling can be judged
    min_time = 2.0 * free_fall_time(c.lid_lift_m) + 2.0 * check
    phases = []
    for i in range(1, c.impacts + 1):
        start = "c_surface" if i == 1 else "f_lid[1]"
        p = scene.phase(i, f"impact{i}", f"lid drop {i} (report 4.2.2)", min_time, c.impact_time_s,
                        [f"impact_{i}.restart"])
        p["body_on"] = scene.body("lid", scene.cfg.container.radius_m, c.lid_thickness_m, c.lid_mass_kg,
                                  f"$({start}+{c.lid_lift_m!r})", -c.lid_initial_speed_m_s)
        phases.append(p)
    phases[-1]["body_off"] = "lid"
    phases.append(scene.phase(c.impacts + 1, "settle", "lid removed, bed settles", 2.0 * check,
                              max(c.settle_time_s, 2.0 * check), [FINAL_RESTART]))
    return phases


def plate_phases(scene: Scene, parent: dict) -> list[dict]:
    c = scene.cfg.plate
    check = scene.check_steps * scene.dt
    p = scene.phase(1, "plate", "plate released from rest on the surface (report 4.2.3)",
                    2.0 * free_fall_time(c.release_gap_m) + 2.0 * check, c.max_time_s, [FINAL_RESTART])
    p["body_on"] = scene.plate(f"$(c_surface+{c.release_gap_m!r})")
    return [p]


def plate_at_end(scene: Scene, parent: dict) -> list[dict]:
    # z is restored from the restart file (same fix ID); the number here is the recorded end state
    return [scene.plate(repr(parent["results"]["plate_z_m"]))]


def load_phases(scene: Scene, parent: dict) -> list[dict]:
    c = scene.cfg.load
    pulse = c.rise_time_s + c.fall_time_s
    phases = []
    for i in range(1, c.impacts + 1):
        restarts = [f"impact_{i}.restart"] + ([FINAL_RESTART] if i == c.impacts else [])
        p = scene.phase(i, f"impact{i}", f"LWD load pulse {i} (report 4.2.4)", pulse, c.impact_time_s,
                        restarts)
        p["load"] = {"peak": c.peak_force_n, "rise": c.rise_time_s, "fall": c.fall_time_s,
                     "t0": "$(time:%.12g)", "z0": "$(v_body_z:%.12g)"}
        phases.append(p)
    return phases


def compact_results(cfg: LwdConfig, events: list[dict], history) -> dict:
    """Per lid impact: solid fraction below the lid and lid height (report 4.2.2)."""
    impacts = events[:-1]  # the last phase is the settling after the lid is removed
    return {"solid_fraction_per_impact": [e["solid_fraction"] for e in impacts],
            "lid_z_per_impact_m": [e["body_z_m"] for e in impacts]}


def plate_results(cfg: LwdConfig, events: list[dict], history) -> dict:
    return {"plate_z_m": events[-1]["body_z_m"]}


def load_results(cfg: LwdConfig, events: list[dict], history) -> dict:
    """Peak deflection per impact, Delta and E_LWD (report 4.2.4, eq. 6)."""
    c = cfg.load
    peaks = analysis.peak_deflections_um(history, list(range(1, c.impacts + 1)))
    delta = analysis.delta_um(peaks, c.averaged_impacts)
    e_lwd = analysis.e_lwd_mpa(delta, cfg.plate.radius_m, cfg.plate_stress_pa / 1e6, c.soil_poisson_ratio,
                               c.plate_rigidity_factor)
    return dict(plate_results(cfg, events, history), peak_deflections_um=peaks, delta_um=delta,
                e_lwd_mpa=e_lwd)


STAGES: dict[str, Stage] = {
    "lwd-drop": Stage("lwd-drop", None, BASE_SECTIONS, drop_phases, template="lwd-drop.lmp.j2"),
    "lwd-compact": Stage("lwd-compact", "lwd-drop", BASE_SECTIONS + ("compact",), compact_phases,
                         results=compact_results),
    "lwd-plate": Stage("lwd-plate", "lwd-compact", BASE_SECTIONS + ("compact", "plate"), plate_phases,
                       bodies_at_end=plate_at_end, results=plate_results,
                       surface_radius=lambda cfg: cfg.plate.radius_m),
    "lwd-load": Stage("lwd-load", "lwd-plate", BASE_SECTIONS + ("compact", "plate", "load"), load_phases,
                      bodies_at_end=plate_at_end, inherits_bodies=True, results=load_results,
                      surface_radius=lambda cfg: cfg.plate.radius_m),
}
CHAINS = {"lwd": ["lwd-drop", "lwd-compact", "lwd-plate", "lwd-load"]}


# ---- manifests ------------------------------------------------------------------------------

def stage_inputs(cfg: LwdConfig, stage: Stage) -> dict:
    full = as_dict(cfg)
    return {k: full[k] for k in stage.sections}


def manifest(stage_dir: Path) -> dict | None:
    path = stage_dir / "stage.json"
    return read_json(path) if path.exists() else None


def check_parent(rundir: Path, stage: Stage, cfg: LwdConfig) -> dict:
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
    changed = diff_keys(man["inputs"], expected)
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
            own: dict | None = None) -> dict[str, str]:
    """Every file the stage needs in its directory, as text, before anything runs (dry runs, tests)."""
    cfg = scene.cfg
    files: dict[str, str] = {}
    ctx = dict(scene.common, stage=stage.name, plugin_path=str(plugin_path()),
               surface_radius=stage.surface_radius(cfg), history_mode="append" if extend_s else "file")
    rmax = cfg.mixture.max_radius_m
    half = cfg.container.radius_m + 2.0 * rmax
    if stage.parent is None and not extend_s:
        files["particles.data"], column = suspended_particles(cfg, half)
        ctx["zcap"] = column + 2.0 * rmax
        ctx["data_file"] = "particles.data"
    else:
        fill = (own or parent)["results"]["surface_m"]
        ctx["zcap"] = 1.5 * fill + cfg.compact.lid_lift_m + 2.0 * rmax
        ctx["parent_restart"] = FINAL_RESTART if extend_s else f"../{stage.parent}/{FINAL_RESTART}"
    if extend_s:
        ctx["persistent_bodies"] = stage.bodies_at_end(scene, own)
        ctx["phases"] = [extension_phase(stage, scene, own, extend_s)]
    else:
        ctx["persistent_bodies"] = stage.bodies_at_end(scene, parent) if stage.inherits_bodies else []
        ctx["phases"] = stage.phases(scene, parent)
    files[DECK] = render(stage.template if not extend_s else "chained.lmp.j2", ctx)
    return files


def extension_phase(stage: Stage, scene: Scene, own: dict, seconds: float) -> dict:
    """Continue the stage's last phase for ``seconds`` (PFC: restore; cycle N; save)."""
    last = own["events"][-1]
    restarts = [FINAL_RESTART]
    p = scene.phase(last["phase"], "extend", f"extension of {last['tag']} by {seconds} s", seconds, seconds,
                    restarts, fixed=True)
    if stage.name == "lwd-load":
        c = scene.cfg.load
        p["restarts"] = [f"impact_{last['phase']}.restart", FINAL_RESTART]
        p["load"] = {"peak": c.peak_force_n, "rise": c.rise_time_s, "fall": c.fall_time_s,
                     "t0": repr(last["t_start_s"]), "z0": repr(last["body_z_start_m"])}
    return p


def suspended_particles(cfg: LwdConfig, half_width: float) -> tuple[str, float]:
    """LAMMPS data file of the suspended packing (report 4.2.1) and the column height."""
    m = cfg.mixture
    rng = np.random.default_rng(cfg.numerics.seed)
    radii = sample_radii(rng, m.counts(), m.radii_m, m.polydispersity)
    s = suspend(rng, radii, cfg.container.radius_m, cfg.drop.suspended_solid_fraction,
                gap_m=0.05 * m.min_radius_m, speed_m_s=cfg.drop.initial_speed_m_s)
    rmax = m.max_radius_m
    zhi = 2.0 * s.column_height_m + 0.2
    lines = [f"granlab suspended packing seed {cfg.numerics.seed} (SI units)", "",
             f"{len(radii)} atoms", "1 atom types", "",
             f"{-half_width!r} {half_width!r} xlo xhi", f"{-half_width!r} {half_width!r} ylo yhi",
             f"{-2.0 * rmax!r} {zhi!r} zlo zhi", "", "Atoms # sphere", ""]
    rho = cfg.particle.density_kg_m3
    lines += [f"{i + 1} 1 {2.0 * r!r} {rho!r} {x!r} {y!r} {z!r}"
              for i, (r, (x, y, z)) in enumerate(zip(s.radius.tolist(), s.position.tolist()))]
    lines += ["", "Velocities", ""]
    lines += [f"{i + 1} {vx!r} {vy!r} {vz!r} 0 0 0" for i, (vx, vy, vz) in enumerate(s.velocity.tolist())]
    return "\n".join(lines) + "\n", s.column_height_m


def stage_results(stage: Stage, cfg: LwdConfig, events: list[dict], history) -> dict:
    """The stage's key numbers, from the deck's own events and its history."""
    last = events[-1]
    res = {"surface_m": last["surface_m"], "solid_fraction": last["solid_fraction"],
           "end_reasons": [e["reason"] for e in events], "t_end_s": last["t_end_s"]}
    return dict(res, **stage.results(cfg, events, history))


def run_stage(rundir: Path, name: str, cfg: LwdConfig, launch: engine.Launch, extend_s: float = 0.0) -> StageResult:
    stage = STAGES[name]
    scene = Scene(cfg)
    parent = check_parent(rundir, stage, cfg)
    final_dir = rundir / name
    own = manifest(final_dir)
    if extend_s:
        if own is None or own.get("status") != "complete":
            raise StageOrderError(f"--extend: stage {name} is not complete in {rundir}; run it first")
        changed = diff_keys(own["inputs"], stage_inputs(cfg, stage))
        if changed:
            raise StageOrderError(f"--extend: stage {name} was made with different parameters: "
                                  f"{'; '.join(changed[:5])}")
    rundir.mkdir(parents=True, exist_ok=True)
    for stale in rundir.glob(f".{name}.*"):  # scratch left by a killed run of this stage
        shutil.rmtree(stale, ignore_errors=True)
    work = Path(tempfile.mkdtemp(dir=rundir, prefix=f".{name}."))
    try:
        if extend_s:
            shutil.copytree(final_dir, work, dirs_exist_ok=True)
        files = prepare(stage, scene, parent, extend_s, own)
        for fname, text in files.items():
            atomic_write_text(work / fname, text)
        started = time.time()
        status = {"stage": name, "status": "running", "started": started, "launch": launch.describe()}
        write_json(work / "stage.json", dict(own or {}, **status))
        engine.run_deck(name, work, DECK, launch)
        wall = time.time() - started
        history = outputs.parse_history(work)
        bad = analysis.check_finite(history)
        if bad:
            raise InstabilityError(f"stage {name}: {bad} became NaN or infinite near t = "
                                   f"{history['time_s'].iloc[-1]:.6g} s; lower numerics.timestep_s")
        outputs.write_history_csv(work, history)
        events = outputs.parse_events(work)
        man = {
            "stage": name, "status": "complete", "parent": stage.parent,
            "parent_final_restart_sha256": parent.get("final_restart_sha256"),
            "inputs": stage_inputs(cfg, stage),
            "final_restart_sha256": sha256_file(work / FINAL_RESTART),
            "granlab_version": __version__, "lammps_version": engine.lammps_version(),
            "seed": cfg.numerics.seed, "timestep_s": scene.dt, "timestep_source": scene.timestep.source,
            "rayleigh_time_s": scene.timestep.rayleigh_s, "contact_time_s": scene.timestep.contact_time_s,
            "launch": launch.describe(), "events": events,
            "wall_time_s": wall + ((own or {}).get("wall_time_s", 0.0) if extend_s else 0.0),
            "extensions_s": ((own or {}).get("extensions_s", []) + [extend_s]) if extend_s else [],
            "results": stage_results(stage, cfg, events, history),
        }
        write_json(work / "stage.json", man)
        _swap_in(work, final_dir)
    except LammpsRunError as exc:
        # keep what LAMMPS wrote for the user, beside (not over) the last good stage directory
        failed = rundir / f"{name}.failed"
        shutil.rmtree(failed, ignore_errors=True)
        work.rename(failed)
        raise LammpsRunError(name, exc.error_line, str(failed / "log.lammps")) from None
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    return StageResult(name, final_dir, man)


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
