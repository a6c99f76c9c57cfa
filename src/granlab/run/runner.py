"""Running one stage: in a scratch directory beside the final one, its decks through the engine,
its outputs parsed and recorded, then swapped in whole; a killed run resumes from its last
completed phase or checkpoint, a failed one leaves the previous outputs and restarts intact
(report 4.2, 4.3; docs/design.md sections 3-4)."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path


from granlab import __version__
from granlab.outputs.tables import Event
from granlab.physics import analysis, settling
from granlab.engines import lammps
from granlab.engines.engine import ENGINES
from granlab.outputs import tables as outputs, viewing
from granlab.run import progress
from granlab.run.provenance import made_by
from granlab.config.chain import ChainConfig
from granlab.errors import InstabilityError, LammpsRunError, StageOrderError, without_source
from granlab.rundir import atomic_write_text, diff_keys, hold_run, read_json, sha256_file, write_json
from granlab.chain.deck import next_deck, phases_run, prepare
from granlab.chain.model import DECK, FINAL_RESTART, Scene, Stage
from granlab.chain.registry import STAGES
from granlab.run.manifest import (check_parent, inherited, manifest, recorded_inputs, stage_inputs, stage_scene,
                                  started_from)
from granlab.outputs.snapshot import draw


@dataclass(frozen=True)
class StageResult:
    name: str
    stage_dir: Path
    manifest: dict
    skipped: bool = False


def stage_results(stage: Stage, cfg: ChainConfig, events: list[Event], history) -> dict:
    """The stage's key numbers, from the deck's own events and its history. A phase that ended
    by its cap is named (``ended_by_cap``) and warned of: what follows it was not at rest."""
    last = events[-1]
    capped = settling.capped_phases(events)
    res = {"surface_m": last["surface_m"], "solid_fraction": last["solid_fraction"],
           "end_reasons": [e["reason"] for e in events], "t_end_s": last["t_end_s"],
           "at_rest": not capped, "ended_by_cap": [e["tag"] for e in capped]}
    for e in capped:
        warnings.warn(f"{stage.name}: phase {e['tag']} ended by its cap at t = {e['t_end_s']:.4g} s before the "
                      f"report's settling conditions held over the last {window_span(stage, cfg):g} s"
                      f"{settling.describe_rates(e.get('rates'))}; what follows it is not at rest: raise "
                      f"{settling.cap_key(stage.name, e['tag'], cfg.compaction().section)}")
    return dict(res, **stage.results(cfg, events, history))


def window_span(stage: Stage, cfg: ChainConfig) -> float:
    """The span of the settling window a stage's phases were judged over: a load stage's rests
    take their own section's rest_window_s (load, blows) when set."""
    return getattr(getattr(cfg, stage.sections[-1]), "rest_window_s", 0.0) or cfg.settle.window_s


