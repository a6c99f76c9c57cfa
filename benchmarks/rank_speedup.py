"""2-rank speed-up on a paper bed: bare LAMMPS (pair granular, fixed walls, gravity,
granlab's x-y decomposition and neighbour lists -- per atom type on a bed of several size
classes -- or with --split bed the bed cut along its height at equal counts) continues a
restart of the bed for N steps on 1 and on 2 MPI ranks, the two alternating, repeated; prints
particle-steps per second and the speed-up. Then the machine's own ceiling: two independent
1-rank copies of the same deck run side by side (no MPI between them); their combined rate over
one copy's alone bounds what any 2-rank run can reach on this machine (shared memory bandwidth
and caches, the hypervisor's two vCPUs). The bed is a run's restart (a stage's final.restart or
a drop checkpoint) with that run's configuration.

    python benchmarks/rank_speedup.py --run runs/dcp-paper --restart runs/dcp-paper/dcp-compact/final.restart
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from granlab.engines import lammps
from granlab.studies.bare import bare_deck
from granlab.run.runs import resolve_config
from granlab.rundir import read_json
from granlab.chain.model import Scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, required=True, help="the run whose configuration made the restart")
    ap.add_argument("--restart", type=Path, required=True)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--split", choices=("bed", "column"), default="column",
                    help="column: x-y (granlab's stages); bed: along the height at equal counts (an experiment)")
    ap.add_argument("--work", type=Path, default=Path("/tmp/rank-speedup"))
    args = ap.parse_args()
    test = read_json(args.run / "config.json")["test"]
    cfg = resolve_config(args.run, test, None, (), ())
    args.work.mkdir(parents=True, exist_ok=True)
    shutil.copy(args.restart, args.work / "bed.restart")
    for np_ in (1, 2):  # the deck a stage writes (the same on any number of ranks)
        (args.work / f"deck-{np_}.lmp").write_text(
            bare_deck(Scene(cfg), "read_restart bed.restart", args.steps, settled=args.split == "bed"))
    # 1 and 2 ranks alternate, so that both meet the same drifts of the machine's load
    walls, loops = {1: [], 2: []}, {1: [], 2: []}
    for _ in range(args.repeats):
        for np_ in (1, 2):
            start = time.perf_counter()
            loops[np_].append(loop_time(args.work, np_))
            walls[np_].append(time.perf_counter() - start)
    rates = {np_: cfg.mixture.count * args.steps / statistics.median(loops[np_]) for np_ in (1, 2)}
    for np_ in (1, 2):
        print(f"{np_} rank(s): {args.steps} steps of {cfg.mixture.count} particles, wall {', '.join(f'{w:.1f}' for w in walls[np_])} s, "
              f"loop {', '.join(f'{w:.1f}' for w in loops[np_])} s, {rates[np_]:.3g} particle-steps/s (median loop)", flush=True)
    pairs = [a / b for a, b in zip(loops[1], loops[2])]
    print(f"speed-up of each alternating pair: {', '.join(f'{x:.2f}' for x in pairs)}")
    speedup = rates[2] / rates[1]
    print(f"speed-up 2 ranks / 1 rank (loop time): {speedup:.2f} (goal 1.7)")
    one = statistics.median(loops[1])
    ceilings = [sum(one / t for t in side_by_side(args.work)) for _ in range(args.repeats)]
    ceiling = statistics.median(ceilings)
    print(f"machine ceiling, two 1-rank copies side by side, combined rate / one alone: "
          f"{', '.join(f'{c:.2f}' for c in ceilings)} (median {ceiling:.2f}); the 2-rank run reaches "
          f"{speedup / ceiling:.0%} of it")


def loop_time(work: Path, np_: int) -> float:
    """LAMMPS's own time of the time-stepping loop (without reading the restart) of
    work/deck-NP.lmp on np_ ranks."""
    lammps.run_deck(f"bare np{np_}", work, f"deck-{np_}.lmp", lammps.Launch(np=np_, in_process=False))
    return float(re.search(r"Loop time of (\S+)", (work / "log.lammps").read_text()).group(1))


def side_by_side(work: Path) -> list[float]:
    """Loop times of two independent 1-rank copies of work's deck started together."""
    copies = []
    for name in ("copy-a", "copy-b"):
        (work / name).mkdir(exist_ok=True)
        for f in ("deck-1.lmp", "bed.restart"):
            shutil.copy(work / f, work / name / f)
        copies.append(work / name)
    with ThreadPoolExecutor(max_workers=2) as pool:
        return list(pool.map(lambda d: loop_time(d, 1), copies))


if __name__ == "__main__":
    main()
