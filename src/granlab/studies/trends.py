"""The report's Model III directions (report 7.2.2, Figs. 57 and 58) in a sweep's results: for
each scene of the sweep (the values it varies besides the two figures' keys and the seed) and
each value of the other figure's key, Delta at the end the report finds larger against the
other end, paired by seed (the members of one seed share their dry drop), and whether the
difference stands out of the seeds' scatter (studies/floor.paired).

    python benchmarks/trends.py runs/trend-lwd
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from granlab.rundir import read_json
from granlab.studies.floor import Sample, Verdict, paired

SEED = "numerics.seed"


@dataclass(frozen=True)
class Direction:
    """A figure's direction: the result larger at `larger` of `key` than at `smaller`."""

    figure: str
    key: str
    larger: float
    smaller: float


# report 7.2.2: "peak LWD deflection increases with decreasing equivalent model suction" (Fig. 57),
# "Deflection increases ... with decreasing friction coefficient" (Fig. 58)
FIG57 = Direction("Fig. 57", "moisture.tau_kpa", 27.5, 250.0)
FIG58 = Direction("Fig. 58", "moisture.friction_fines", 0.2, 0.4)
DIRECTIONS = (FIG57, FIG58)


@dataclass(frozen=True)
class Trend:
    """One direction on one scene at one value of the other keys: the result by seed at each end."""

    direction: Direction
    scene: tuple[tuple[str, object], ...]     # the sweep's other varied keys and their values
    at: tuple[tuple[str, object], ...]        # the other figure's key, held
    seeds: tuple[int, ...]
    larger: Sample                            # at direction.larger, one value per seed
    smaller: Sample

    @property
    def difference(self) -> float:
        """Mean over seeds of (result at `larger`) - (result at `smaller`): positive as the report."""
        return self.larger.mean - self.smaller.mean

    @property
    def verdict(self) -> Verdict:
        return paired(self.smaller, self.larger)

    @property
    def holds(self) -> bool:
        """The report's direction, beyond the seeds' scatter."""
        return self.difference > 0.0 and self.verdict.beyond

    def text(self) -> str:
        sign = "as the report" if self.difference > 0 else "against the report"
        v = self.verdict
        spread = (f"no spread: {v.why_not}" if v.p is None else
                  f"{'beyond' if v.beyond else 'within'} the seeds' scatter (p {v.p:.2g})")
        return f"{self.difference:+.1f} ({sign}; {spread})"


def blank(value) -> bool:
    """A key a member leaves at its default: NaN in results.csv (None once read here)."""
    return value is None or (isinstance(value, float) and math.isnan(value))


def varied_keys(sweep: Path) -> list[str]:
    """The keys a sweep varies (its grid's and its listed members'), from its sweep.json."""
    spec = read_json(sweep / "sweep.json")
    keys = list(spec["grid"])
    for member in spec["listed"]:
        keys += [k for k in member if k not in keys]
    return keys


def scene_keys(varied: list[str], directions: tuple[Direction, ...] = DIRECTIONS) -> list[str]:
    """The varied keys that make one scene of a sweep: all but the figures' keys and the seed."""
    return [k for k in varied if k != SEED and all(d.key != k for d in directions)]


def trends(table: pd.DataFrame, varied: list[str], result: str = "delta_um",
           directions: tuple[Direction, ...] = DIRECTIONS) -> list[Trend]:
    """Every direction the table's complete members can show, by scene and held value."""
    done = table[table["complete"].astype(bool)] if "complete" in table else table
    out = []
    for d in directions:
        if d.key not in varied or SEED not in varied:
            continue
        held = [k for k in varied if k != d.key and any(o.key == k for o in directions)]
        scene = scene_keys(varied, directions)
        for keys, group in done.groupby(scene + held, sort=False, dropna=False) if scene + held else [((), done)]:
            keys = keys if isinstance(keys, tuple) else (keys,)
            big = group[group[d.key] == d.larger].set_index(SEED)[result]
            small = group[group[d.key] == d.smaller].set_index(SEED)[result]
            seeds = tuple(s for s in big.index if s in small.index)
            if not seeds:
                continue
            named = tuple((k, None if blank(v) else v) for k, v in zip(scene + held, keys))
            out.append(Trend(d, named[:len(scene)], named[len(scene):], seeds,
                             Sample(tuple(float(big[s]) for s in seeds)),
                             Sample(tuple(float(small[s]) for s in seeds))))
    return out


def sweep_trends(sweep: Path, result: str = "delta_um") -> list[Trend]:
    """The trends of a sweep directory's results.csv."""
    return trends(pd.read_csv(sweep / "results.csv"), varied_keys(sweep), result)


def values_text(pairs) -> str:
    """A scene's or held values as 'count 900, radius_m 0.063' (keys by their last part, blanks left out)."""
    return ", ".join(f"{k.split('.')[-1]} {v:g}" if isinstance(v, float) else f"{k.split('.')[-1]} {v}"
                     for k, v in pairs if not blank(v)) or "-"


HEAD = ("scene", "figure", "held", "larger end", "other end", "difference")


def rows(found: list[Trend]) -> list[tuple[str, ...]]:
    """One row per trend, grouped by scene (HEAD's columns)."""
    scenes = list(dict.fromkeys(t.scene for t in found))
    return [(values_text(t.scene), t.direction.figure, values_text(t.at), t.larger.text(), t.smaller.text(), t.text())
            for t in sorted(found, key=lambda t: scenes.index(t.scene))]


def verdicts(found: list[Trend]) -> list[str]:
    """Per scene: at how many held values each figure's direction holds beyond the seeds' scatter."""
    out = []
    for scene in dict.fromkeys(t.scene for t in found):
        mine = [t for t in found if t.scene == scene]
        counts = [f"{fig} {sum(t.holds for t in mine if t.direction.figure == fig)} of "
                  f"{sum(t.direction.figure == fig for t in mine)}" for fig in dict.fromkeys(t.direction.figure for t in mine)]
        out.append(f"{values_text(scene)}: the report's direction beyond the scatter: {'; '.join(counts)}")
    return out
