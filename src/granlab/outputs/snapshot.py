"""A picture of a stage's bed: the cut through the cylinder's axis (the plane y = 0),
each particle it crosses drawn as its cross-section, coloured by its vertical displacement over
the stage. Drawn without a display (matplotlib's Agg backend)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from granlab.engines import formats
from granlab.figures import pyplot, save_png


def read_dump(path: Path) -> dict[int, tuple[float, float, float, float]]:
    """id -> (radius, x, y, z) of a granlab bed.dump."""
    bed = formats.last_frame(path)
    return {int(i): tuple(row) for i, row in zip(bed.column("id"), bed.columns_of("radius", "x", "y", "z"))}


def read_data_positions(path: Path) -> dict[int, float]:
    """id -> z of the drop's suspended packing (its LAMMPS data file)."""
    data = formats.read_sphere_data(path.read_text())
    return dict(zip(data.ids.tolist(), data.position[:, 2].tolist()))


def start_heights(stage_dir: Path, parent_dir: Path | None) -> dict[int, float]:
    if parent_dir is not None and (parent_dir / "bed.dump").exists():
        return {i: v[3] for i, v in read_dump(parent_dir / "bed.dump").items()}
    if (stage_dir / "particles.data").exists():
        return read_data_positions(stage_dir / "particles.data")
    return {}


def draw(stage_dir: Path, parent_dir: Path | None, container_radius_m: float, title: str,
         out: Path | None = None) -> Path:
    """Write STAGE/snapshot.png (atomically) and return its path."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Circle

    plt = pyplot()
    bed = read_dump(stage_dir / "bed.dump")
    z0 = start_heights(stage_dir, parent_dir)
    circles, colour = [], []
    for i, (r, x, y, z) in bed.items():
        if abs(y) < r:    # the plane y = 0 cuts this particle
            circles.append(Circle((x * 1e3, z * 1e3), np.sqrt(r * r - y * y) * 1e3))
            colour.append((z - z0.get(i, z)) * 1e3)
    rc = container_radius_m * 1e3
    top = max([c.center[1] + c.radius for c in circles], default=rc)
    fig, ax = plt.subplots(figsize=(6.0, 1.5 + 4.0 * min(2.0, 1.12 * top / (2.1 * rc))))
    coll = PatchCollection(circles, cmap="viridis", edgecolor="none")
    coll.set_array(np.array(colour) if colour else np.zeros(0))
    ax.add_collection(coll)
    ax.plot([-rc, -rc, rc, rc], [1.1 * top, 0, 0, 1.1 * top], color="k", lw=1)
    ax.set_xlim(-1.05 * rc, 1.05 * rc)
    ax.set_ylim(-0.02 * top, 1.12 * top)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm), cut at y = 0")
    ax.set_ylabel("z (mm)")
    ax.set_title(title, fontsize=9)
    fig.colorbar(coll, ax=ax, label="vertical displacement\nover the stage (mm)", shrink=0.8)
    fig.tight_layout()
    return save_png(fig, out or stage_dir / "snapshot.png")
