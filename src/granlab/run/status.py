"""Where a run stands: each stage complete, running, interrupted, failed or not started,
how far it got (impacts or blows, simulated time), the wall time spent, the key results so far
and the warnings LAMMPS raised. Read-only: it looks at the run directory's files."""

from __future__ import annotations

import json
import os
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path

from granlab.engines import lammps
from granlab.chain.model import FINAL_RESTART
from granlab.chain.registry import CHAINS
from granlab.errors import ConfigError, OutputError
from granlab.outputs.tables import last_time, parse_history, phase_ends, simulated_s
from granlab.physics import analysis
from granlab.rundir import read_json, sha256_file
from granlab.run.manifest import manifest, started_from


COMPLETE, INCOMPLETE, FAILED = 0, 8, 9   # exit codes of 'granlab status'


@dataclass
class StageStatus:
    name: str
    state: str                     # complete | running | interrupted | failed | changed | not started
    phases_done: int = 0
    simulated_s: float | None = None   # the time reached
    wall_s: float | None = None
    detail: str = ""
    warnings: list[str] = field(default_factory=list)
    ends: str = ""                 # each completed phase and how it ended
    own_s: float | None = None     # a complete stage's own simulated time (its phases' durations)
    commit: str | None = None      # the granlab commit that made it (run.provenance); None: unknown
    pulses: str = ""               # an LWD load's pulses so far: each peak and set


def alive(pid: int | None) -> bool:
    if not pid:
        return False
    try:
        os.kill(pid, 0)
    except (ProcessLookupError, PermissionError):
        return False
    return True


def lammps_warnings(stage_dir: Path, most: int = 3) -> list[str]:
    log = stage_dir / "log.lammps"
    if not log.exists():
        return []
    seen: list[str] = []
    for line in log.read_text(errors="replace").splitlines():
        if line.startswith("WARNING") and line not in seen:
            seen.append(line.strip())
    return seen[:most] + ([f"... {len(seen) - most} more"] if len(seen) > most else [])


def pulse_line(stage_dir: Path, events: list[dict], peaks: list[float] | None = None) -> str:
    """An LWD load's pulses so far, each peak deflection during loading and the set it left (um):
    whether the plate is seating (set below peak) or still being pushed into the bed. A complete
    stage gives its recorded peaks; a running one's come from its history so far."""
    if not events:
        return ""
    if peaks is None:
        try:
            history = parse_history(stage_dir, "lwd")
        except (OutputError, OSError, ValueError):
            return ""
        peaks = analysis.pulse_peak_deflections_um(history, [e["phase"] for e in events])
    sets = analysis.pulse_sets_um(events)
    return "pulses (peak / set, um): " + ", ".join(f"{p:.0f}/{s:.0f}" for p, s in zip(peaks, sets))


def stage_status(rundir: Path, name: str) -> StageStatus:
    final = rundir / name
    man = manifest(final)
    scratch = sorted(rundir.glob(f".{name}.*"))
    if scratch:   # a stage running now, or killed
        work = scratch[-1]
        rec = read_json(work / "stage.json") if (work / "stage.json").exists() else {}
        events = (work / "events.jsonl").read_text().splitlines() if (work / "events.jsonl").exists() else []
        ck = read_json(work / "checkpoint.json") if (work / "checkpoint.json").exists() else None
        log = work / "log.lammps"
        if "pid" in rec:
            state = "running" if alive(rec["pid"]) else "interrupted"
        else:   # made before granlab recorded the process: a log written in the last 2 minutes
            state = "running" if log.exists() and time.time() - log.stat().st_mtime < 120.0 else "interrupted"
        detail = f"checkpoint at {ck['t_s']:.4g} s" if ck else ""
        if state == "interrupted":
            detail = (detail + "; " if detail else "") + "run the same command again to resume"
        done = [json.loads(e) for e in events if e.strip()]
        return StageStatus(name, state, len(events), last_time(work), None, detail, lammps_warnings(work),
                           phase_ends(done), commit=rec.get("commit"),
                           pulses=pulse_line(work, done) if name == "lwd-load" else "")
    failed = rundir / f"{name}.failed"
    if failed.exists() and not man:
        log = failed / "log.lammps"
        line = lammps.error_line(log.read_text(errors="replace")) if log.exists() else ""
        return StageStatus(name, "failed", 0, last_time(failed), None, line or "see its log",
                           lammps_warnings(failed))
    if man and man.get("status") == "complete":
        restart = final / FINAL_RESTART
        if not restart.exists() or sha256_file(restart) != man.get("final_restart_sha256"):
            return StageStatus(name, "changed", len(man.get("events", [])), None, man.get("wall_time_s"),
                               f"{restart} is missing or was changed after the stage completed: its results "
                               f"and the next stage's do not stand; run 'granlab stage {name} --run {rundir}'")
        res = man["results"]
        detail = ", ".join(f"{k} {res[k]:.4g}" for k in ("solid_fraction", "surface_m", "delta_um", "dpi_mm")
                           if isinstance(res.get(k), (int, float)))
        events = man["events"]
        own = simulated_s(events) if events else None
        return StageStatus(name, "complete", len(events), res.get("t_end_s"), man.get("wall_time_s"),
                           detail, man.get("warnings", []) + lammps_warnings(final), phase_ends(events), own,
                           man["commit"],
                           pulse_line(final, events, res.get("peak_deflections_um")) if name == "lwd-load" else "")
    return StageStatus(name, "not started")


def run_status(rundir: Path) -> tuple[str, list[StageStatus], dict]:
    """The run's test, its stages' status and its summary.json (empty if none yet)."""
    cfg = rundir / "config.json"
    if not cfg.exists():
        raise ConfigError(f"{rundir} is not a granlab run directory (no config.json); give the --run directory "
                          "of a 'granlab run' or 'granlab stage' command")
    test = read_json(cfg).get("test", "lwd")
    summary = read_json(rundir / "summary.json") if (rundir / "summary.json").exists() else {}
    return test, [stage_status(rundir, n) for n in CHAINS[test]], summary


