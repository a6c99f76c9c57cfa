"""What a chain will cost before it runs: the most simulated time its stages may take (every
phase to its cap), as wall time at the rate this machine last measured for such a stage, and the
disk its restarts take; and the record of measured rates that estimate draws on (one entry per
engine, rank count and dry or moist, written as each stage completes)."""

from __future__ import annotations

import json
from pathlib import Path

from granlab.chain.registry import STAGES
from granlab.config.chain import ChainConfig
from granlab.outputs.tables import simulated_s
from granlab.engines.plugin import cache_root
from granlab.run.progress import clock
from granlab.rundir import read_json, write_json

RATES = "rates.json"
RESTART_BYTES_PER_PARTICLE = 400.0   # measured: 5.67 MB for the 14662-particle paper bed, 178 kB for 450


def rates_path() -> Path:
    return cache_root() / RATES


def rate_key(cfg: ChainConfig, ranks: int) -> str:
    return f"{cfg.numerics.engine}, {ranks} rank(s), {'moist' if cfg.moisture.model != 'none' else 'dry'}"


def record_rate(cfg: ChainConfig, ranks: int, man: dict) -> None:
    """After a stage: its particle-steps per second, kept for the next estimate on this machine."""
    events = man.get("events", [])
    wall = man.get("wall_time_s") or 0.0
    if not events or wall <= 0.0 or man.get("resumed_after_phases") or man.get("resumed_at_s"):
        return   # a resumed stage's wall time does not cover its steps
    steps = simulated_s(events) / man["timestep_s"]
    rate = events[-1]["atoms"] * steps / wall
    path = rates_path()
    try:
        known = read_json(path) if path.exists() else {}
        known[rate_key(cfg, ranks)] = {"particle_steps_per_s": rate, "stage": man["stage"]}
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
        known = read_json(path).get(rate_key(cfg, ranks)) if path.exists() else None
    except (OSError, json.JSONDecodeError):
        known = None
    if known:
        wall = n * steps / known["particle_steps_per_s"]
        cost = (f"at most {clock(wall)} at this machine's last measured rate "
                f"({known['particle_steps_per_s'] / 1e6:.3g} M particle-steps/s, {known['stage']})")
    else:
        cost = "no rate measured on this machine yet for such a stage (the first stage measures one)"
    return (f"{', '.join(stages)}: {n} particles, dt {dt:.4g} s, at most {seconds:.3g} s simulated "
            f"({steps / 1e6:.3g} M steps; phases end earlier once at rest): {cost}; "
            f"restarts about {disk / 1e6:.0f} MB")
