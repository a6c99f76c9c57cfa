"""Two-body scenes of any kind: two spheres, or a sphere and the wall z = 0, each with its own
radius, material, position, velocity and spin; run on every engine granlab has and measured
the same way from one per-step trace (docs/contact-law.md).

A scene comes from a TOML file (units in the key names; ``load_scene``) or from Python
(``TwoBodyScene``). The time step follows from the Hertz contact time of the normal approach,
the box and the run's length from the scene. Engines: LAMMPS pair granular (with fix wall/gran
for the wall; LAMMPS's own tangential rule, mindlin), granlab/hill under each tangential rule
(the wall as a fixed ``granlab/body`` disc, so that its contact takes the rule too), the
reference kernel under each rule, and LIGGGHTS-PUBLIC (its own rule, 'tangential history').
"""

from __future__ import annotations

import csv
import math
import time
import tomllib
from dataclasses import MISSING, dataclass, fields
from pathlib import Path

import numpy as np

from granlab.engines import formats, lammps
from granlab.physics.contact import Material, effective_modulus, effective_shear_modulus, lammps_coeffs, sphere_mass
from granlab.errors import ConfigError
from granlab.kernel.dem import TANGENTIAL_RULES, Bed, Kernel, Law
from granlab.physics.numerics import hertz_contact_time
from granlab.config.chain import stage_file
from granlab.engines.decks import COLUMN_SPLIT
from granlab.engines.plugin import plugin_path
from granlab.engines import liggghts
from granlab.engines.decks import render
from granlab.engines.liggghts import restitution_for_alpha

Vector = tuple[float, float, float]
ZERO: Vector = (0.0, 0.0, 0.0)


def _vector(where: str, value) -> Vector:
    try:
        vec = tuple(float(c) for c in value)
    except (TypeError, ValueError):
        vec = ()
    if len(vec) != 3 or not all(math.isfinite(c) for c in vec):
        raise ConfigError(f"{where} must be three finite numbers [x, y, z], got {value!r}")
    return vec  # type: ignore[return-value]


