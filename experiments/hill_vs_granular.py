"""Dry pair granlab/hill against pair granular on the demo LWD bed, on the same states.

A chain is chaotic: two runs that differ only in rounding (1 and 2 MPI ranks) end with different
beds. So each law is compared on the same starting state, beside that rounding floor:
  - the drop: the same suspended packing settles under each law (settled height, solid fraction);
  - the load: the same placed plate (the run's lwd-plate restart) is loaded under each law
    (peak deflection per impact, Delta), with pair granular on 1 and on 2 ranks for the floor,
    and granlab/hill with the memo's Coulomb limit (signed net force, the default) and with
    LAMMPS's (|Fn|).

    python experiments/hill_vs_granular.py --parent runs/demo --run /tmp/hill-vs-granular
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from granlab.physics import analysis
from granlab.engines import lammps
from granlab.outputs import tables as outputs
from granlab.config.chain import with_overrides, as_dict
from granlab.run.runs import resolve_config
from granlab.chain.model import DECK
from granlab.chain.registry import STAGES
from granlab.run.manifest import manifest, stage_scene
from granlab.chain.deck import prepare


def variant(cfg, pair_style: str):
    data = as_dict(cfg)
    data["contact"] = dict(data["contact"], pair_style=pair_style)
    return with_overrides(cfg.test, data)[0]


def run(rundir: Path, name: str, stage: str, cfg, np_: int = 1, coulomb: str = "") -> Path:
    """Render ``stage`` for cfg beside its parent in rundir, run it in rundir/name."""
    s = STAGES[stage]
    parent = manifest(rundir / s.parent) if s.parent else {}
    work = rundir / name
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    for fname, text in prepare(s, stage_scene(s, cfg), parent).items():
        if coulomb:
            text = text.replace("pair_style      granlab/hill", f"pair_style      granlab/hill coulomb {coulomb}")
        (work / fname).write_text(text)
    lammps.run_deck(stage, work, DECK, lammps.Launch(np=np_, in_process=False))
    return work


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parent", type=Path, required=True, help="an LWD run with lwd-plate complete (pair granular)")
    ap.add_argument("--run", type=Path, required=True)
    a = ap.parse_args()
    cfg = resolve_config(a.parent, "lwd", None, (), ())
    a.run.mkdir(parents=True, exist_ok=True)
    shutil.copytree(a.parent / "lwd-plate", a.run / "lwd-plate", dirs_exist_ok=True)
    print("drop from the same suspended packing: settled height (m), solid fraction")
    for law in ("granular", "hill"):
        work = run(a.run, f"drop-{law}", "lwd-drop", variant(cfg, law))
        last = outputs.parse_events(work)[-1]
        print(f"  {law:10s} {last['surface_m']:.6f} {last['solid_fraction']:.4f}")
    print("load on the same placed plate: peak deflection per impact (um), Delta (um)")
    rows = {}
    for name, law, np_, coulomb in (("granular, 1 rank", "granular", 1, ""), ("granular, 2 ranks", "granular", 2, ""),
                                    ("hill, memo limit", "hill", 1, ""), ("hill, |Fn| limit", "hill", 1, "absolute")):
        work = run(a.run, "load-" + name.replace(", ", "-").replace(" ", "_").replace("|", ""), "lwd-load",
                   variant(cfg, law), np_, coulomb)
        history = outputs.parse_history(work, "lwd")
        peaks = analysis.peak_deflections_um(history, list(range(1, cfg.load.impacts + 1)))
        rows[name] = (peaks, analysis.delta_um(peaks, cfg.load.averaged_impacts))
        print(f"  {name:18s} {' '.join(f'{p:6.1f}' for p in peaks)}  Delta {rows[name][1]:6.2f}", flush=True)
    (a.run / "hill_vs_granular.json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
