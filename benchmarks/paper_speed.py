"""Speed benchmark: granlab stages against bare LAMMPS on the same particles, same dt, same run.

Scenes 'paper-lwd' (report Appendix C.3: 14662 Class 5 particles in a 0.26 m cylinder) and
'paper-dcp' (Appendix C.4: 17476 particles in a 0.15 m cylinder), --test lwd|dcp. For each
measured stage, granlab runs with the report's fixed durations capped at --sim-time seconds;
bare LAMMPS then runs the same particles (the same data file or parent restart) with plain
pair granular, the same fixed walls, nve/sphere and gravity, no bodies and no monitors, for the
same number of steps. Prints wall time, wall time per simulated second and particle-steps/s.

    python benchmarks/paper_speed.py --run /tmp/bench --sim-time 0.01
    python benchmarks/paper_speed.py --test dcp --run /tmp/bench --parent runs/dcp-paper --np 2

With --parent, the compaction stage (LWD lid, DCP surcharge) is measured on the settled bed of
an existing paper run (its drop stage is copied), with that run's configuration; for the DCP,
when the parent has dcp-compact too, the cone stage is measured on its compacted bed as well.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import shutil

from granlab.engines import lammps
from granlab.studies.bare import bare_deck
from granlab.config.chain import load_config
from granlab.run.runs import resolve_config, stage
from granlab.chain.bed import skipped_fall_s
from granlab.chain.model import Scene


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--run", type=Path, required=True)
    ap.add_argument("--sim-time", type=float, default=0.01, help="simulated seconds per measured stage")
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--parent", type=Path, default=None, help="paper run whose settled drop to start from")
    ap.add_argument("--test", choices=["lwd", "dcp"], default="lwd")
    args = ap.parse_args()
    t = args.sim_time
    test = args.test
    section = "compact" if test == "lwd" else "surcharge"
    # the disc's drop steps t seconds after the part of its fall that is not stepped
    impact = skipped_fall_s(load_config(test, "paper")[0].compaction()) + t
    disc = (f"{section}.impacts=1", f"{section}.impact_time_s={impact!r}", f"{section}.settle_time_s={t / 10}")
    cone = (f"cone.min_time_s={t}", f"cone.max_time_s={t}")   # runs exactly t (caps clip the minimum)
    measured = [(f"{test}-drop", "read_data particles.data"),
                (f"{test}-compact", f"read_restart ../{test}-drop/final.restart")]
    fixed = ("settle.fixed_durations=true",)
    if args.parent:
        args.run.mkdir(parents=True, exist_ok=True)
        shutil.copytree(args.parent / f"{test}-drop", args.run / f"{test}-drop", dirs_exist_ok=True)
        # the parent's settle section must stay as it was (the copied stages are checked against it)
        cfg = resolve_config(args.parent, test, None, (), disc + (cone if test == "dcp" else ()))
        measured = measured[1:]
        if test == "dcp" and (args.parent / "dcp-compact" / "stage.json").exists():
            # the cone on the parent's own compacted bed (its surcharge stays)
            shutil.copytree(args.parent / "dcp-compact", args.run / "dcp-compact", dirs_exist_ok=True)
            cfg = resolve_config(args.parent, test, None, (), cone)
            measured = [("dcp-cone", "read_restart ../dcp-compact/final.restart")]
    else:
        sets = fixed + (f"drop.max_time_s={t}", "drop.min_time_s=0.0") + disc
        cfg, _ = load_config(test, "paper", sets=sets)
    scene = Scene(cfg)
    launch = lammps.Launch(np=args.np)
    rows = []
    for name, read in measured:
        res = stage(args.run, name, cfg, launch, "paper")
        sim = res.manifest["results"]["t_end_s"] - res.manifest["events"][0]["t_start_s"]
        steps = round(sim / scene.dt)
        bare_dir = args.run / f"bare-{name}"
        bare_dir.mkdir(exist_ok=True)
        if name == "lwd-drop":
            (bare_dir / "particles.data").write_bytes((res.stage_dir / "particles.data").read_bytes())
        (bare_dir / "deck.lmp").write_text(bare_deck(scene, read, steps))
        start = time.time()
        lammps.run_deck(f"bare {name}", bare_dir, "deck.lmp", launch)
        bare_wall = time.time() - start
        g_wall = res.manifest["wall_time_s"]
        n = cfg.mixture.count
        rows.append({"stage": name, "sim_s": sim, "steps": steps, "granlab_wall_s": g_wall,
                     "bare_wall_s": bare_wall, "granlab_s_per_sim_s": g_wall / sim,
                     "bare_s_per_sim_s": bare_wall / sim, "granlab_particle_steps_per_s": n * steps / g_wall,
                     "bare_particle_steps_per_s": n * steps / bare_wall, "overhead": g_wall / bare_wall - 1.0})
    print(f"scene paper-{test}: {cfg.mixture.count} particles, dt = {scene.dt:.4g} s, {launch.describe()}")
    print(f"{'stage':<12} {'sim s':>7} {'granlab wall s':>15} {'bare wall s':>12} {'granlab s/sim-s':>16} "
          f"{'bare s/sim-s':>13} {'granlab p-steps/s':>18} {'bare p-steps/s':>15} {'overhead':>9}")
    for r in rows:
        print(f"{r['stage']:<12} {r['sim_s']:>7.4f} {r['granlab_wall_s']:>15.1f} {r['bare_wall_s']:>12.1f} "
              f"{r['granlab_s_per_sim_s']:>16.0f} {r['bare_s_per_sim_s']:>13.0f} "
              f"{r['granlab_particle_steps_per_s']:>18.3g} {r['bare_particle_steps_per_s']:>15.3g} "
              f"{r['overhead']:>8.1%}")
    (args.run / "benchmark.json").write_text(json.dumps(rows, indent=2))


if __name__ == "__main__":
    main()
