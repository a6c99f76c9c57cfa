"""granlab command line: one registry of subcommands, each with its arguments and run function.

Exit codes: 0 ok, 1 other granlab error, 2 bad configuration or command line, 3 engine or
compiler missing, 4 stage order / stale parent, 5 LAMMPS failed, 6 instability, 7 bad outputs,
10 the run directory cannot be written; 130 interrupted (rerun to continue); 'granlab status': 0 complete, 8 incomplete (running, interrupted or not started), 9 failed.
"""

from __future__ import annotations

import argparse
import errno
import json
import os
import signal
import sys
import threading
import warnings
from pathlib import Path

from granlab.engines import lammps
from granlab.chain.registry import STAGES
from granlab.errors import ConfigError, GranlabError, RunDirError
from granlab.outputs.tables import headline
from granlab.rundir import cannot_write, check_writable
from granlab.engines.lammps import Launch
from granlab.run.runs import resolve_config
from granlab.engines.liggghts import binary
from granlab.run import runs
from granlab.studies import replicas
from granlab.engines.plugin import plugin_path
from granlab.config.chain import CONFIGS, PRESETS, as_dict, describe, load_config
from granlab.run.manifest import check_parent, stage_scene
from granlab.chain.deck import prepare
from granlab.physics.translation import EQS, predict
from granlab.run import status as status_codes
from granlab.run.status import report
from granlab.studies.crosscheck import runners as cc_run, scenes as cc_scenes, tables as cc_tables
from granlab.studies import scenes
from granlab.studies import slurm, sweep as sw
from granlab.studies import bench
from granlab.studies import compare
from granlab.report.html import write_report
from granlab.chain.registry import CHAINS

# what an unwritable run directory raises
WRITE_ERRNOS = (errno.EROFS, errno.EACCES, errno.EPERM, errno.ENOSPC, errno.EDQUOT)


