"""The LIGGGHTS engine boundary (Debian's LIGGGHTS-PUBLIC 3.8.0, /usr/bin/liggghts): find the
binary, run a deck in a directory, fail with LIGGGHTS's error line; and the mapping of granlab's
contact law onto LIGGGHTS's `pair gran model hertz tangential history`.

Contact law in LIGGGHTS-PUBLIC 3.8 (normal_model_hertz.h): Fn = 4/3 Y* sqrt(R* d) d -
gamma_n vn, gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), S_n = 2 Y* sqrt(R* d), beta =
ln e / sqrt(ln^2 e + pi^2); tangential spring k_t = 8 G* sqrt(R* d), damping gamma_t = -2
sqrt(5/6) beta sqrt(S_t m*), S_t = k_t. The report's law (DESIGN 2, Appendix A) has g_n =
alpha sqrt(m* k_n) d^(1/4), k_n = 4/3 Y* sqrt(R*): the two normal laws are the same when
alpha = sqrt(5) |beta| (restitution_for_alpha); the tangential damping is then sqrt(2/3) of the
report's (tangential_damping_ratio). Y*, G*, R*, m* as DESIGN 2.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import dataclasses
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from granlab.engines import formats
from granlab.engines.process import run_group
from granlab.errors import EngineMissing, LammpsRunError

BINARY_ENV = "GRANLAB_LIGGGHTS"
DONE = "granlab: scene complete"
# its screen output goes to a file: with -screen none, LIGGGHTS 3.8 crashes reading a mesh (it
# writes to the missing screen)
SCREEN = "screen.liggghts"


def binary() -> Path:
    """The liggghts executable: $GRANLAB_LIGGGHTS, else 'liggghts' on the PATH."""
    found = os.environ.get(BINARY_ENV) or shutil.which("liggghts")
    if not found or not Path(found).exists():
        raise EngineMissing("LIGGGHTS is not installed: install Debian's package (apt-get install liggghts) "
                            f"or set {BINARY_ENV} to the liggghts executable")
    return Path(found)


def available() -> bool:
    try:
        binary()
    except EngineMissing:
        return False
    return True


@cache
def version() -> str:
    out = subprocess.run([str(binary()), "-h"], capture_output=True, text=True, check=False).stdout
    m = re.search(r"LIGGGHTS \(Version ([^,)]+)", out)
    return m.group(1).strip() if m else "unknown"


def error_line(text: str) -> str:
    for line in text.splitlines():
        if line.startswith("ERROR"):
            return line.strip()
    return ""


def run_deck(name: str, workdir: Path, deck: str, done: str = DONE, log_name: str = "log.liggghts") -> None:
    """Run workdir/deck with workdir as the current directory (argument list, no shell)."""
    log = workdir / log_name
    proc = run_group([str(binary()), "-in", deck, "-log", log.name, "-echo", "none", "-screen", SCREEN],
                            cwd=workdir)
    text = log.read_text(errors="replace") if log.exists() else ""
    if proc.returncode != 0 or done not in text:
        msg = error_line(text) or error_line(proc.stdout) or (proc.stderr.strip().splitlines() or ["no output"])[-1]
        raise LammpsRunError(name, f"{msg} (exit code {proc.returncode})", str(log), engine="LIGGGHTS")


def material_tables(cfg, classes: int, alpha: float) -> dict[str, list[float]]:
    """property/global values for `classes` granite atom types and one steel type after them
    (the walls' material): per type E and nu, per pair of types e (from alpha) and friction."""
    p, w = cfg.particle.material(), cfg.wall.material()
    e = restitution_for_alpha(alpha)
    mu_pp, mu_pw = cfg.contact.friction_particle, cfg.contact.friction_wall
    n = classes + 1
    return {"youngs": [p.youngs_modulus_pa] * classes + [w.youngs_modulus_pa],
            "poisson": [p.poisson_ratio] * classes + [w.poisson_ratio],
            "restitution": [e] * n * n,
            "friction": [mu_pw if classes in (i, j) else mu_pp for i in range(n) for j in range(n)]}


def restitution_for_alpha(alpha: float) -> float:
    """The coefficientRestitution that gives LIGGGHTS's Hertz damping the report's alpha (module
    docstring: alpha = sqrt(5) |beta|, beta = ln e / sqrt(ln^2 e + pi^2))."""
    if alpha <= 0.0:
        return 1.0
    beta = alpha / math.sqrt(5.0)
    if beta >= 1.0:
        raise ValueError(f"damping alpha {alpha} is beyond LIGGGHTS's range (alpha < sqrt(5))")
    return math.exp(-math.pi * beta / math.sqrt(1.0 - beta * beta))


def alpha_for_restitution(e: float) -> float:
    ln_e = math.log(e)
    return math.sqrt(5.0) * abs(ln_e) / math.sqrt(ln_e * ln_e + math.pi * math.pi)


def tangential_damping_ratio() -> float:
    """LIGGGHTS's tangential damping over the report's g_t = alpha sqrt(m* k_t), at matched normal
    damping: 2 sqrt(5/6) / sqrt(5) = sqrt(2/3)."""
    return 2.0 * math.sqrt(5.0 / 6.0) / math.sqrt(5.0)


TRACKER_DIAMETER_M = 1e-3    # the bodies' tracker atom (macros.lig.j2): touches nothing
TRACKER_DENSITY = 1000.0
DISC_SEGMENTS = 96
CONE_SEGMENTS, TIP_RINGS = 48, 4


def stl(name: str, tris: list) -> str:
    """Triangles as an ASCII STL solid."""
    facets = ["  facet normal 0 0 0\n    outer loop\n" + "".join(f"      vertex {x!r} {y!r} {z!r}\n" for x, y, z in t)
              + "    endloop\n  endfacet\n" for t in tris]
    return f"solid {name}\n" + "".join(facets) + f"endsolid {name}\n"


def equal_area_ring(radius: float, z: float, segments: int) -> list[tuple[float, float, float]]:
    """A regular polygon at height z whose area is the circle's (vertex radius
    R sqrt(2 pi / (n sin(2 pi / n))))."""
    rv = radius * math.sqrt(2.0 * math.pi / (segments * math.sin(2.0 * math.pi / segments)))
    return [(rv * math.cos(2.0 * math.pi * k / segments), rv * math.sin(2.0 * math.pi * k / segments), z)
            for k in range(segments)]


def band(lower: list, upper: list) -> list:
    """The side triangles between two rings of as many points, facing out."""
    n = len(lower)
    return [t for k in range(n) for t in ((lower[k], lower[(k + 1) % n], upper[(k + 1) % n]),
                                          (lower[k], upper[(k + 1) % n], upper[k]))]


def cap(ring: list, centre: tuple, down: bool) -> list:
    n = len(ring)
    return [(centre, ring[(k + 1) % n], ring[k]) if down else (centre, ring[k], ring[(k + 1) % n]) for k in range(n)]


def disc_stl(radius: float, thickness: float, segments: int = DISC_SEGMENTS) -> str:
    """A closed disc (bottom face at z = 0, top at thickness), its faces of the disc's area."""
    low, high = equal_area_ring(radius, 0.0, segments), equal_area_ring(radius, thickness, segments)
    return stl("disc", cap(low, (0.0, 0.0, 0.0), True) + cap(high, (0.0, 0.0, thickness), False) + band(low, high))


def cone_rod_stl(rod_radius: float, apex_deg: float, tip_radius: float, length: float,
                 segments: int = CONE_SEGMENTS, rings: int = TIP_RINGS) -> str:
    """The DCP cone-rod (report 4.3.3, fix granlab/body's profile) closed, the tip's lowest point
    at z = 0: the tip sphere up to where the cone touches it, the cone to the rod's radius, the
    rod up to `length` above the tip, a flat top."""
    th = math.radians(0.5 * apex_deg)
    zc = tip_radius                                       # the tip sphere's centre
    za = zc - tip_radius / math.sin(th)                   # the cone's apex
    zb = za + rod_radius / math.tan(th)                   # where the cone meets the rod
    # tip sphere rings from the pole to the tangent circle (polar angle 90 deg - theta)
    polar = [(0.5 * math.pi - th) * (k + 1) / rings for k in range(rings)]
    tip = [equal_area_ring(tip_radius * math.sin(a), zc - tip_radius * math.cos(a), segments) for a in polar]
    rod_low, rod_top = equal_area_ring(rod_radius, zb, segments), equal_area_ring(rod_radius, length, segments)
    tris = cap(tip[0], (0.0, 0.0, 0.0), True)
    for lower, upper in zip(tip, tip[1:] + [rod_low, rod_top]):
        tris += band(lower, upper)
    return stl("cone_rod", tris + cap(rod_top, (0.0, 0.0, length), False))


@dataclass(frozen=True)
class MeshBody:
    """A granlab body on LIGGGHTS (the body macro of macros.lig.j2): a disc (dims radius,
    thickness) or the cone-rod (rod radius, apex angle in degrees, tip radius, rod length) of
    this mass with its axis at `axis`, its mesh in the file stl under the fix ID fix, moved by
    the tracker atom tracker_id; loaded: the load v_load pushes it down; replaces: the fix ID
    of the same body's previous placement, removed first."""

    ident: str
    kind: str
    dims: tuple[float, ...]
    mass_kg: float
    tracker_id: int
    material_type: int           # the atom type whose material it has (steel, or the particles')
    gravity: float
    fix: str
    loaded: bool = False
    replaces: str | None = None
    axis: tuple[float, float] = (0.0, 0.0)
    # LIGGGHTS takes one wall/gran fix for all meshes (BODIES_WALL): the bodies it holds once this
    # one is placed (empty: another body's macro defines it), whether it exists before (removed
    # first), and the bodies whose drive is new there (the others' drives are set again after it)
    walls: tuple["MeshBody", ...] = ()
    unwall: bool = False
    fresh: tuple[str, ...] = ()

    @property
    def stl(self) -> str:
        return f"{self.ident}.stl"

    def stl_text(self) -> str:
        return disc_stl(*self.dims) if self.kind == "disc" else cone_rod_stl(*self.dims)

    def write_stl(self, workdir: Path) -> None:
        (workdir / self.stl).write_text(self.stl_text())

    # the numbers the macro writes, computed here (templates free of logic)
    @property
    def tracker_above_base(self) -> float:
        """Where the tracker sits above the body's z (inside it: mid-thickness, mid-rod)."""
        return 0.5 * (self.dims[1] if self.kind == "disc" else self.dims[3])

    @property
    def weight_n(self) -> float:
        return self.mass_kg * self.gravity

    @property
    def tracker_to_body(self) -> float:
        """The tracker's mass over the body's: its force is the body's, scaled by it."""
        return tracker_mass() / self.mass_kg


def tracker_mass() -> float:
    return TRACKER_DENSITY * math.pi / 6.0 * TRACKER_DIAMETER_M**3


def tracker_id(cfg) -> int:
    """The bodies' tracker atom, after the particles' IDs (the LWD chain has one body at a time)."""
    return cfg.mixture.count + 1


IMMEDIATE_FORMAT = re.compile(r"\$\(([^()]*(?:\([^()]*\)[^()]*)*):%[-+ #0-9.]*[a-zA-Z]\)")
TRIPLE_QUOTED = re.compile(r'"""(.*?)"""', re.S)


def dialect(deck: str) -> str:
    """A LAMMPS 2025 deck in LIGGGHTS 3.8's input language (a 2013 LAMMPS parser): immediate
    variables without their format suffix ($(x:%.9g) -> $(x), printed to 20 digits) and no
    triple quotes (the events' JSON goes in single quotes); computes current between runs."""
    deck = IMMEDIATE_FORMAT.sub(lambda m: f"$({m.group(1)})", deck)
    deck = TRIPLE_QUOTED.sub(lambda m: f"'{m.group(1)}'", deck)
    return COMPUTE.sub(r"\1 update_on_run_end yes", deck)


# every compute is brought up to date at the end of each run (its general keyword after the
# style): LIGGGHTS refuses a variable that uses a compute between runs otherwise
COMPUTE = re.compile(r"^(compute\s+\S+\s+\S+\s+\S+)", re.M)


def stage_data(data: str, classes: int) -> str:
    """A LAMMPS data file of spheres for LIGGGHTS: one more atom type, the steel of the walls
    and bodies (its material)."""
    return formats.with_atom_types(data, classes + 1)


def stage_context(cfg, types: int, create_tracker: bool, park_z: float) -> dict:
    """The LIGGGHTS side of a stage deck (base.lig.j2, macros.lig.j2): atom types 1..types are
    the particles, types + 1 the steel of walls and bodies; the bodies' tracker atom follows the
    particles' IDs, created by the drop stage and parked at park_z outside the cylinder."""
    return {"base_template": "base.lig.j2", "body_macros": "macros.lig.j2", "particles": "particles",
            "contacts": "c_contacts", "radius": "c_radius", "dump_time": "", "restart_keeps_store_state": False,
            # the bed's monitors as atom-style variables (no plugin): the surface search's passes
            "zref_default": "c_surface_rest", "volflying": "c_volflying",
            # a full setup before each settling check: after a body's mesh is placed again, LIGGGHTS
            # 3.8 loses the new mesh's elements in a 'run pre no' (measured on the demo lid)
            "check_pre": "",
            # one rank: one bin size, the ghosts of its 'communicate' line
            "neighbor_style": "bin", "comm_mode": None,
            "steel": types + 1,
            "particle_types": list(range(1, types + 1)), "tracker_id": tracker_id(cfg),
            "tracker_diameter": TRACKER_DIAMETER_M, "tracker_density": TRACKER_DENSITY,
            "create_tracker": create_tracker, "tracker_park_z": park_z, "bodies_wall": BODIES_WALL,
            "tracker_park_x": cfg.container.radius_m + cfg.mixture.max_radius_m,
            **material_tables(cfg, types, cfg.contact.damping_alpha)}


BODIES_WALL = "bodies_wall"


def place_meshes(phases: list, persistent: list) -> dict[str, str]:
    """Each placement of a body learns the mesh it replaces (the same body placed again: the
    lid's next impact) and the bodies the one wall fix holds after it; a phase that removes a
    body learns those left (walls_after_off). Returns the meshes' STL files by name."""
    current: dict[str, MeshBody] = {b.id: b.mesh for b in persistent}
    if persistent:
        last = persistent[-1]
        last.mesh = dataclasses.replace(last.mesh, walls=tuple(current.values()),
                                        fresh=tuple(m.fix for m in current.values()))
    files = {b.mesh.stl: b.mesh.stl_text() for b in persistent + [p.body_on for p in phases if p.body_on]}
    for p in phases:
        b = p.body_on
        if b:
            had, old = bool(current), current.get(b.id)
            current[b.id] = b.mesh
            b.mesh = dataclasses.replace(b.mesh, replaces=old.fix if old else None, unwall=had,
                                         walls=tuple(current.values()), fresh=(b.mesh.fix,))
            current[b.id] = b.mesh
        if p.body_off:
            current.pop(p.body_off.id, None)
            p.walls_after_off = tuple(current.values())
    return files


def surface_passes(n: int) -> list[tuple[int, str, str]]:
    """(pass, the surface it starts from, its compute) of the bed-surface search (base.lig.j2);
    the last is c_surface."""
    return [(k, "v_surface_rest" if k == 1 else f"v_surface{k - 1}", "surface" if k == n else f"surface{k}")
            for k in range(1, n + 1)]
