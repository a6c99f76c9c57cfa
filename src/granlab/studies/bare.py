"""Bare LAMMPS on a stage's particles (pair granular or the stage's moist pair style, fixed walls,
gravity, nothing else): the baseline of every speed figure (granlab bench, the benchmarks)."""

from __future__ import annotations

from granlab.chain.model import Scene
from granlab.engines import lammps
from granlab.engines.decks import BED_SPLIT, COLUMN_SPLIT, preamble


def bare_deck(scene: Scene, read: str, steps: int, after: str = "", extra: str = "",
              plugin: str | None = None, settled: bool = False) -> str:
    """Bare LAMMPS on the stage's particles: pair granular (a moist scene: its own pair style,
    granlab/hill of the plugin at ``plugin``), fixed walls, gravity, nothing else (``extra``:
    commands before the run, e.g. a body of the plugin; ``after``: commands once the run is over).
    ``settled``: the bed cut along its height at equal particle counts (rebalanced at the run's
    setup, if the counts differ by 5 %), the experiment of benchmarks/rank_speedup.py --split bed;
    otherwise the stages' x-y split."""
    c = scene.common
    split = "fix rebalance all balance 0 1.05 shift z 20 1.01\n" if settled else ""
    return preamble(plugin, BED_SPLIT if settled else COLUMN_SPLIT) + f"""{read}
{split}timestep {c['dt']!r}
neighbor {c['skin']!r} {c['neighbor_style']}
comm_modify mode {c['comm_mode']}
neigh_modify delay 0 every 1 check yes
pair_style {c['pair_style'] if scene.moisture else 'granular'}
pair_coeff * * {c['pair_args'] if scene.moisture else scene.granular_args()}
fix container all wall/gran granular {c['wall_args']} zcylinder {c['container_radius']!r}
fix base all wall/gran granular {c['wall_args']} zplane 0.0 NULL
fix integrate all nve/sphere
fix gravity all gravity {c['gravity']!r} vector 0 0 -1
{extra}
thermo {steps}
run {steps}
{after}
print "{lammps.DONE_MARKER}"
"""