def _positive(where: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ConfigError(f"{where} must be a number > 0, got {value!r}")


def _poisson(where: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and -1.0 < value < 0.5):
        raise ConfigError(f"{where} must lie in (-1, 0.5) (an isotropic solid), got {value!r}")


@dataclass(frozen=True)
class SceneSphere:
    """One sphere: its size and material, and its state at the start."""

    radius_m: float
    density_kg_m3: float
    youngs_modulus_pa: float
    poisson_ratio: float
    position_m: Vector
    velocity_m_s: Vector = ZERO
    spin_rad_s: Vector = ZERO

    def check(self, where: str) -> None:
        for key in ("radius_m", "density_kg_m3", "youngs_modulus_pa"):
            _positive(f"{where}.{key}", getattr(self, key))
        _poisson(f"{where}.poisson_ratio", self.poisson_ratio)
        for key in ("position_m", "velocity_m_s", "spin_rad_s"):
            object.__setattr__(self, key, _vector(f"{where}.{key}", getattr(self, key)))

    @property
    def material(self) -> Material:
        return Material(self.youngs_modulus_pa, self.poisson_ratio, self.density_kg_m3)

    @property
    def mass(self) -> float:
        return sphere_mass(self.radius_m, self.density_kg_m3)

    @property
    def inertia(self) -> float:
        return 0.4 * self.mass * self.radius_m**2     # solid sphere


@dataclass(frozen=True)
class SceneWall:
    """The plane z = 0, at rest, the sphere above it."""

    youngs_modulus_pa: float
    poisson_ratio: float

    def check(self, where: str) -> None:
        _positive(f"{where}.youngs_modulus_pa", self.youngs_modulus_pa)
        _poisson(f"{where}.poisson_ratio", self.poisson_ratio)

    @property
    def material(self) -> Material:
        return Material(self.youngs_modulus_pa, self.poisson_ratio, 1.0)   # its density never enters


@dataclass(frozen=True)
class TwoBodyScene:
    """Two spheres, or one sphere and the wall; one contact law between them (report Appendix
    D: Hertz-Mindlin with Tsuji damping alpha and Coulomb friction). dt_s = None: the Hertz
    contact time of the approach over steps_per_contact."""

    name: str
    spheres: tuple[SceneSphere, ...]
    wall: SceneWall | None = None
    friction: float = 0.3
    damping_alpha: float = 0.0
    steps_per_contact: int = 400
    dt_s: float | None = None

    def __post_init__(self) -> None:
        where = f"scene '{self.name}'"
        object.__setattr__(self, "spheres", tuple(self.spheres))
        if len(self.spheres) + (self.wall is not None) != 2:
            raise ConfigError(f"{where}: give two [[sphere]] tables, or one [[sphere]] and a [wall] "
                              f"(got {len(self.spheres)} spheres and {'a' if self.wall else 'no'} wall)")
        for k, s in enumerate(self.spheres):
            s.check(f"{where}: sphere {k + 1}")
        if self.wall is not None:
            self.wall.check(f"{where}: wall")
        if not (isinstance(self.friction, (int, float)) and 0.0 <= self.friction <= 10.0):
            raise ConfigError(f"{where}: friction must lie in [0, 10], got {self.friction!r}")
        if not (isinstance(self.damping_alpha, (int, float)) and 0.0 <= self.damping_alpha < math.sqrt(5.0)):
            raise ConfigError(f"{where}: damping_alpha must lie in [0, sqrt 5) (report eq. 16), "
                              f"got {self.damping_alpha!r}")
        if not (isinstance(self.steps_per_contact, int) and self.steps_per_contact >= 20):
            raise ConfigError(f"{where}: steps_per_contact must be an integer >= 20, got {self.steps_per_contact!r}")
        if self.dt_s is not None:
            _positive(f"{where}: dt_s", self.dt_s)
        if self.gap0 <= 0.0:
            raise ConfigError(f"{where}: the bodies overlap at the start by {-self.gap0:.3g} m; "
                              "start them apart (the contact history would start mid-contact)")
        if self.approach_speed <= 0.0:
            raise ConfigError(f"{where}: the bodies do not approach each other (normal speed "
                              f"{self.approach_speed:.3g} m/s); give a velocity towards the contact")

    # ---- geometry and the contact of the approach ----

    @property
    def first(self) -> SceneSphere:
        return self.spheres[0]

    def normal(self, x1: np.ndarray, x2: np.ndarray | None) -> np.ndarray:
        """Unit normal from sphere 1's centre towards the other body."""
        if x2 is None:
            return np.array([0.0, 0.0, -1.0])
        d = np.asarray(x2) - np.asarray(x1)
        return d / np.linalg.norm(d)

    @property
    def gap0(self) -> float:
        s1 = self.first
        if self.wall is not None:
            return s1.position_m[2] - s1.radius_m
        s2 = self.spheres[1]
        return float(np.linalg.norm(np.subtract(s2.position_m, s1.position_m))) - s1.radius_m - s2.radius_m

    def contact_velocity(self, x, v, w, n) -> np.ndarray:
        """Velocity of sphere 1's surface against the other's at the contact point along n."""
        s = self.spheres
        vc = v[0] + np.cross(w[0], s[0].radius_m * n)
        if len(s) == 2:
            vc = vc - v[1] - np.cross(w[1], -s[1].radius_m * n)
        return vc

    def initial_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return tuple(np.array([getattr(s, k) for s in self.spheres], dtype=float)
                     for k in ("position_m", "velocity_m_s", "spin_rad_s"))  # type: ignore[return-value]

    def first_normal(self) -> np.ndarray:
        x, _, _ = self.initial_state()
        return self.normal(x[0], x[1] if len(x) == 2 else None)

    @property
    def approach_speed(self) -> float:
        """Normal speed of approach at the start (> 0 when the bodies come together)."""
        x, v, w = self.initial_state()
        n = self.first_normal()
        return float(self.contact_velocity(x, v, w, n) @ n)

    @property
    def other_material(self) -> Material:
        return self.wall.material if self.wall is not None else self.spheres[1].material

    @property
    def reff(self) -> float:
        r = [s.radius_m for s in self.spheres]
        return r[0] if len(r) == 1 else r[0] * r[1] / (r[0] + r[1])

    @property
    def meff(self) -> float:
        m = [s.mass for s in self.spheres]
        return m[0] if len(m) == 1 else m[0] * m[1] / (m[0] + m[1])

    @property
    def eeff(self) -> float:
        return effective_modulus(self.first.material, self.other_material)

    @property
    def geff(self) -> float:
        return effective_shear_modulus(self.first.material, self.other_material)

    @property
    def law(self) -> Law:
        return Law(self.eeff, self.geff, self.damping_alpha, self.friction)

    @property
    def contact_time(self) -> float:
        """Hertz contact time of the normal approach (elastic; Johnson 1985, ch. 11)."""
        return hertz_contact_time(self.meff, self.reff, self.eeff, self.approach_speed)

    @property
    def dt(self) -> float:
        return self.dt_s if self.dt_s is not None else self.contact_time / self.steps_per_contact

    @property
    def duration(self) -> float:
        """The gap closed at the approach speed, then twice the contact time (damping lengthens it)."""
        return self.gap0 / self.approach_speed + 2.0 * self.contact_time

    @property
    def steps(self) -> int:
        return int(math.ceil(self.duration / self.dt))

    def box(self) -> tuple[np.ndarray, np.ndarray]:
        """A box no sphere can leave: the start's extent grown by the farthest a sphere can go
        with all the scene's kinetic energy."""
        x, v, w = self.initial_state()
        energy = sum(0.5 * s.mass * float(vi @ vi) + 0.5 * s.inertia * float(wi @ wi)
                     for s, vi, wi in zip(self.spheres, v, w))
        reach = math.sqrt(2.0 * energy / min(s.mass for s in self.spheres)) * self.duration
        pad = reach + 2.0 * max(s.radius_m for s in self.spheres)
        lo, hi = x.min(axis=0) - pad, x.max(axis=0) + pad
        if self.wall is not None:
            lo[2] = min(lo[2], -pad)
        return lo, hi


def scene_from_dict(data: dict, name: str = "scene") -> TwoBodyScene:
    """A scene from a TOML document's tables ([scene], [[sphere]], [wall]); unknown keys refused."""
    def table(raw, cls, where):
        if not isinstance(raw, dict):
            raise ConfigError(f"{where} must be a table")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(raw) - known)
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
        missing = [f.name for f in fields(cls) if f.name not in raw and f.default is MISSING]
        if missing:
            raise ConfigError(f"{where}: missing key(s) {', '.join(missing)}")
        return cls(**raw)

    unknown = sorted(set(data) - {"scene", "sphere", "wall"})
    if unknown:
        raise ConfigError(f"{name}: unknown table(s) {', '.join(unknown)}; a scene has [scene], [[sphere]], [wall]")
    head = dict(data.get("scene", {}))
    head.setdefault("name", name)
    spheres = data.get("sphere", [])
    if not isinstance(spheres, list):
        raise ConfigError(f"{name}: write the spheres as [[sphere]] tables")
    body = [table(s, SceneSphere, f"{name}: [[sphere]] {k + 1}") for k, s in enumerate(spheres)]
    wall = table(data["wall"], SceneWall, f"{name}: [wall]") if "wall" in data else None
    known = {f.name for f in fields(TwoBodyScene)} - {"spheres", "wall"}
    extra = sorted(set(head) - known)
    if extra:
        raise ConfigError(f"{name}: [scene] unknown key(s) {', '.join(extra)}; known: {', '.join(sorted(known))}")
    return TwoBodyScene(spheres=tuple(body), wall=wall, **head)