def run_stage(rundir: Path, name: str, cfg: ChainConfig, launch: lammps.Launch, extend_s: float = 0.0,
              on_start=None) -> StageResult:
    """Run one stage into its directory; the warnings it raised are kept in its manifest (status,
    report) and shown as usual. ``on_start()`` is called once the stage's inputs are checked and
    its decks render, before anything is written into the run directory."""
    caught: list = []
    try:
        with warnings.catch_warnings(record=True) as caught, contextlib.ExitStack() as held:
            warnings.simplefilter("always")
            return _run_stage(rundir, name, cfg, launch, extend_s, caught, held, on_start)
    finally:   # outside the catch: shown as usual
        for w in caught:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def _run_stage(rundir: Path, name: str, cfg: ChainConfig, launch: lammps.Launch, extend_s: float,
               caught: list, held: contextlib.ExitStack, on_start=None) -> StageResult:
    stage = STAGES[name]
    parent = check_parent(rundir, stage, cfg)
    scene = stage_scene(stage, cfg, rundir)
    final_dir = rundir / name
    own = manifest(final_dir)
    if extend_s:
        if own is None or own.get("status") != "complete":
            raise StageOrderError(f"--extend: stage {name} is not complete in {rundir}; run it first")
        changed = diff_keys(recorded_inputs(own), stage_inputs(cfg, stage))
        if changed:
            raise StageOrderError(f"--extend: stage {name} was made with different parameters: "
                                  f"{'; '.join(changed[:5])}")
    # every number renders (a non-finite one is refused) before a write; the fresh deck names the code
    code = made_by(cfg.numerics.engine, prepare(stage, scene, parent))
    rundir.mkdir(parents=True, exist_ok=True)
    held.enter_context(hold_run(rundir, name))   # until the stage ends: no second process in this run
    if on_start:
        on_start()
    inputs = stage_inputs(cfg, stage)
    resumed = None if extend_s else resume_point(rundir, stage, scene, parent, inputs, code)
    for stale in rundir.glob(f".{name}.*"):  # scratch left by a killed run of this stage
        if resumed is None or stale != resumed.work:
            shutil.rmtree(stale, ignore_errors=True)
    resumed = resumed or ResumePoint(Path(tempfile.mkdtemp(dir=rundir, prefix=f".{name}.")), 0, 0.0, None)
    work, done, spent = resumed.work, resumed.done, resumed.spent_s
    try:
        if extend_s:
            shutil.copytree(final_dir, work, dirs_exist_ok=True)
        started = time.time()
        status = {"stage": name, "status": "running", "started": started, "pid": os.getpid(),
                  "launch": ENGINES[cfg.numerics.engine].launched(launch),
                  "inputs": inputs, "parent_final_restart_sha256": parent.get("final_restart_sha256"), **code,
                  "extend": bool(extend_s), "wall_before_s": spent, "resumed_after_phases": done,
                  "resumed_at_s": resumed.checkpoint["t_s"] if resumed.checkpoint else None}
        write_json(work / "stage.json", dict(own or {}, **status))
        run_decks(stage, scene, parent, work, launch, extend_s, own, done, resumed.checkpoint)
        wall = time.time() - started + spent
        history = outputs.parse_history(work, stage.test)
        bad = analysis.check_finite(history)
        if bad:
            raise InstabilityError(f"stage {name}: {bad} became NaN or infinite near t = "
                                   f"{history['time_s'].iloc[-1]:.6g} s; lower numerics.timestep_s")
        outputs.write_history_csv(work, history)
        if cfg.output.dump_interval_s:
            viewing.write_body_meshes(work, stage.test, cfg.container.radius_m, history)
        if cfg.output.snapshot:
            picture(work, rundir / stage.parent if stage.parent else None, cfg, name)
        events = outputs.parse_events(work)
        results = stage_results(stage, cfg, events, history)
        if results.get("unstable"):
            raise InstabilityError(f"stage {name}: {results['unstable']}")
        man = {
            "stage": name, "status": "complete", "parent": stage.parent,
            "parent_final_restart_sha256": parent.get("final_restart_sha256"),
            "inputs": stage_inputs(cfg, stage),
            "final_restart_sha256": sha256_file(work / FINAL_RESTART),
            "granlab_version": __version__, **code, "lammps_version": lammps.lammps_version(),
            "engine": ENGINES[cfg.numerics.engine].version(),
            "seed": cfg.numerics.seed, "timestep_s": scene.dt, "timestep_source": scene.timestep.source,
            **({"pulse_timestep_s": stage.pulse_timestep(cfg).dt_s} if stage.pulse_timestep else {}),
            "rayleigh_time_s": scene.timestep.rayleigh_s, "contact_time_s": scene.timestep.contact_time_s,
            "launch": ENGINES[cfg.numerics.engine].launched(launch), "events": events, "contact_law": scene.law_used,
            "container_walls": cfg.container.walls,
            "wall_time_s": wall + ((own or {}).get("wall_time_s", 0.0) if extend_s else 0.0),
            "extensions_s": ((own or {}).get("extensions_s", []) + [extend_s]) if extend_s else [],
            "resumed_after_phases": done,
            "resumed_at_s": status["resumed_at_s"],
            "warnings": sorted({str(w.message) for w in caught}),
            **variant_record(rundir, stage),
            "results": results,
        }
        write_json(work / "stage.json", man)
        _swap_in(work, final_dir)
    except (LammpsRunError, InstabilityError) as exc:
        # keep what LAMMPS wrote for the user, beside (not over) the last good stage directory
        failed = rundir / f"{name}.failed"
        shutil.rmtree(failed, ignore_errors=True)
        work.rename(failed)
        if isinstance(exc, InstabilityError):
            raise InstabilityError(f"{exc} (outputs kept in {failed})") from None
        cause = unstable_cause(exc.error_line, scene.dt, stage.timestep_key)
        if cause:
            raise InstabilityError(f"stage {name}: {cause} (the log is in {failed / 'log.lammps'})") from None
        raise LammpsRunError(name, exc.error_line, str(failed / "log.lammps"), engine=exc.engine) from None
    except Exception:
        shutil.rmtree(work, ignore_errors=True)
        raise
    # KeyboardInterrupt / SystemExit: the scratch directory stays, with its checkpoints, and the
    # same command resumes it
    return StageResult(name, final_dir, man)


