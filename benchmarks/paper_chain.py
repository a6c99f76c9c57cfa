"""A whole paper chain (LWD or DCP, report Appendix C.3/C.4) run or resumed, and its cost per stage.

Runs ``granlab run <test> --preset paper`` in --run (resuming it from its checkpoints, stages
already complete kept), then prints per stage: simulated time, wall time, wall seconds per
simulated second, particle-steps per second, and bare LAMMPS on the same particles in the same
run: pair granular, LAMMPS's fixed walls, nve/sphere and gravity, no bodies and no monitors, for
--bare-s simulated seconds from the stage's own starting state (the drop's data file, the parent
stage's final restart). The stages' wall times sum to the chain's; the machine's load average
before and after says whether the run had the cores to itself.

    python benchmarks/paper_chain.py --test lwd --run runs/paper-chain --np 2
    python benchmarks/paper_chain.py --test dcp --run runs/paper-dcp --np 2 --bare-s 0.005
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from granlab.chain.model import Scene
from granlab.chain.registry import CHAINS, STAGES
from granlab.engines import lammps
from granlab.engines.decks import lammps_quote
from granlab.engines.engine import ENGINES
from granlab.engines.plugin import plugin_path
from granlab.outputs import tables as outputs
from granlab.run.manifest import stage_scene
from granlab.run.runs import resolve_config, run_chain
from granlab.rundir import read_json, write_json
from granlab.studies.bare import bare_deck

BARE_FILE = "paper_chain_bare.json"    # bare LAMMPS's windows, kept per stage and starting state


def stage_row(name: str, man: dict, particles: int, dt: float) -> dict:
    sim = outputs.simulated_s(man["events"])
    wall = man["wall_time_s"]
    ends = ", ".join(f"{e['tag']} {e['t_end_s'] - e['t_start_s']:.3f} s {outputs.ENDED[outputs.end_reason(e)]}"
                     for e in man["events"])
    return {"stage": name, "phases": len(man["events"]), "ends": ends,
            "sim_s": sim, "wall_s": wall, "wall_per_sim_s": wall / sim if sim else float("nan"),
            "particle_steps_per_s": particles * sim / dt / wall if wall else float("nan")}


def bare_window(rundir: Path, name: str, man: dict, scene: Scene, window_s: float, launch: lammps.Launch,
                kept: dict) -> dict:
    """Bare LAMMPS for window_s from the stage's starting state at the stage's own time step (a DCP
    blow's is half the chain's), measured once per parent restart and step."""
    key = f"{name}:{man.get('parent_final_restart_sha256') or 'data'}:{window_s!r}:{launch.np}:{scene.dt!r}"
    if key not in kept:
        work = rundir / f"bare-{name}"
        work.mkdir(exist_ok=True)
        if man.get("parent"):
            read = f"read_restart {lammps_quote((rundir / man['parent'] / 'final.restart').resolve())}"
        else:
            read = f"read_data {lammps_quote((rundir / name / 'particles.data').resolve())}"
        steps = max(1, round(window_s / scene.dt))
        (work / "deck.lmp").write_text(bare_deck(scene, read, steps, plugin=str(plugin_path())))
        start = time.time()
        lammps.run_deck(f"bare {name}", work, "deck.lmp", launch)
        wall = time.time() - start
        kept[key] = {"sim_s": steps * scene.dt, "wall_s": wall}
    b = kept[key]
    return {"bare_sim_s": b["sim_s"], "bare_wall_s": b["wall_s"], "bare_wall_per_sim_s": b["wall_s"] / b["sim_s"],
            "bare_particle_steps_per_s": scene.cfg.mixture.count * b["sim_s"] / scene.dt / b["wall_s"]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--test", choices=sorted(CHAINS), default="lwd")
    ap.add_argument("--run", type=Path, required=True, help="the chain's run directory (resumed if it exists)")
    ap.add_argument("--np", type=int, default=2)
    ap.add_argument("--bare-s", type=float, default=0.01, help="simulated seconds of each bare LAMMPS window")
    ap.add_argument("--preset", default="paper", help="another preset (with --config: a quick check of this script)")
    ap.add_argument("--config", type=Path, action="append", default=[], help="as granlab run --config")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="as granlab run --set")
    a = ap.parse_args()
    load_before = os.getloadavg()
    cfg = resolve_config(a.run, a.test, a.preset, tuple(a.config), tuple(a.set))
    launch = lammps.Launch(np=a.np)
    start = time.time()
    run_chain(a.run, a.test, cfg, launch, a.preset)
    this_call = time.time() - start
    load_after = os.getloadavg()

    scene = Scene(cfg)     # the chain's; each stage's own below (its time step)
    kept_path = a.run / BARE_FILE
    kept = json.loads(kept_path.read_text()) if kept_path.exists() else {}
    rows = []
    for name in CHAINS[a.test]:
        man = read_json(a.run / name / "stage.json")
        own = stage_scene(STAGES[name], cfg, a.run)
        row = stage_row(name, man, cfg.mixture.count, own.dt)
        row["dt_s"] = own.dt
        row.update(bare_window(a.run, name, man, own, a.bare_s, launch, kept))
        write_json(kept_path, kept)
        rows.append(row)
    write_json(a.run / "paper_chain.json", {"test": a.test, "np": a.np, "particles": cfg.mixture.count,
                                             "dt_s": scene.dt, "contact_law": scene.law_used,
                                             "stages": rows, "load_before": load_before,
                                             "load_after": load_after})

    print(f"{a.preset} {a.test.upper()} chain in {a.run}: {cfg.mixture.count} particles, dt = {scene.dt:.4g} s, "
          f"{scene.law_used}, {ENGINES[cfg.numerics.engine].launched(launch)}")
    print(f"load average (1, 5, 15 min) before {', '.join(f'{x:.2f}' for x in load_before)}, after "
          f"{', '.join(f'{x:.2f}' for x in load_after)}; this call {this_call:.0f} s (stages already "
          f"complete are not rerun)")
    print(f"{'stage':<12} {'sim s':>7} {'wall s':>8} {'wall/sim-s':>11} {'p-steps/s':>10} "
          f"{'bare wall/sim-s':>16} {'bare p-steps/s':>15}  phases (simulated time, how each ended)")
    for r in rows:
        print(f"{r['stage']:<12} {r['sim_s']:>7.4f} {r['wall_s']:>8.0f} {r['wall_per_sim_s']:>11.0f} "
              f"{r['particle_steps_per_s']:>10.3g} {r['bare_wall_per_sim_s']:>16.0f} "
              f"{r['bare_particle_steps_per_s']:>15.3g}  {r['ends']}")
    total_sim, total_wall = sum(r["sim_s"] for r in rows), sum(r["wall_s"] for r in rows)
    print(f"{'chain':<12} {total_sim:>7.4f} {total_wall:>8.0f} {total_wall / total_sim:>11.0f}   "
          f"({total_wall / 60:.1f} min)")
    summary = read_json(a.run / "summary.json")
    print("results: " + "; ".join(f"{label} {shown} {unit}" for label, shown, unit in outputs.headline(summary)))


if __name__ == "__main__":
    main()