def resolve_scene_file(name: str | Path) -> Path:
    """A path, or the name of a scene shipped in stages/ (e.g. 'steel-pair-psi4')."""
    path = Path(name)
    if path.is_file():
        return path
    builtin = stage_file(f"{path.stem.removesuffix('.scene')}.scene")
    if builtin.exists():
        return builtin
    shipped = sorted(p.name.removesuffix(".scene.toml") for p in builtin.parent.glob("*.scene.toml"))
    raise ConfigError(f"{name}: no such scene file (built-in ones: {', '.join(shipped)})")


def load_scene(name: str | Path) -> TwoBodyScene:
    """A scene from a TOML file or a built-in scene's name (resolve_scene_file)."""
    path = resolve_scene_file(name)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"scene file {path} not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"scene file {path}: {exc}") from None
    return scene_from_dict(data, path.name.removesuffix(".toml").removesuffix(".scene"))


# ---- traces: the state of both bodies at every step, from any engine ----

@dataclass
class Trace:
    """Per step 0..N: positions, velocities, spins, and the contact force and torque on each
    sphere (rows: spheres in scene order)."""

    engine: str
    dt: float
    x: np.ndarray          # (steps + 1, spheres, 3)
    v: np.ndarray
    w: np.ndarray
    f: np.ndarray
    tq: np.ndarray
    wall_s: float