def run_decks(stage: Stage, scene: Scene, parent: dict, work: Path, launch: lammps.Launch, extend_s: float,
              own: dict | None, done: int, checkpoint: dict | None) -> None:
    """The stage's deck in its scratch directory; for a stage that decides as it goes
    (Stage.more_phases), the next decks after it, each continuing from the last phase's restart,
    until the stage asks for no more phases (and has run its closing ones, Stage.closing)."""
    cfg = scene.cfg
    if stage.more_phases is None or extend_s:
        run_one_deck(stage, scene, work, launch, prepare(stage, scene, parent, extend_s, own, resume=done,
                                                          checkpoint=checkpoint))
        return
    phases = stage.phases(scene, parent)
    ran = False
    events, history = own_results(work, stage) if done else ([], None)
    while True:
        upto, closing_after = next_deck(stage, cfg, phases, events, history)
        if upto <= done:
            if not ran:
                # killed after its last phase's restart: that is the final state (a final
                # restart there may be an earlier deck's)
                last = phases_run(stage, cfg, phases, events)[done - 1].restarts[0]
                tmp = work / (FINAL_RESTART + ".tmp")
                shutil.copyfile(work / last, tmp)
                tmp.replace(work / FINAL_RESTART)
            return
        run_one_deck(stage, scene, work, launch, prepare(stage, scene, parent, extend_s, own, resume=done,
                                                          checkpoint=checkpoint, upto=upto,
                                                          closing_after=closing_after))
        ran, checkpoint = True, None
        events, history = own_results(work, stage)
        done = len(events)


def run_one_deck(stage: Stage, scene: Scene, work: Path, launch: lammps.Launch, files: dict[str, str]) -> None:
    for fname, text in files.items():
        atomic_write_text(work / fname, text)
    with progress.watch(stage.name, work):
        ENGINES[scene.cfg.numerics.engine].run_stage_deck(stage.name, work, DECK, launch)


def own_results(work: Path, stage: Stage) -> tuple[list[dict], object]:
    """The completed phases' events and the history so far, in the stage's scratch directory."""
    return outputs.parse_events(work), outputs.parse_history(work, stage.test)


@dataclass(frozen=True)
class ResumePoint:
    work: Path               # the killed run's scratch directory
    done: int                # phases (impacts, blows) it completed, with their restarts
    spent_s: float           # wall time it had spent up to the state resumed from
    checkpoint: dict | None  # a checkpoint inside phase done + 1, if it wrote one


def picture(work: Path, parent_dir: Path | None, cfg: ChainConfig, name: str) -> None:
    """snapshot.png of the stage's bed; a failure to draw is a warning, not a failed stage."""
    try:
        draw(work, parent_dir, cfg.container.radius_m, f"{name}: cut through the cylinder's axis")
    except Exception as exc:  # noqa: BLE001 - matplotlib or a missing dump: the results stand
        warnings.warn(f"{name}: no snapshot.png ({exc})")


def variant_record(rundir: Path, stage: Stage) -> dict:
    """A stage whose parent was taken from another run (--from): where from, and what differs."""
    if stage.parent is None or not inherited(rundir, stage.parent):
        return {}
    start = started_from(rundir)
    return {"started_from": f"{start['run']}/{start['stage']}", "changed_from_parent": start["changes"]}