def _config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--run", required=True, type=Path, help="run directory (created if missing)")
    p.add_argument("--preset", choices=list(PRESETS), default=None,
                   help="paper = report scale; demo = small scene (default for a new run directory)")
    p.add_argument("--config", action="append", default=[], type=Path, metavar="FILE",
                   help="TOML file of overrides (repeatable)")
    p.add_argument("--set", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override one value (repeatable)")
    p.add_argument("--np", type=int, default=1, help="MPI ranks (1 = in-process LAMMPS)")
    p.add_argument("--engine", choices=["lammps", "liggghts"], default=None,
                   help="the DEM engine (numerics.engine; LIGGGHTS: Debian's package, dry LWD chain)")
    p.add_argument("--lmp", default=None, metavar="PATH",
                   help="a site's LAMMPS executable instead of the wheel's (GRANLAB_LMP; needs GRANULAR and "
                        "PLUGIN); its MPI launcher: GRANLAB_MPIEXEC (default mpiexec)")


def _launch(args):
    if args.np < 1:
        raise ConfigError(f"--np {args.np}: need at least 1 MPI rank")
    return Launch(np=args.np)


def _cfg(args, test: str, start: tuple[Path, str] | None = None):
    """The configuration of the command's run (--from: the other run's, changed by --config and
    --set, its stages taken into --run), checked before anything runs."""
    sets = tuple(args.set) + ((f"numerics.engine={args.engine}",) if args.engine else ())
    if start is None:
        cfg = resolve_config(args.run, test, args.preset, tuple(args.config), sets)
        check_writable(args.run)
    else:
        check_writable(args.run)     # before the other run's stages are linked in
        cfg = runs.start_from(args.run, start[0], start[1], test, tuple(args.config), sets, args.preset)
    if cfg.numerics.engine == "liggghts":
        if args.np != 1:   # a configuration error comes before the search for the engine
            raise ConfigError(f"--np {args.np}: granlab runs LIGGGHTS on one rank (--np 1)")
        binary()   # a clear message before anything runs when it is missing
    return cfg


def cmd_stage(args) -> int:
    if args.extend is not None and args.extend <= 0:
        raise ConfigError(f"--extend {args.extend}: give a positive number of seconds")
    cfg = _cfg(args, STAGES[args.name].test)
    res = runs.stage(args.run, args.name, cfg, _launch(args), args.preset, args.extend or 0.0)
    print(json.dumps({"stage": res.name, **res.manifest["results"]}, indent=2, default=float))
    return 0


def start_point(value: str | None) -> tuple[Path, str] | None:
    """--from RUN/STAGE as (RUN, STAGE)."""
    if value is None:
        return None
    path = Path(value.rstrip("/"))
    if path.name not in STAGES:
        raise ConfigError(f"--from {value}: give a run directory and one of its stages, e.g. runs/paper/lwd-plate")
    return path.parent, path.name


def cmd_run(args) -> int:
    reps = replicas.Replicas(args.replicas, args.replica_mode, args.replicas_from,
                             args.replica_amplitude_m).check(args.chain)
    start = start_point(args.start)
    if args.upto and args.upto not in CHAINS[args.chain]:
        raise ConfigError(f"--upto {args.upto}: give one of the {args.chain.upper()} chain's stages "
                          f"({', '.join(CHAINS[args.chain])})")
    if args.upto and reps.count > 1 and CHAINS[args.chain].index(args.upto) < CHAINS[args.chain].index(reps.stage):
        raise ConfigError(f"--upto {args.upto} with --replicas: the copies would stop before their disturbed stage "
                          f"{reps.stage}; give --upto {reps.stage} or later (or --replicas-from an earlier stage)")
    if start and reps.count > 1 and (reps.mode == "seeds" or
                                     CHAINS[args.chain].index(reps.stage) <= CHAINS[args.chain].index(start[1])):
        raise ConfigError(f"--from {args.start} with --replicas: a variant's copies share its bed; disturb a stage "
                          f"after {start[1]} (--replica-mode disturb, --replicas-from)")
    cfg = _cfg(args, args.chain, start)
    if reps.count > 1:
        replicas.run_replicas(args.run, cfg, reps, _launch(args), args.preset, upto=args.upto)
    else:
        runs.run_chain(args.run, args.chain, cfg, _launch(args), args.preset, upto=args.upto)
    summary = runs.summary(args.run, cfg)
    print(json.dumps(summary, indent=2, default=float) if args.json else results_table(summary))
    return 0


def results_table(summary: dict) -> str:
    """The chain's headline results, one per line with units (--json: the whole summary)."""
    rows = [f"  {label:34s} {shown} {unit}".rstrip() for label, shown, unit in headline(summary)]
    return "\n".join([f"{summary['test'].upper()} results (--json: every number of summary.json)", *rows])


def cmd_plugin(args) -> int:
    print(plugin_path())
    return 0


def cmd_params(args) -> int:
    rows = describe(CONFIGS[args.test])
    if args.markdown:
        print(params_table(rows))
        return 0
    # the values a preset gives (the class defaults are the paper preset's)
    values = as_dict(load_config(args.test, args.preset)[0])
    print(f"{args.test.upper()} keys, values of preset '{args.preset}'")
    print(f"{'key':<38} {'value':<24} {'units':<7} {'allowed':<22} PFC macro")
    for r in rows:
        section, key = r["key"].split(".", 1)
        value = values[section][key]
        shown = (", ".join(f"{v:g}" for v in value) if isinstance(value, (list, tuple))
                 else f"{value:g}" if isinstance(value, float) else f"{value}")
        print(f"{r['key']:<38} {shown:<24} {r['units']:<7} {r['range']:<22} {r['pfc']}")
    return 0


def params_table(rows: list[dict]) -> str:
    """The parameter table of docs/parameters.md (Markdown)."""
    def default(v) -> str:
        return ", ".join(f"{x:g}" for x in v) if isinstance(v, tuple) else (f"{v:g}" if isinstance(v, float) else str(v))
    lines = ["| key | default | units | allowed | PFC macro (Appendix C) |", "|---|---|---|---|---|"]
    lines += [f"| `{r['key']}` | {default(r['default'])} | {r['units']} | {r['range']} | "
              f"{'`' + r['pfc'] + '`' if r['pfc'] else ''} |" for r in rows]
    return "\n".join(lines)


def cmd_render(args) -> int:
    """Print the deck a stage would run (a dry run: nothing is executed)."""
    stage = STAGES[args.name]
    cfg = _cfg(args, stage.test)
    parent = check_parent(args.run, stage, cfg)
    print(prepare(stage, stage_scene(stage, cfg, args.run), parent)["deck.lmp"])
    return 0


def cmd_predict(args) -> int:
    """Model parameters and predicted field values for a material (report Chapter 8)."""
    try:
        p = predict(args.test, args.gn, args.moisture_pct)
    except ValueError as exc:
        raise ConfigError(str(exc)) from None
    what = "Delta (um)" if args.test == "lwd" else "DPI (mm/blow)"
    print(f"{args.test.upper()}: GN {p.gn:g}, gravimetric moisture {p.moisture_pct:g} %")
    eq = EQS[args.test]
    print(f"  model parameters: friction mu {p.mu:.4g}, suction tau_DEM,eq {p.tau_kpa:.4g} kPa (report eqs. "
          f"{eq['mu']}, {eq['tau']})")
    print(f"  predicted {what}: model {p.model:.4g} (eq. {eq['model']}), field {p.field:.4g} (eq. {eq['scale']})"
          + (f"; E_LWD {p.e_lwd_mpa:.4g} MPa" if p.e_lwd_mpa else ""))
    print(f"  field target {what}: {p.target:.4g} (eq. {eq['field']})"
          + (f"; E_LWD {p.e_lwd_target_mpa:.4g} MPa" if p.e_lwd_target_mpa else ""))
    return 0


def cmd_status(args) -> int:
    # a sweep directory: each member (and with --executor slurm, each job) by its state
    lines = slurm.sweep_status(args.run) or sw.status_lines(args.run)
    if lines is not None:
        print("\n".join(lines))
        if any(": failed" in line or ": FAILED" in line for line in lines):
            return status_codes.FAILED
        return status_codes.COMPLETE if all(": complete" in line for line in lines) else status_codes.INCOMPLETE
    text, code = report(args.run)
    print(text)
    return code


def cmd_compare(args) -> int:
    """Runs side by side, or a run beside the report's table, against the chaos floor."""
    if len(args.runs) > 2:
        raise ConfigError("granlab compare takes one run (beside the report's table) or two (side by side)")
    lines = compare.runs_table(*args.runs, every=args.all).markdown() if len(args.runs) == 2 else []
    if len(args.runs) == 1 or args.table:
        lines += [""] * bool(lines) + compare.published_table(args.runs[0], args.table, args.column).markdown()
    print("\n".join(lines))
    return 0


def cmd_crosscheck(args) -> int:
    """Two-body scenes on LAMMPS and on the reference kernel at several dt (DESIGN 6)."""
    if args.scene:
        return crosscheck_scene(args)
    cfg, _ = load_config("lwd", "paper")
    timesteps = tuple(d * 1e-6 for d in args.dt_us) if args.dt_us else cc_scenes.TIMESTEPS_S
    if any(d <= 0 for d in timesteps):
        raise ConfigError("--dt-us: time steps must be > 0")
    if args.bed_s < 0 or args.bed_seeds < 1 or any(b and min(b) <= 0 for b in (args.plate, args.cone)):
        raise ConfigError("--bed-s must be >= 0, --bed-seeds >= 1, --plate and --cone SETTLE_S SEAT_S all > 0 "
                          "(seconds)")
    engines = set(args.engines.split(","))
    unknown = engines - {"lammps", "kernel", "liggghts"}
    if unknown or not {"lammps", "kernel"} <= engines:
        raise ConfigError(f"--engines {args.engines}: give lammps,kernel and optionally liggghts")
    if args.moist_bed_s < 0 or (args.moist_bed_s and "liggghts" not in engines):
        raise ConfigError("--moist-bed-s SECONDS (> 0) compares with LIGGGHTS's capillary model: add liggghts "
                          "to --engines")
    if "liggghts" in engines:
        binary()   # a clear message before anything runs when it is missing
    rows = cc_run.crosscheck(cfg, args.out / "work", timesteps=timesteps, with_liggghts="liggghts" in engines)
    print(cc_tables.table(rows))
    cc_tables.write_csv(rows, args.out / "crosscheck.csv")
    if "liggghts" in engines:
        cap = cc_run.compare_capillary(cfg, args.out / "work" / "capillary")
        print(cc_tables.capillary_table(cap))
        cc_tables.write_capillary_csv(cap, args.out / "capillary.csv")
    if args.bed_s > 0:
        demo, _ = load_config("lwd", "demo")
        beds = cc_run.settle_bed(demo, args.out / "work", args.bed_s, [e for e in ("lammps", "liggghts", "kernel")
                                                                    if e in engines])
        seeds = cc_run.seed_beds(demo, args.out / "work", args.bed_s, args.bed_seeds) if "lammps" in engines else []
        print(cc_tables.bed_table(beds, args.bed_s, demo, seeds))
        cc_tables.write_bed_csv(beds, args.out / "bed.csv")
    if args.moist_bed_s > 0:
        # the DCP demo bed (one 10 mm size class: one bridge volume fits every pair), dry and moist
        dcp, _ = load_config("dcp", "demo")
        for label, c in (("dry", dcp), ("moist", cc_scenes.CapillaryPair().moist(dcp))):
            beds = cc_run.settle_bed(c, args.out / "work", args.moist_bed_s, ("lammps", "liggghts"))
            print(f"{label}: " + cc_tables.bed_table(beds, args.moist_bed_s, c))
            cc_tables.write_bed_csv(beds, args.out / f"bed-{label}.csv")
    loaded_engines = cc_run.LOADED_ENGINES_LIGGGHTS if "liggghts" in engines else cc_run.LOADED_ENGINES
    for name, times, test, make in (("plate", args.plate, "lwd", cc_scenes.LoadedBody.plate),
                                    ("cone", args.cone, "dcp", cc_scenes.LoadedBody.cone)):
        if times:
            demo, _ = load_config(test, "demo")
            body = make(demo)
            states = cc_run.loaded_bed(demo, args.out / "work", *times, body, engines=loaded_engines)
            print(cc_tables.loaded_table(states, body))
            cc_tables.write_loaded_csv(states, args.out / f"{name}.csv")
    png = args.out / "crosscheck.png"
    print(f"wrote {args.out / 'crosscheck.csv'}" + (f" and {png}" if cc_tables.plot(rows, png) else " (no matplotlib: no PNG)"))
    return 0


def crosscheck_scene(args) -> int:
    """One two-body scene on every engine: LAMMPS (pair granular, granlab/hill per tangential
    rule), the reference kernel (per rule), LIGGGHTS when asked; one table, force histories."""
    scene = scenes.load_scene(args.scene)
    engines = set(args.engines.split(","))
    unknown = engines - {"lammps", "kernel", "liggghts"}
    if unknown or not engines:
        raise ConfigError(f"--engines {args.engines}: give any of lammps, kernel, liggghts")
    if "liggghts" in engines:
        binary()
    names = [n for n in scenes.engines("liggghts" in engines)
             if ("lammps" in engines and (n == "granular" or n.startswith("hill-")))
             or ("kernel" in engines and n.startswith("kernel-")) or n == "liggghts"]
    args.out.mkdir(parents=True, exist_ok=True)
    results = scenes.compare(scene, args.out, names)
    text = scenes.table(scene, results)
    print(text)
    (args.out / "scene.txt").write_text(text + "\n")
    scenes.write_results(results, args.out / "scene.csv")
    print(f"wrote {args.out / 'scene.csv'} and the force histories {args.out}/ENGINE-forces.csv")
    return 0


def cmd_sweep(args) -> int:
    """A grid of overrides run as whole chains, one shared dry drop, resumable (report Table 5);
    locally, or as Slurm jobs (studies/slurm.py)."""
    if args.jobs < 1 or args.np < 1:
        raise ConfigError("--jobs and --np: need at least 1")
    path = sw.resolve_sweep_file(args.file)
    spec = sw.load_sweep(path)
    out = args.out or Path(path.name.removesuffix(".toml").removesuffix(".sweep"))
    run = sw.SweepRun(spec, out, jobs=args.jobs, np=args.np)
    if args.array_members:      # inside a Slurm job array: become this task's member
        slurm.exec_member(run, slurm.member_from_array(args.array_members))
    if args.executor == "slurm":
        options = slurm.SlurmOptions(partition=args.partition, time=args.time, ntasks=args.ntasks or args.np,
                                     account=args.account, extra=tuple(args.sbatch_arg), signal_s=args.signal_s)
        run.np = options.ntasks
        table = slurm.SlurmSweep(run, options).run(wait_s=args.wait)
        if table is None:
            print(f"submitted or queued; run the same command again to collect the finished members "
                  f"and resubmit any that ended without completing (jobs in {out / slurm.SLURM_DIR})")
            return 0
    else:
        table = run.run()
    col = sw.OBSERVABLE[spec.test]
    shown = [c for c in ("member", *spec.varied, "mu", "tau_kpa", col, "e_lwd_mpa") if c in table]
    print(table[shown].to_string(index=False))
    print(f"wrote {out / 'results.csv'} and {out / 'results.h5'}")
    if args.fit:
        try:
            f = sw.fit(out, spec.test, table)
        except ValueError as exc:
            print(f"fit: not made: {exc}")
        else:
            print(f"fit: {sw.fit_text(f)} -> {out / 'fit.json'}")
    return 0


def cmd_bench(args) -> int:
    """Speed against error on the demo chains: dt, particle count, MPI ranks, bare LAMMPS."""
    if any(f <= 0 for f in args.dt_factors) or any(n < 1 for n in args.ranks) or args.jobs < 1:
        raise ConfigError("--dt-factors must be > 0, --ranks and --jobs at least 1")
    for test in args.test:
        table = bench.bench(test, args.out, args.preset, tuple(args.config), tuple(args.dt_factors),
                            tuple(args.counts) if args.counts else None, tuple(args.ranks), args.jobs)
        print(bench.text(table, test))
        same = bench.same_bed(test, args.out, args.preset, tuple(args.config), tuple(args.dt_factors))
        print(bench.same_bed_text(same, test))
        print(f"wrote {args.out / f'bench-{test}.csv'}, {args.out / f'same-bed-{test}.csv'} and "
              f"{args.out / f'bench-{test}.png'}")
    return 0


def cmd_report(args) -> int:
    if (args.dir is None) == (args.run is None):
        raise ConfigError("granlab report: give the run or sweep directory, as DIR or --run DIR (one of them)")
    check_writable(args.dir or args.run)
    print(f"wrote {write_report(args.dir or args.run)}")
    return 0


def cmd_moisture(args) -> int:
    """What the [moisture] section of a run becomes in pair granlab/hill (Models I-III)."""
    cfg = _cfg(args, args.test)
    scene = stage_scene(STAGES[CHAINS[args.test][1]], cfg, args.run)
    m = scene.moisture
    print(json.dumps({"model": cfg.moisture.model, "pair_style": scene.common.pair_style,
                      "reach_m": m.reach_m if m else 0.0,
                      "particle_friction": (m.friction if m else None) or cfg.contact.friction_particle,
                      "how": scene.common.moisture_note}, indent=2))
    return 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="granlab", description="Virtual LWD and DCP tests (DEM on LAMMPS)")
    ap.add_argument("--traceback", action="store_true", help="show Python tracebacks of errors")
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("stage", help="run one stage of a chain")
    p.add_argument("name", choices=sorted(STAGES))
    _config_args(p)
    p.add_argument("--extend", type=float, default=None, metavar="SECONDS",
                   help="continue the stage from its last restart for this long")
    p.set_defaults(func=cmd_stage)

    p = sub.add_parser("run", help="run a whole chain, skipping complete stages")
    p.add_argument("chain", nargs="?", default="lwd", choices=sorted(CHAINS))
    _config_args(p)
    p.add_argument("--json", action="store_true", help="print the whole summary.json, not the results table")
    p.add_argument("--upto", default="", metavar="STAGE", help="run the chain's stages up to this one only")
    p.add_argument("--from", dest="start", default=None, metavar="RUN/STAGE",
                   help="take that run's stages up to STAGE (complete) and run the rest with its "
                        "configuration and --config/--set: a variant on the same bed")
    p.add_argument("--replicas", type=int, default=1, metavar="N",
                   help="N copies of the run (itself and N - 1 more): mean and s.d. of every result")
    p.add_argument("--replica-mode", choices=("disturb", "seeds"), default="disturb",
                   help="disturb: the bed of --replicas-from with every particle moved by up to "
                        "--replica-amplitude-m (the chaos floor); seeds: whole chains on the next seeds")
    p.add_argument("--replicas-from", default="", metavar="STAGE",
                   help="the stage whose starting bed is disturbed (default: the chain's load stage)")
    p.add_argument("--replica-amplitude-m", type=float, default=1e-9, metavar="M",
                   help="largest move of a particle in each direction, m (default 1e-9)")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("render", help="print a stage's deck without running it")
    p.add_argument("name", choices=sorted(STAGES))
    _config_args(p)
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("predict", help="model parameters and predicted Delta/E_LWD or DPI for a material")
    p.add_argument("--test", choices=sorted(CHAINS), required=True)
    p.add_argument("--gn", type=float, required=True, help="grading number")
    p.add_argument("--moisture-pct", type=float, required=True, metavar="W",
                   help="gravimetric moisture in percent (8.58, not 0.0858 as moisture.moisture_gravimetric)")
    p.set_defaults(func=cmd_predict)

    p = sub.add_parser("status", help="where a run stands: stages, progress, results, warnings")
    p.add_argument("--run", required=True, type=Path, help="the run directory")
    p.set_defaults(func=cmd_status)

    p = sub.add_parser("compare", help="runs side by side, or a run beside report Table 13/14, against "
                                       "the chaos floor of their copies (--replicas)")
    p.add_argument("runs", nargs="+", type=Path, metavar="RUN", help="one run directory, or two")
    p.add_argument("--table", choices=["13", "14"], default=None,
                   help="the report's table to set the (first) run beside (default with one run: its test's)")
    p.add_argument("--column", default=None,
                   help="the table's column: dry, 5, 8 (Table 13), dry, 6, 12 (Table 14); default dry for a dry run")
    p.add_argument("--all", action="store_true", help="every numeric result, not only the headline ones")
    p.set_defaults(func=cmd_compare)

    p = sub.add_parser("crosscheck", help="two-body scenes on LAMMPS and the reference kernel, several dt")
    p.add_argument("--out", type=Path, default=Path("crosscheck"), help="directory for the CSV and PNG")
    p.add_argument("--dt-us", type=float, nargs="*", default=None, metavar="DT",
                   help="time steps in microseconds (default 2 1 0.5 0.25)")
    p.add_argument("--engines", default="lammps,kernel", help="lammps,kernel[,liggghts] (LIGGGHTS: Debian package)")
    p.add_argument("--scene", default=None, metavar="FILE",
                   help="instead: one two-body scene (a .scene.toml file or a built-in name: steel-pair-psi4, "
                        "granite-on-steel) on every engine and tangential rule, one table")
    p.add_argument("--bed-s", type=float, default=0.0, metavar="SECONDS",
                   help="also settle the demo LWD bed this long on each engine (0 = not; the numpy kernel "
                        "takes about 1 ms per step)")
    p.add_argument("--bed-seeds", type=int, default=1, metavar="N",
                   help="with --bed-s: also settle the packings of N - 1 more seeds on LAMMPS (their spread)")
    p.add_argument("--moist-bed-s", type=float, default=0.0, metavar="SECONDS",
                   help="with liggghts: settle the DCP demo bed dry and with the report's 8 %% liquid bridge "
                        "(granlab/hill Model I, LIGGGHTS easo/capillary/viscous; bridges form on contact)")
    p.add_argument("--plate", type=float, nargs=2, default=None, metavar=("SETTLE_S", "SEAT_S"),
                   help="also load the demo LWD plate on the demo bed settled SETTLE_S and the plate seated "
                        "SEAT_S on LAMMPS, then the chain's pulse on LAMMPS and the kernel from that state")
    p.add_argument("--cone", type=float, nargs=2, default=None, metavar=("SETTLE_S", "SEAT_S"),
                   help="also one blow of the demo DCP cone-rod on the DCP demo bed settled SETTLE_S, the cone "
                        "seated SEAT_S on LAMMPS, then the blow on LAMMPS and the kernel from that state")
    p.set_defaults(func=cmd_crosscheck)

    p = sub.add_parser("sweep", help="run a grid of overrides (a sweep file), collect one results table")
    p.add_argument("file", help=f"sweep file (TOML), or a built-in one: {', '.join(sw.builtin_sweeps())}")
    p.add_argument("--out", type=Path, default=None, help="sweep directory (default: the file's name)")
    p.add_argument("--jobs", type=int, default=1, help="members run at the same time")
    p.add_argument("--np", type=int, default=1, help="MPI ranks per member")
    p.add_argument("--fit", action="store_true", help="fit the report's Chapter 8 forms to the results")
    p.add_argument("--executor", choices=("local", "slurm"), default="local",
                   help="local worker processes (default), or one Slurm job per shared drop and a job array "
                        "of its members; run the same command again to collect and resubmit")
    p.add_argument("--partition", default=None, help="Slurm partition (sbatch --partition)")
    p.add_argument("--time", default=None, help="Slurm time limit of each job (sbatch --time, e.g. 12:00:00)")
    p.add_argument("--ntasks", type=int, default=None, help="Slurm tasks (MPI ranks) per job (default: --np)")
    p.add_argument("--account", default=None, help="Slurm account (sbatch --account)")
    p.add_argument("--sbatch-arg", action="append", default=[], metavar="OPTION",
                   help="one more sbatch option, passed on as given (repeat for more; e.g. --sbatch-arg=--qos=long)")
    p.add_argument("--signal-s", type=int, default=120,
                   help="Slurm sends SIGTERM this many seconds before the time limit (granlab stops, resumable)")
    p.add_argument("--wait", type=float, default=None, metavar="SECONDS",
                   help="with --executor slurm: poll every SECONDS until no job is queued, then collect")
    p.add_argument("--lmp", default=None, metavar="PATH",
                   help="a site's LAMMPS executable instead of the wheel's (GRANLAB_LMP; needs GRANULAR and "
                        "PLUGIN); its MPI launcher: GRANLAB_MPIEXEC (default mpiexec)")
    p.add_argument("--array-members", type=Path, default=None, help=argparse.SUPPRESS)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("bench", help="speed against error on the demo chains (dt, count, ranks; bare LAMMPS)")
    p.add_argument("--test", nargs="+", choices=["lwd", "dcp"], default=["lwd", "dcp"])
    p.add_argument("--out", type=Path, default=Path("bench"), help="directory for the members, CSV and PNG")
    p.add_argument("--preset", choices=list(PRESETS), default="demo")
    p.add_argument("--config", action="append", default=[], type=Path, metavar="FILE", help="stage files over the preset")
    p.add_argument("--dt-factors", type=float, nargs="+", default=[1.0, 0.5, 0.25],
                   help="time steps as fractions of the default (the smallest is the reference)")
    p.add_argument("--counts", type=int, nargs="+", default=None, help="particle counts (default: the scene's and twice it)")
    p.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    p.add_argument("--jobs", type=int, default=1, help="members at the same time (1 for clean timings)")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("report", help="one self-contained HTML page for a run or sweep directory")
    p.add_argument("dir", type=Path, nargs="?", help="run directory or sweep directory")
    p.add_argument("--run", type=Path, default=None, help="the same, as the other commands take it")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser("moisture", help="print the moisture term a run's stages after the drop use")
    p.add_argument("test", nargs="?", default="lwd", choices=sorted(CHAINS))
    _config_args(p)
    p.set_defaults(func=cmd_moisture)

    p = sub.add_parser("plugin", help="plugin tools")
    p.add_argument("action", choices=["path"], help="path: build if needed, print the library path")
    p.set_defaults(func=cmd_plugin)

    p = sub.add_parser("params", help="list every configuration key with its default, units and PFC name")
    p.add_argument("test", nargs="?", default="lwd", choices=sorted(CHAINS))
    p.add_argument("--markdown", action="store_true", help="as docs/parameters.md's Markdown table (the defaults)")
    p.add_argument("--preset", choices=list(PRESETS), default="paper", help="show this preset's values")
    p.set_defaults(func=cmd_params)
    return ap