# the incremental rule with LAMMPS granular's other two conventions: friction limit mu |Fn|,
# its contact geometry (pair granlab/hill 'coulomb absolute geometry lammps'; kernel 'lammps')
AS_GRANULAR = "as-granular"
RULES = (*TANGENTIAL_RULES, AS_GRANULAR)


def engines(with_liggghts: bool = False) -> list[str]:
    """Every engine a scene can run on: LAMMPS's law, granlab/hill and the kernel per rule (and
    as pair granular's conventions)."""
    names = ["granular"] + [f"hill-{r}" for r in RULES] + [f"kernel-{r}" for r in RULES]
    return names + (["liggghts"] if with_liggghts else [])


def run(scene: TwoBodyScene, name: str, workdir: Path) -> Trace:
    """The scene on one engine (engines())."""
    if name.startswith("kernel-"):
        return run_kernel(scene, name.removeprefix("kernel-"))
    sub = Path(workdir) / name
    sub.mkdir(parents=True, exist_ok=True)
    if name == "liggghts":
        return run_liggghts(scene, sub)
    if name == "granular" or name.startswith("hill-"):
        return run_lammps(scene, name, sub)
    raise ConfigError(f"unknown engine '{name}'; one of {', '.join(engines(True))}")


def run_kernel(scene: TwoBodyScene, rule: str) -> Trace:
    """The reference kernel (velocity Verlet, the memo's lever arms) under one tangential rule."""
    x, v, w = scene.initial_state()
    s = scene.spheres
    bed = Bed(x, v, w, np.array([b.radius_m for b in s]), np.array([b.mass for b in s]))
    wall_law = Law(scene.eeff, scene.geff, scene.damping_alpha, scene.friction)
    started = time.perf_counter()
    convention = "lammps" if rule == AS_GRANULAR else "memo"
    k = Kernel(bed, scene.law, wall_law, dt=scene.dt, base=scene.wall is not None, gravity=0.0,
               tangential_rule="incremental" if rule == AS_GRANULAR else rule, convention=convention)
    frames = [[a.copy() for a in (bed.x, bed.v, bed.w, k.f, k.tq)]]
    for _ in range(scene.steps):
        k.step()
        frames.append([a.copy() for a in (bed.x, bed.v, bed.w, k.f, k.tq)])
    wall = time.perf_counter() - started
    x, v, w, f, tq = (np.array([fr[i] for fr in frames]) for i in range(5))
    return Trace(f"kernel-{rule}", scene.dt, x, v, w, f, tq, wall)


def _spheres(scene: TwoBodyScene) -> list[dict]:
    return [{"x": x, "y": y, "z": z, "diameter": 2 * b.radius_m, "density": b.density_kg_m3,
             "vx": vx, "vy": vy, "vz": vz, "wx": wx, "wy": wy, "wz": wz}
            for b in scene.spheres
            for (x, y, z), (vx, vy, vz), (wx, wy, wz) in [(b.position_m, b.velocity_m_s, b.spin_rad_s)]]


def _lammps_law(scene: TwoBodyScene, name: str) -> dict:
    """pair_style, each pair's coefficients and the wall of one LAMMPS engine."""
    s, a, mu = scene.spheres, scene.damping_alpha, scene.friction
    mats = [b.material for b in s]
    pairs = [(i, j) for i in range(len(s)) for j in range(i, len(s))]
    if name == "granular":
        wall = (f"fix wall all wall/gran granular {lammps_coeffs(mats[0], scene.wall.material, a, mu).pair_args()} "
                "zplane 0.0 NULL") if scene.wall is not None else ""
        return {"pair_style": "granular", "wall": wall,
                "pair_coeffs": [(i + 1, j + 1, lammps_coeffs(mats[i], mats[j], a, mu).pair_args()) for i, j in pairs]}
    rule = name.removeprefix("hill-")
    options = f"tangential {rule}" if rule != AS_GRANULAR else "tangential incremental coulomb absolute geometry lammps"
    wall = ""
    if scene.wall is not None:
        # the wall as a fixed granlab/body disc whose top face is z = 0, wider than any path
        lo, hi = scene.box()
        radius, thick = 2.0 * float(np.max(np.abs([lo[:2], hi[:2]]))), s[0].radius_m
        wall = (f"fix wall all granlab/body disc {radius!r} {thick!r} mass 1.0 z {-thick!r} "
                f"hertz {scene.eeff!r} {scene.geff!r} {a!r} {mu!r} gravity 0.0 fixed yes {options}")
    return {"pair_style": f"granlab/hill {options}", "wall": wall,
            "pair_coeffs": [(i + 1, j + 1, f"{effective_modulus(mats[i], mats[j])!r} "
                             f"{effective_shear_modulus(mats[i], mats[j])!r} {a!r} {mu!r}") for i, j in pairs]}


