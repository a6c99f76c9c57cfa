"""What a chain will cost before it runs: the most simulated time its stages may take (every
phase to its cap), as wall time at the rate this machine last measured for such a stage, what it
takes if each stage needs the simulated time its last complete run of this size needed, and the
disk its restarts take; and the record those estimates draw on (one rate per engine, rank count
and dry or moist, one simulated time per stage, size and dry or moist, written as each stage
completes)."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

from granlab.chain.model import chain_timestep
from granlab.chain.registry import STAGES
from granlab.config.chain import ChainConfig
from granlab.engines.plugin import cache_root
from granlab.outputs.tables import simulated_s
from granlab.run.progress import clock
from granlab.rundir import read_json, write_json

RATES = "rates.json"
DURATIONS = "simulated_s"            # rates.json: each stage's simulated time at its last completion here
RESTART_BYTES_PER_PARTICLE = 400.0   # measured: 5.67 MB for the 14662-particle paper bed, 178 kB for 450


def rates_path() -> Path:
    """The record (GRANLAB_RATES: another file, e.g. for a test session, whose tiny scenes are not
    this machine's runs)."""
    return Path(os.environ.get("GRANLAB_RATES") or cache_root() / RATES)


def _wetness(cfg: ChainConfig) -> str:
    return "moist" if cfg.moisture.model != "none" else "dry"


def _kind(cfg: ChainConfig, ranks: int) -> str:
    return f"{cfg.numerics.engine}, {ranks} rank(s), {_wetness(cfg)}"


def rate_key(cfg: ChainConfig, ranks: int) -> str:
    """A rate's entry: engine, ranks, dry or moist and the particle count (a few hundred particles
    on 2 ranks run at a fraction of the paper bed's particle-steps per second)."""
    return f"{_kind(cfg, ranks)}, {cfg.mixture.count} particles"


def measured_rate(record: dict, cfg: ChainConfig, ranks: int) -> dict | None:
    """The recorded rate of this engine, ranks and moisture at the particle count nearest the
    scene's (as a ratio); an entry of before the counts were recorded only when there is no other."""
    kind, n = _kind(cfg, ranks), cfg.mixture.count
    sized = {int(k.rsplit(", ", 1)[1].split()[0]): v for k, v in record.items()
             if k.startswith(kind + ", ") and k.endswith(" particles")}
    if sized:
        return sized[min(sized, key=lambda count: abs(math.log(count / n)))]
    return record.get(kind)


def duration_key(cfg: ChainConfig, stage: str) -> str:
    return f"{stage}, {cfg.mixture.count} particles, {_wetness(cfg)}"


def record_rate(cfg: ChainConfig, ranks: int, man: dict) -> None:
    """After a stage: its particle-steps per second and its simulated time (the phases' own, to
    their ends at rest), kept for the next estimate on this machine."""
    events = man.get("events", [])
    if not events:
        return
    wall = man.get("wall_time_s") or 0.0
    path = rates_path()
    try:
        known = read_json(path) if path.exists() else {}
        known.setdefault(DURATIONS, {})[duration_key(cfg, man["stage"])] = simulated_s(events)
        # a resumed stage's wall time does not cover its steps, nor does the stage's dt count
        # them where phases ran at another (the DCP blows' pulse): its simulated time only
        uniform = man["timestep_s"] == chain_timestep(cfg).dt_s
        if wall > 0.0 and uniform and not (man.get("resumed_after_phases") or man.get("resumed_at_s")):
            steps = simulated_s(events) / man["timestep_s"]
            known[rate_key(cfg, ranks)] = {"particle_steps_per_s": events[-1]["atoms"] * steps / wall,
                                           "stage": man["stage"]}
        write_json(path, known)
    except (OSError, json.JSONDecodeError):
        pass   # an estimate's record: never a reason for a stage to fail


def before_run(cfg: ChainConfig, stages: list[str], dt: float, ranks: int) -> str:
    """One line: what the stages still to run may cost here."""
    if not stages:
        return ""
    seconds = sum(STAGES[s].most_s(cfg) for s in stages)
    steps = seconds / dt
    n = cfg.mixture.count
    disk = n * RESTART_BYTES_PER_PARTICLE * sum(STAGES[s].restarts_kept(cfg) for s in stages)
    path = rates_path()
    try:
        record = read_json(path) if path.exists() else {}
    except (OSError, json.JSONDecodeError):
        record = {}
    known = measured_rate(record, cfg, ranks)
    if known:
        rate = known["particle_steps_per_s"]
        cost = (f"at most {clock(n * steps / rate)} at this machine's last measured rate "
                f"({rate / 1e6:.3g} M particle-steps/s, {known['stage']})")
        last = [record.get(DURATIONS, {}).get(duration_key(cfg, s)) for s in stages]
        if all(t is not None for t in last):
            cost += (f"; about {clock(n * sum(last) / dt / rate)} if each takes the simulated time of its last "
                     f"complete run here ({', '.join(f'{s} {t:.3g} s' for s, t in zip(stages, last))})")
    else:
        cost = "no rate measured on this machine yet for such a stage (the first stage measures one)"
    return (f"{', '.join(stages)}: {n} particles, dt {dt:.4g} s, at most {seconds:.3g} s simulated "
            f"({steps / 1e6:.3g} M steps; phases end earlier once at rest): {cost}; "
            f"restarts about {disk / 1e6:.0f} MB")