def resume_point(rundir: Path, stage: Stage, scene: Scene, parent: dict, inputs: dict,
                 code: dict) -> ResumePoint | None:
    """A killed run of this stage that can continue from its last completed phase or checkpoint.

    Only a run with the same inputs and parent restart qualifies; its events and history are
    cut back to the end of the last completed phase (whatever came after is recomputed). One made
    under another deck (``code``: run.provenance.made_by) is refused, not continued or removed."""
    phases = stage.phases(scene, parent)
    for work in sorted(rundir.glob(f".{stage.name}.*")):
        rec = read_json(work / "stage.json") if (work / "stage.json").exists() else {}
        if (rec.get("status") != "running" or rec.get("extend") or recorded_inputs(rec) != inputs
                or rec.get("parent_final_restart_sha256") != parent.get("final_restart_sha256")):
            continue
        refuse_another_deck(stage.name, work, rec, code)
        events = (work / "events.jsonl").read_text().splitlines() if (work / "events.jsonl").exists() else []
        parsed = outputs.complete_events(events)
        run = phases_run(stage, scene.cfg, phases, parsed)
        done = 0
        for phase, _ in zip(run, parsed):
            # a phase that evaluates variables once (the cone's release height) is not resumed past
            if phase.defines or not (work / phase.restarts[0]).exists():
                break
            done += 1
        ck = read_json(work / "checkpoint.json") if (work / "checkpoint.json").exists() else None
        if ck:
            ck["restart"] = f"checkpoint_{ck['step']}.restart"  # as the deck names it
        if not (ck and done < len(run) and ck["phase"] == run[done].index and ck["tag"] == run[done].tag
                and (work / ck["restart"]).exists()):
            ck = None
        if done == 0 and ck is None:
            continue
        t_end = ck["t_s"] if ck else json.loads(events[done - 1])["t_end_s"]
        atomic_write_text(work / "events.jsonl", "".join(e + "\n" for e in events[:done]))
        cut_history(work / "history.txt", t_end)
        restart = work / (ck["restart"] if ck else run[done - 1].restarts[0])
        spent = rec.get("wall_before_s", 0.0) + max(0.0, restart.stat().st_mtime - rec.get("started", 0.0))
        return ResumePoint(work, done, spent, ck)
    return None


def refuse_another_deck(name: str, work: Path, rec: dict, code: dict) -> None:
    """A stage interrupted under one deck is not continued under another: its restarts hold that
    deck's state, and its result would belong to neither code. A record made before decks were
    hashed (no deck_sha256) resumes as before."""
    made = rec.get("deck_sha256")
    if made is None or made == code["deck_sha256"]:
        return
    raise StageOrderError(
        f"stage {name}: its interrupted run in {work} was made by another deck (commit "
        f"{rec.get('commit') or 'unknown'}, deck {made[:12]}) than this code renders (commit "
        f"{code['commit'] or 'unknown'}, deck {code['deck_sha256'][:12]}); resume it with the code it was "
        f"made by (git checkout {(rec.get('commit') or '').removesuffix('+changes') or 'that commit'}), or "
        f"remove {work} to run the stage again from its start")


def cut_history(path: Path, t_end: float) -> None:
    """Keep the title and the complete history rows up to t_end (the rest is recomputed)."""
    lines = path.read_text().splitlines()
    width = len(lines[0].lstrip("# ").split()) if lines else 0
    keep = [ln for ln in lines if ln.startswith("#") or
            (len(ln.split()) == width and float(ln.split()[1]) <= t_end + 1e-12)]
    atomic_write_text(path, "\n".join(keep) + "\n")


def unstable_cause(error_line: str, dt: float, key: str = "numerics.timestep_s") -> str | None:
    """The DESIGN 5 instabilities LAMMPS stops on (an overlap guard, particles lost from the box),
    with the key that lowers this stage's time step ``dt``."""
    what = without_source(error_line.split("ERROR:", 1)[-1].strip())
    remedy = f"lower the time step: {key} below the {dt:.4g} s this stage used" + (
        ", or a smaller numerics.rayleigh_fraction or numerics.max_timestep_s" if key.startswith("numerics.") else "")
    if "unstable:" in error_line:
        return f"{what.removesuffix('; lower the time step')}; {remedy}"
    if "halt condition for fix-id leak" in error_line:
        return f"particles left the container through its wall or base ({what}); {remedy}"
    if "Lost atoms" in error_line:
        return f"particles left the container ({what}); {remedy}"
    return None


def _swap_in(work: Path, final_dir: Path) -> None:
    """Replace final_dir by work; the old directory is removed only after the new one is in place."""
    old = None
    if final_dir.exists():
        old = final_dir.with_name(f".{final_dir.name}.old")
        shutil.rmtree(old, ignore_errors=True)
        final_dir.rename(old)
    work.rename(final_dir)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