def lammps_deck(scene: TwoBodyScene, name: str) -> str:
    """The deck of a LAMMPS engine: every step's state dumped at full precision."""
    lo, hi = scene.box()
    return render("two_body.lmp.j2", {
        "plugin_path": str(plugin_path()) if name.startswith("hill-") else None, "processors": COLUMN_SPLIT,
        "bounds": list(zip(lo.tolist(), hi.tolist())), "spheres": _spheres(scene),
        "skin": 0.5 * min(b.radius_m for b in scene.spheres), "dt": scene.dt, "steps": scene.steps,
        **_lammps_law(scene, name)})


def read_dump(path: Path, spheres: int) -> np.ndarray:
    """A 'dump custom' of every step as (frames, spheres, columns after the id)."""
    a = np.array([f.rows[:, 1:] for f in formats.frames(path)])
    return a.reshape(-1, spheres, a.shape[-1])


def trace_from_dump(scene: TwoBodyScene, name: str, path: Path, wall_s: float) -> Trace:
    a = read_dump(path, len(scene.spheres))
    return Trace(name, scene.dt, a[..., 0:3], a[..., 3:6], a[..., 6:9], a[..., 9:12], a[..., 12:15], wall_s)


def run_lammps(scene: TwoBodyScene, name: str, workdir: Path) -> Trace:
    deck = lammps_deck(scene, name)
    (workdir / "scene.lmp").write_text(deck)
    started = time.perf_counter()
    lammps.run_commands(deck, workdir).close()
    return trace_from_dump(scene, name, workdir / "trace.dump", time.perf_counter() - started)


def run_liggghts(scene: TwoBodyScene, workdir: Path) -> Trace:
    """The scene on LIGGGHTS-PUBLIC: Hertz with 'tangential history' (its own rule), the damping
    as the restitution that gives alpha (liggghts.restitution_for_alpha)."""
    deck = render("liggghts_scene.lig.j2", liggghts_inputs(scene))
    (workdir / "scene.lig").write_text(deck)
    started = time.perf_counter()
    liggghts.run_deck(scene.name, workdir, "scene.lig")
    return trace_from_dump(scene, "liggghts", workdir / "trace.dump", time.perf_counter() - started)


def liggghts_inputs(scene: TwoBodyScene) -> dict:
    s = scene.spheres
    mats = [b.material for b in s] + ([scene.wall.material] if scene.wall is not None else [])
    n = len(mats)
    lo, hi = scene.box()
    x, v, w = scene.initial_state()
    return {"title": scene.name, "types": n, "box": list(zip(lo.tolist(), hi.tolist())),
            "youngs": [m.youngs_modulus_pa for m in mats], "poisson": [m.poisson_ratio for m in mats],
            "restitution": restitution_for_alpha(scene.damping_alpha), "friction": scene.friction,
            "skin": 0.5 * min(b.radius_m for b in s), "wall_type": n if scene.wall is not None else None,
            "atoms": [dict(type=k + 1, x=xi, v=vi, w=wi, d=2 * b.radius_m, rho=b.density_kg_m3)
                      for k, (b, xi, vi, wi) in enumerate(zip(s, x.tolist(), v.tolist(), w.tolist()))],
            "dt": scene.dt, "steps": scene.steps}


# ---- observables, the same for every engine ----

@dataclass
class Contact:
    """The contact in each frame: overlap, normal (sphere 1 -> other), normal and tangential
    force on sphere 1."""

    overlap: np.ndarray
    n: np.ndarray
    fn: np.ndarray          # > 0 repulsive
    ft: np.ndarray          # (frames, 3)


