"""Forces of pair granlab/hill from two builds of granlab's plugin on the same bed: how far a
change of rounding in the contact law moves them.

Reads a stage's final restart (as benchmarks/hill_speed.py does), runs the same steps with this
checkout's plugin and with --baseline-plugin (an earlier build's granlab.so), dry or with a
moisture form, and prints, after the set-up and after each of --steps steps, the largest
difference of any particle's force and torque relative to the largest force and torque of the
bed, and the median per-particle relative difference.

    python benchmarks/hill_forces.py --restart runs/paper/lwd-compact/final.restart \
        --baseline-plugin OLD/granlab.so [--steps 10] [--moisture suction]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

import hill_speed
from granlab.engines import formats
from granlab.config.chain import load_config
from granlab.chain.model import Scene

MOISTURE = {"dry": {"contact": {"pair_style": "hill"}}, "suction": {"moisture": {"model": "hybrid", "tau_kpa": 250.0}}}


def forces(scene: Scene, bed: Path, plugin: Path | None, steps: int, workdir: Path) -> list[np.ndarray]:
    """Rows id fx fy fz tqx tqy tqz after the set-up and after each step, sorted by id."""
    deck = hill_speed.deck(scene, bed, 0, plugin).split("compute contacts")[0]
    dump = "write_dump all custom {} id fx fy fz tqx tqy tqz modify sort id format float %.17g\n"
    deck += "run 0\n" + dump.format("f0.dump")
    for k in range(1, steps + 1):
        deck += "run 1 pre no post no\n" + dump.format(f"f{k}.dump")
    hill_speed.bare_lammps(workdir, deck)
    return [formats.last_frame(workdir / f"f{k}.dump").rows for k in range(steps + 1)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--restart", type=Path, default=Path("runs/paper/lwd-compact/final.restart"))
    ap.add_argument("--baseline-plugin", type=Path, required=True, metavar="SO")
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--moisture", choices=sorted(MOISTURE), default="dry")
    ap.add_argument("--preset", default="paper")
    a = ap.parse_args()
    base, _ = load_config("lwd", a.preset)
    scene = hill_speed.variant_scene(base, "lwd", MOISTURE[a.moisture], None, walls=False)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        bed = hill_speed.typed_bed(a.restart.resolve(), base.mixture.radii_m, root)
        runs = []
        for name, plugin in (("this", None), ("baseline", a.baseline_plugin.resolve())):
            (root / name).mkdir()
            runs.append(forces(scene, bed, plugin, a.steps, root / name))
    print(f"{a.moisture}: {len(runs[0][0])} particles; difference this build - baseline")
    for k, (new, old) in enumerate(zip(*runs)):
        for what, cols in (("force", slice(1, 4)), ("torque", slice(4, 7))):
            d = np.linalg.norm(new[:, cols] - old[:, cols], axis=1)
            mag = np.linalg.norm(old[:, cols], axis=1)
            moved = mag > 0.0
            print(f"step {k:3d} {what:6s}: max |diff| / max |value| {d.max() / mag.max():.3e}, "
                  f"median per particle {np.median(d[moved] / mag[moved]) if moved.any() else 0.0:.3e}")


if __name__ == "__main__":
    main()
