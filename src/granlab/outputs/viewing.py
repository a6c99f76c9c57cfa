"""Output for viewers (OVITO, ParaView): the particles are the deck's LAMMPS dump
(particles.dump, with the time of each frame); the bodies (container, lid / plate / surcharge
disc, cone-rod with its tip sphere, report 4.2-4.3) are written beside it as legacy VTK triangle
meshes, one file per dump frame (bodies/bodies.STEP.vtk), each body at its height of that
moment. Both viewers load the numbered series as one animation."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from granlab.engines import bodies, formats
from granlab.rundir import atomic_write_text

SEGMENTS = 48           # facets around the axis
ROD_DRAWN_M = 0.5       # length of the cone-rod's rod drawn above the cone


def revolve(profile: list[tuple[float, float]], axis=(0.0, 0.0), segments: int = SEGMENTS):
    """Triangles of the surface swept by a (rho, z) profile around a vertical axis."""
    phi = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    rho, z = np.array(profile).T
    pts = np.stack([axis[0] + np.outer(rho, np.cos(phi)), axis[1] + np.outer(rho, np.sin(phi)),
                    np.repeat(z[:, None], segments, axis=1)], axis=-1).reshape(-1, 3)
    tris = []
    for i in range(len(profile) - 1):
        for j in range(segments):
            a, b = i * segments + j, i * segments + (j + 1) % segments
            tris += [(a, b, b + segments), (a, b + segments, a + segments)]
    return pts, np.array(tris)


def disc_profile(radius: float, thickness: float, z: float) -> list[tuple[float, float]]:
    """A solid disc, bottom face at z."""
    return [(0.0, z), (radius, z), (radius, z + thickness), (0.0, z + thickness)]


def cone_profile(rod_radius: float, apex_deg: float, tip_radius: float, z: float, arc: int = 8):
    """The cone-rod (report 4.3.3): tip sphere (lowest point z) tangent to a cone of the given apex
    angle, which widens to the rod; the rod drawn ROD_DRAWN_M long."""
    half = math.radians(apex_deg) / 2.0
    centre = z + tip_radius
    # the tip sphere from its lowest point to the tangent point (polar angle up to 90 deg - half)
    pts = [(tip_radius * math.sin(a), centre - tip_radius * math.cos(a))
           for a in np.linspace(0.0, math.pi / 2.0 - half, arc)]
    rho_t, z_t = pts[-1]
    z_base = z_t + (rod_radius - rho_t) / math.tan(half)
    return pts + [(rod_radius, z_base), (rod_radius, z_base + ROD_DRAWN_M), (0.0, z_base + ROD_DRAWN_M)]


def container_profile(radius: float, height: float) -> list[tuple[float, float]]:
    return [(0.0, 0.0), (radius, 0.0), (radius, height)]


def body_mesh(args: str, z: float):
    """Mesh of a body from its fix granlab/body shape arguments (plan.json: 'disc R H' or
    'cone Rrod apex Rtip axis x y')."""
    shape = bodies.shape_from_args(args)
    profile = disc_profile if shape.kind == "disc" else cone_profile
    return revolve(profile(*shape.dims, z), shape.axis)


def vtk_text(meshes: list[tuple[str, np.ndarray, np.ndarray]]) -> str:
    """Legacy VTK unstructured grid of triangles (ParaView, OVITO, meshio read it); cell data
    'body' numbers the meshes (their names are in the header line)."""
    points, tris, ids, offset = [], [], [], 0
    for k, (_, p, t) in enumerate(meshes):
        points.append(p)
        tris.append(t + offset)
        ids += [k] * len(t)
        offset += len(p)
    p, t = np.vstack(points), np.vstack(tris)
    lines = ["# vtk DataFile Version 3.0", "granlab bodies: " + ", ".join(f"{k}={n}" for k, (n, _, _) in enumerate(meshes)),
             "ASCII", "DATASET UNSTRUCTURED_GRID", f"POINTS {len(p)} double"]
    lines += [f"{x:.9g} {y:.9g} {z:.9g}" for x, y, z in p]
    lines += [f"CELLS {len(t)} {4 * len(t)}"] + [f"3 {a} {b} {c}" for a, b, c in t]
    lines += [f"CELL_TYPES {len(t)}"] + ["5"] * len(t)     # 5 = VTK_TRIANGLE
    lines += [f"CELL_DATA {len(t)}", "SCALARS body int 1", "LOOKUP_TABLE default"] + [str(i) for i in ids]
    return "\n".join(lines) + "\n"


def dump_frames(path: Path) -> list[tuple[int, float, float]]:
    """(step, time, box top) of each frame of a LAMMPS dump (written with dump_modify time yes)."""
    return [(f.timestep, f.time, f.box[2][1]) for f in formats.frames(path)]


def history_column(test: str, body_id: str) -> str:
    if test == "lwd":
        return "body_z_m"          # one body at a time: the lid, then the plate
    return "cone_tip_z_m" if body_id == "cone" else "surcharge_z_m"


def write_body_meshes(stage_dir: Path, test: str, container_radius_m: float, history: pd.DataFrame) -> list[Path]:
    """bodies/bodies.STEP.vtk for every frame of the stage's particles.dump."""
    plan = json.loads((stage_dir / "plan.json").read_text())
    shapes = plan.get("shapes", {})
    phases = {p["index"]: p.get("bodies", []) for p in plan["phases"]}
    t = history["time_s"].to_numpy()
    out = []
    for step, time_s, top in dump_frames(stage_dir / "particles.dump"):
        row = history.iloc[int(np.clip(np.searchsorted(t, time_s), 0, len(t) - 1))]
        meshes = [("container", *revolve(container_profile(container_radius_m, top)))]
        for body_id in phases.get(int(row["phase"]), []):
            z = float(np.interp(time_s, t, history[history_column(test, body_id)].to_numpy()))
            meshes.append((body_id, *body_mesh(shapes[body_id], z)))
        path = stage_dir / "bodies" / f"bodies.{step}.vtk"
        atomic_write_text(path, vtk_text(meshes))
        out.append(path)
    return out
