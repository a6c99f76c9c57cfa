"""Bare LAMMPS on a stage's particles (pair granular or the stage's moist pair style, fixed walls,
gravity, nothing else): the baseline of every speed figure (granlab bench, the benchmarks)."""

from __future__ import annotations

from granlab.chain.model import Scene
from granlab.engines.decks import BED_SPLIT, COLUMN_SPLIT, render


def bare_deck(scene: Scene, read: str, steps: int, after: str = "", extra: str = "",
              plugin: str | None = None, settled: bool = False) -> str:
    """Bare LAMMPS on the stage's particles: pair granular (a moist scene: its own pair style,
    granlab/hill of the plugin at ``plugin``), fixed walls, gravity, nothing else (``extra``:
    commands before the run, e.g. a body of the plugin; ``after``: commands once the run is over).
    ``settled``: the bed cut along its height at equal particle counts (rebalanced at the run's
    setup, if the counts differ by 5 %), the experiment of benchmarks/rank_speedup.py --split bed;
    otherwise the stages' x-y split."""
    c = scene.common     # dt, skin, neighbour and comm styles, walls, gravity, done marker: the stage's
    return render("bare.lmp.j2", dict(
        c.as_context(), plugin_path=plugin, processors=BED_SPLIT if settled else COLUMN_SPLIT, read=read,
        settled=settled, steps=steps, extra=extra, after=after,
        pair_style=c.pair_style if scene.moisture else "granular",
        pair_args=c.pair_args if scene.moisture else scene.granular_args()))