def contact_of(scene: TwoBodyScene, t: Trace) -> Contact:
    s = scene.spheres
    if scene.wall is None:
        d = t.x[:, 1] - t.x[:, 0]
        dist = np.linalg.norm(d, axis=1)
        n = d / dist[:, None]
        overlap = s[0].radius_m + s[1].radius_m - dist
    else:
        n = np.tile([0.0, 0.0, -1.0], (len(t.x), 1))
        overlap = s[0].radius_m - t.x[:, 0, 2]
    f1 = t.f[:, 0]
    along = np.einsum("ij,ij->i", f1, n)
    return Contact(overlap, n, -along, f1 - along[:, None] * n)


def observables(scene: TwoBodyScene, t: Trace) -> dict[str, float]:
    """Maximum overlap, peak normal force, contact time; normal and tangential restitution at
    the contact point, v_t'/(mu v_n), the rebound angle, sphere 1's spin after; and the energy
    audit (audit())."""
    c = contact_of(scene, t)
    touching = np.flatnonzero(c.overlap > 0.0)
    out = {"max overlap (m)": float(c.overlap.max()), "peak normal force (N)": float(c.fn.max()),
           "contact time (s)": float(len(touching) * t.dt)}
    if not len(touching) or touching[-1] == len(c.overlap) - 1:
        raise ConfigError(f"scene '{scene.name}' on {t.engine}: the bodies "
                          + ("never touched" if not len(touching) else "were still in contact at the end"))
    n0, n1 = c.n[touching[0]], c.n[touching[-1]]
    before = scene.contact_velocity(t.x[0], t.v[0], t.w[0], n0)
    after = scene.contact_velocity(t.x[-1], t.v[-1], t.w[-1], n1)
    vn, vn_after = float(before @ n0), float(after @ n1)
    vt_before, vt_after = before - vn * n0, after - vn_after * n1
    out["normal restitution"] = -vn_after / vn
    speed_t = float(np.linalg.norm(vt_before))
    if speed_t > 1e-9 * vn:
        tangent = vt_before / speed_t
        along = float(vt_after @ tangent)
        out["tangential restitution"] = -along / speed_t
        if scene.friction > 0.0:
            out["v_t'/(mu v_n)"] = along / (scene.friction * vn)
        out["rebound angle (deg)"] = math.degrees(math.atan2(along, -vn_after))
        out["spin after (rad/s)"] = float(t.w[-1, 0] @ np.cross(tangent, n0))
    out.update(audit(scene, t, c).summary())
    return out


# ---- the energy audit: kinetic energy lost against the work of each dissipative force ----

@dataclass
class Audit:
    e0: float                    # kinetic energy at the start (J)
    lost: float                  # kinetic energy lost by the end (J)
    normal_damping: float        # energy taken by the normal dashpot (J, >= 0)
    tangential: float            # energy taken by the tangential force (J)
    sliding_power_min: float     # the least dissipation rate at a sliding step (W; < 0: made energy)
    sliding_steps: int

    @property
    def residual(self) -> float:
        """Lost minus taken, relative to the initial energy."""
        return (self.lost - self.normal_damping - self.tangential) / self.e0

    def summary(self) -> dict[str, float]:
        return {"energy lost / E0": self.lost / self.e0, "normal damping / E0": self.normal_damping / self.e0,
                "tangential work / E0": self.tangential / self.e0, "audit residual / E0": self.residual,
                "min sliding dissipation / E0 per s": self.sliding_power_min / self.e0}


def kinetic_energy(scene: TwoBodyScene, t: Trace) -> np.ndarray:
    m = np.array([s.mass for s in scene.spheres])
    inertia = np.array([s.inertia for s in scene.spheres])
    return 0.5 * (np.einsum("k,fkc,fkc->f", m, t.v, t.v) + np.einsum("k,fkc,fkc->f", inertia, t.w, t.w))