def main(argv: list[str] | None = None) -> int:
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, signal.default_int_handler)   # kill: as Ctrl-C (exit 130)
        # Ctrl-C and kill -INT too when started from a shell's background job, which inherits
        # SIGINT ignored (Python then keeps ignoring it): the README promises both end the run
        signal.signal(signal.SIGINT, signal.default_int_handler)
    # a warning is the user's to read: what and what to do, not Python's file and line
    warnings.formatwarning = lambda message, category, *rest, **kw: f"granlab: warning: {message}\n"
    ap = parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:  # argparse: usage errors are configuration errors
        return 0 if exc.code == 0 else ConfigError.exit_code
    if getattr(args, "lmp", None):      # before anything asks which LAMMPS runs (engines.lammps.build)
        os.environ[lammps.LMP_ENV] = args.lmp
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print(lammps.INTERRUPTED, file=sys.stderr)
        return 130
    except BrokenPipeError:   # output piped into head, less, ...: not an error of the run
        sys.stderr.close()
        return 0
    except OSError as exc:
        # a run directory that became unwritable while granlab ran (disk full, remounted read-only)
        if exc.errno not in WRITE_ERRNOS or args.traceback or os.environ.get("GRANLAB_TRACEBACK"):
            raise
        print(f"granlab: error: {cannot_write(Path(exc.filename or '.').parent, exc)}", file=sys.stderr)
        return RunDirError.exit_code
    except GranlabError as exc:
        if args.traceback or os.environ.get("GRANLAB_TRACEBACK"):
            raise
        print(f"granlab: error: {exc}", file=sys.stderr)
        return exc.exit_code