def settled(stages: list[StageStatus]) -> bool:
    """Whether a run's results stand as they are: its stages complete from the first on and the
    rest not started (a run or copy made --upto a stage), none running, interrupted or failed."""
    states = [s.state for s in stages]
    done = next((k for k, st in enumerate(states) if st != "complete"), len(states))
    return done > 0 and all(st == "not started" for st in states[done:])


def exit_code(stages: list[StageStatus]) -> int:
    if any(s.state == "failed" for s in stages):
        return FAILED
    return COMPLETE if all(s.state == "complete" for s in stages) else INCOMPLETE


def report(rundir: Path) -> tuple[str, int]:
    test, stages, summary = run_status(rundir)
    lines = [f"{rundir}: {test.upper()} chain"]
    start = started_from(rundir)
    if start:
        lines.append(f"  from {start['run']}/{start['stage']}: {', '.join(start['stages'])} taken as that run made "
                     "them, the later stages run with this run's configuration")
    for s in stages:
        # (LIGGGHTS counts each deck's time from 0: its time reached is not the chain's)
        sim = ("" if s.simulated_s is None else f"at t = {s.simulated_s:.4g} s" if s.own_s is None
               else f"{s.own_s:.4g} s simulated" + (f" (to t = {s.simulated_s:.4g} s)"
                                                     if s.simulated_s >= s.own_s - 1e-9 else ""))
        wall = f"{s.wall_s:.0f} s wall" if s.wall_s is not None else ""
        parts = [p for p in (f"{s.phases_done} phases" if s.phases_done else "", sim, wall, s.detail) if p]
        lines.append(f"  {s.name:12s} {s.state:12s} {'; '.join(parts)}")
        if s.ends:
            lines.append(f"      phases: {s.ends}")
        if s.pulses:
            lines.append(f"      {s.pulses}")
        lines += [f"      {w}" for w in s.warnings]
    lines += code_lines(stages)
    keys = ("fill_height_m", "delta_um", "e_lwd_mpa", "initial_penetration_mm", "penetrations_mm", "dpi_mm")
    found = {k: summary[k] for k in keys if k in summary}
    if found:
        # a stage running again over a complete one: its old results are still in the summary
        again = [s.name for s in stages if s.state in ("running", "interrupted") and (rundir / s.name).is_dir()]
        changed = [s.name for s in stages if s.state == "changed"]
        label = ("results (they do not stand: " + ", ".join(changed) + " changed after completing)" if changed
                 else f"results from before {again[0]} was started again" if again else "results")
        lines.append(f"  {label}: " + json.dumps(found, default=float))
    copies = replica_status(rundir, test)
    done = [found] if found and settled(stages) else []
    for name, states in copies:
        own = copy_results(rundir / "replicas" / name, states, keys)
        done += [own] if own else []
        lines.append(f"  replica {name}: " + ", ".join(f"{s.name} {s.state}" for s in states)
                     + (f"; {', '.join(f'{k} {v:.4g}' for k, v in own.items())}" if own else ""))
        lines += [f"      {s.pulses}" for s in states if s.pulses]
    spread = summary.get("replicas", {}).get("results", {})
    shown = {k: f"{spread[k]['mean']:.4g} +- {spread[k]['sd']:.2g} (n {spread[k]['n']})" for k in keys if k in spread}
    if shown:
        lines.append("  over the replicas: " + ", ".join(f"{k} {v}" for k, v in shown.items()))
    elif copies and len(done) > 1:
        lines.append("  so far, over the run and its complete copies: " + spread_so_far(done))
    code = exit_code(stages + [s for _, states in copies for s in states])
    lines.append({COMPLETE: "complete", INCOMPLETE: "incomplete", FAILED: "failed"}[code])
    return "\n".join(lines), code


def code_lines(stages: list[StageStatus]) -> list[str]:
    """The commit the stages were made by: one line, or each stage's where they differ (a chain
    whose stages come from different code)."""
    made = {s.name: s.commit or "unknown" for s in stages if s.state not in ("not started", "failed")}
    if not made:
        return []
    if len(set(made.values())) == 1:
        return [f"  made by granlab commit {next(iter(made.values()))}"]
    return ["  made by different code: " + ", ".join(f"{n} commit {c}" for n, c in made.items())]


def copy_results(copy: Path, states: list[StageStatus], keys: tuple[str, ...]) -> dict[str, float]:
    """A settled replica's headline numbers (its summary.json); none while a stage is under way."""
    path = copy / "summary.json"
    if not path.exists() or not settled(states):
        return {}
    summary = read_json(path)
    return {k: float(summary[k]) for k in keys if isinstance(summary.get(k), (int, float))}


def spread_so_far(results: list[dict[str, float]]) -> str:
    """Mean and sample s.d. of each number the complete members share, before the last copy is in
    (the final ones: studies/replicas.py, in summary.json)."""
    shared = [k for k in results[0] if all(k in r for r in results)]
    return ", ".join(f"{k} {statistics.mean(v):.4g} +- {statistics.stdev(v):.2g} (n {len(v)})"
                     for k, v in ((k, [r[k] for r in results]) for k in shared))


def replica_status(rundir: Path, test: str) -> list[tuple[str, list[StageStatus]]]:
    """Each replica of the run (granlab run --replicas: DIR/replicas/rKK) and its stages' status."""
    return [(d.name, [stage_status(d, n) for n in CHAINS[test]])
            for d in sorted((rundir / "replicas").glob("r*")) if d.is_dir()]