def audit(scene: TwoBodyScene, t: Trace, c: Contact | None = None) -> Audit:
    """Each dissipation integrated on its own over the trace (trapezoid rule). The normal
    dashpot's rate is (Fn - kn d^3/2) d' (Fn's part beyond the Hertz spring, memo eq. 9; the
    spring is conservative); the tangential force's is minus its power on both bodies,
    translation and rotation (the Mindlin spring k_t ~ d^1/2 stores no potential, so only
    after separation does the sum close). The dissipation of a sliding step (step_dissipation)
    must not be negative."""
    c = c or contact_of(scene, t)
    kn = 4.0 / 3.0 * math.sqrt(scene.reff) * scene.eeff           # memo eq. 14
    rel_v = t.v[:, 0] - (t.v[:, 1] if len(scene.spheres) == 2 else 0.0)
    rate = np.einsum("ij,ij->i", rel_v, c.n)                      # overlap rate d'
    inside = c.overlap > 0.0
    elastic = np.where(inside, kn * np.clip(c.overlap, 0.0, None) ** 1.5, 0.0)
    damping_rate = (c.fn - elastic) * rate
    power = np.einsum("fkc,fkc->f", t.f, t.v) + np.einsum("fkc,fkc->f", t.tq, t.w)   # all contact forces
    tangential_rate = -(power + c.fn * rate)                       # minus (total - normal) power
    ke = kinetic_energy(scene, t)
    dissipated, sliding = step_dissipation(scene, t, c, tangential_rate)
    return Audit(float(ke[0]), float(ke[0] - ke[-1]), float(np.trapezoid(damping_rate, dx=t.dt)),
                 float(np.trapezoid(tangential_rate, dx=t.dt)),
                 float(dissipated[sliding].min() / t.dt) if sliding.any() else math.nan, int(sliding.sum()))


def step_dissipation(scene: TwoBodyScene, t: Trace, c: Contact, tangential_rate: np.ndarray):
    """Per step: the energy the tangential force took from the bodies less what its spring
    stored, |F_s|^2 / (2 k_t d^1/2) with F_s = F_t + gamma_t d^1/4 v_t (memo eqs. 12, 14, 16),
    both ends at the step's final stiffness (the change of stiffness at a fixed displacement
    is no dissipation); and which steps end sliding (|F_t| at mu Fn)."""
    d = np.clip(c.overlap, 0.0, None)
    kt = 8.0 * math.sqrt(scene.reff) * scene.geff
    gt = scene.damping_alpha * math.sqrt(scene.meff * kt)
    vc = np.array([scene.contact_velocity(x, v, w, n) for x, v, w, n in zip(t.x, t.v, t.w, c.n)])
    vt = vc - np.einsum("ij,ij->i", vc, c.n)[:, None] * c.n
    ks = kt * np.sqrt(d)
    spring = np.linalg.norm(c.ft + (gt * d**0.25)[:, None] * vt, axis=1)
    both = (d[1:] > 0.0) & (d[:-1] > 0.0)
    k0, k1 = np.where(both, ks[:-1], 1.0), np.where(both, ks[1:], 1.0)
    stored = np.where(both, 0.5 * spring[1:] ** 2 / k1 - 0.5 * spring[:-1] ** 2 * k1 / k0**2, 0.0)
    taken = 0.5 * (tangential_rate[1:] + tangential_rate[:-1]) * t.dt
    ft = np.linalg.norm(c.ft[1:], axis=1)
    sliding = both & (ft > 0.0) & (ft >= (1.0 - 1e-9) * scene.friction * np.abs(c.fn[1:]))
    return taken - stored, sliding


# ---- the table: one row per observable, one column per engine ----

def compare(scene: TwoBodyScene, workdir: Path, names: list[str] | None = None) -> dict[str, dict[str, float]]:
    """Observables per engine, and the engines' wall times ('wall time (s)')."""
    out = {}
    for name in names or engines():
        t = run(scene, name, workdir)
        out[name] = {**observables(scene, t), "wall time (s)": t.wall_s}
        write_history(scene, t, Path(workdir) / f"{name}-forces.csv")
    return out


def table(scene: TwoBodyScene, results: dict[str, dict[str, float]]) -> str:
    names = list(results)
    keys = list(dict.fromkeys(k for r in results.values() for k in r))
    head = (f"{scene.name}: dt {scene.dt:.4g} s, {scene.steps} steps, Hertz contact time {scene.contact_time:.4g} s\n"
            + f"{'observable':36s}" + "".join(f"{n:>18s}" for n in names))
    rows = [f"{k:36s}" + "".join(f"{results[n].get(k, math.nan):18.7g}" for n in names) for k in keys]
    return "\n".join([head] + rows)


def write_history(scene: TwoBodyScene, t: Trace, path: Path) -> None:
    """The contact's force history: time, overlap, normal force, tangential force (N)."""
    c = contact_of(scene, t)
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time_s", "overlap_m", "normal_force_n", "tangential_force_n"])
        for k in range(len(c.overlap)):
            w.writerow([k * t.dt, repr(float(c.overlap[k])), repr(float(c.fn[k])),
                        repr(float(np.linalg.norm(c.ft[k])))])


def write_results(results: dict[str, dict[str, float]], path: Path) -> None:
    """The table as CSV: one row per observable, one column per engine."""
    names = list(results)
    keys = list(dict.fromkeys(k for r in results.values() for k in r))
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["observable", *names])
        for k in keys:
            w.writerow([k, *(repr(results[n].get(k, math.nan)) for n in names)])


# ---- the audit's scenes: oblique impacts across the stick-slip transition ----

STEEL = dict(density_kg_m3=7850.0, youngs_modulus_pa=208e9, poisson_ratio=0.3)
GRANITE = dict(density_kg_m3=2650.0, youngs_modulus_pa=29e9, poisson_ratio=0.15)     # report Table 2
RUBBER = dict(density_kg_m3=1100.0, youngs_modulus_pa=1e7, poisson_ratio=0.45)
MATERIALS = {"steel": STEEL, "granite": GRANITE, "rubber": RUBBER}


def oblique(name: str, material: str, radius: float, speed: float, psi: float, friction: float,
            alpha: float, other: str, other_radius: float | None = None, spin: float = 0.0) -> TwoBodyScene:
    """Sphere 1 of ``material`` onto a wall of ``other`` (other_radius None) or onto a resting
    sphere of ``other``: normal approach ``speed``, tangential psi mu v_n at the contact point,
    spin about the axis that adds to it."""
    gap = 1e-3 * radius
    vt = psi * friction * speed
    if other_radius is None:
        s1 = SceneSphere(radius, position_m=(0.0, 0.0, radius + gap), velocity_m_s=(vt, 0.0, -speed),
                         spin_rad_s=(0.0, spin, 0.0), **MATERIALS[material])
        wall = MATERIALS[other]
        return TwoBodyScene(name, (s1,), SceneWall(wall["youngs_modulus_pa"], wall["poisson_ratio"]),
                            friction=friction, damping_alpha=alpha)
    s1 = SceneSphere(radius, position_m=(0.0, 0.0, 0.0), velocity_m_s=(speed, vt, 0.0),
                     spin_rad_s=(0.0, 0.0, spin), **MATERIALS[material])
    s2 = SceneSphere(other_radius, position_m=(radius + other_radius + gap, 0.0, 0.0), **MATERIALS[other])
    return TwoBodyScene(name, (s1, s2), friction=friction, damping_alpha=alpha)


def audit_scenes() -> list[TwoBodyScene]:
    """Ten oblique scenes: steel, granite and rubber (E from 1e7 to 2e11 Pa), radii 1e-5 to
    0.1 m, sphere-wall and unequal spheres, psi = v_t / (mu v_n) from 1 to 6, elastic and damped."""
    return [oblique("steel 10 um on steel, psi 2", "steel", 1e-5, 5.0, 2.0, 0.3, 0.0, "steel"),
            oblique("steel 10 um onto steel 20 um, psi 4", "steel", 1e-5, 5.0, 4.0, 0.3, 0.0, "steel", 2e-5),
            oblique("granite 5 mm on steel, psi 1", "granite", 5e-3, 1.0, 1.0, 0.3, 0.07, "steel"),
            oblique("granite 5 mm onto granite 11 mm, psi 3", "granite", 5e-3, 1.0, 3.0, 0.4, 0.07, "granite", 0.011),
            oblique("granite 0.1 m on steel, psi 3.5", "granite", 0.1, 0.5, 3.5, 0.3, 0.07, "steel"),
            oblique("granite 3.5 mm onto granite 0.1 m, psi 5", "granite", 3.5e-3, 1.0, 5.0, 0.4, 0.07, "granite", 0.1),
            oblique("rubber 10 mm on steel, psi 2", "rubber", 0.01, 0.5, 2.0, 0.5, 0.0, "steel"),
            oblique("rubber 10 mm onto rubber 30 mm, psi 4", "rubber", 0.01, 0.5, 4.0, 0.5, 0.07, "rubber", 0.03),
            oblique("steel 1 mm onto granite 5 mm, psi 3", "steel", 1e-3, 2.0, 3.0, 0.3, 0.0, "granite", 5e-3),
            oblique("rubber 50 mm on granite, psi 6, spinning", "rubber", 0.05, 0.3, 6.0, 0.5, 0.07, "granite",
                    spin=-20.0)]
