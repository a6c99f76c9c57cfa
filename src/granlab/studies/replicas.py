"""Replicas of a run: copies of one bed disturbed by a round-off-sized move of every particle
(the chaos floor), or the whole chain on other seeds; the mean and s.d. of every result over
them. A difference between two runs is only a result when it is beyond this spread (report
9.5.1 compares two codes on single runs)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from granlab.engines import lammps
from granlab.chain.registry import CHAINS
from granlab.config.chain import ChainConfig, as_dict, merge, with_overrides
from granlab.errors import ConfigError
from granlab.run.progress import say
from granlab.rundir import link_stage, read_json, write_json
from granlab.run.manifest import CONFIG_FILE, started_from
from granlab.run.runs import REPLICAS_FILE, record_config, run_chain, write_run_outputs

MODES = ("disturb", "seeds")
# what is not a result: the run's bookkeeping in summary.json
NOT_RESULTS = ("stages", "seed", "granlab_version", "lammps_version", "engine", "test", "replicas")


@dataclasses.dataclass(frozen=True)
class Replicas:
    """N copies of a run: the run itself and N - 1 others (replica.stage's bed disturbed, or
    numerics.seed + k)."""

    count: int
    mode: str = "disturb"
    stage: str = ""              # the disturbed stage; '' = the chain's load stage
    amplitude_m: float = 1e-9

    def check(self, test: str) -> "Replicas":
        if self.count < 1:
            raise ConfigError(f"--replicas {self.count}: give at least 1 (the run itself)")
        if self.mode not in MODES:
            raise ConfigError(f"--replica-mode {self.mode!r}: choose one of {', '.join(MODES)}")
        stage = self.stage or f"{test}-load"
        if stage not in CHAINS[test][1:]:
            raise ConfigError(f"--replicas-from {stage!r}: choose a stage of the {test.upper()} chain after its "
                              f"drop ({', '.join(CHAINS[test][1:])}); other drops are --replica-mode seeds")
        return dataclasses.replace(self, stage=stage)

    def directories(self, rundir: Path) -> list[Path]:
        return [rundir] + [rundir / "replicas" / f"r{k:02d}" for k in range(2, self.count + 1)]

    def config(self, cfg: ChainConfig, k: int) -> ChainConfig:
        """Replica k's configuration (k = 1: the run's own)."""
        if k == 1:
            return cfg
        change = ({"numerics": {"seed": cfg.numerics.seed + k - 1}} if self.mode == "seeds" else
                  {"replica": {"stage": self.stage, "amplitude_m": self.amplitude_m, "seed": k}})
        return with_overrides(cfg.test, merge(as_dict(cfg), change))[0]


def run_replicas(rundir: Path, cfg: ChainConfig, reps: Replicas, launch: lammps.Launch, preset: str | None,
                 progress=say, upto: str = "") -> dict:
    """Run (or resume) the replicas after the run itself, then write and return their statistics
    (``upto``: each copy's stages up to that one: the floor of the results made by then)."""
    reps = reps.check(cfg.test)
    configs = [reps.config(cfg, k) for k in range(1, reps.count + 1)]   # every one checked first
    chain = CHAINS[cfg.test]
    shared = chain[:chain.index(reps.stage)] if reps.mode == "disturb" else []
    start = started_from(rundir)     # a variant (--from): its copies take the same stages as made
    if start and reps.count > 1 and not set(start["stages"]) <= set(shared):
        raise ConfigError(f"--replicas on a variant of {start['run']}/{start['stage']}: copies can only disturb a "
                          f"stage after {start['stage']} (--replica-mode disturb, --replicas-from "
                          f"{chain[chain.index(start['stage']) + 1]} or later)")
    for k, (where, rcfg) in enumerate(zip(reps.directories(rundir), configs), start=1):
        tell = (lambda msg, k=k: progress(f"replica {k}/{reps.count}: {msg}")) if reps.count > 1 else progress
        for name in shared if k > 1 else ():
            link_stage(rundir, where, name)
        if k > 1 and start and not (where / CONFIG_FILE).exists():
            record_config(where, rcfg, preset, start)
        run_chain(where, cfg.test, rcfg, launch, preset, progress=tell, upto=upto)
    stats = statistics(reps, [read_json(d / "summary.json") for d in reps.directories(rundir)])
    if reps.count > 1:
        write_json(rundir / REPLICAS_FILE, stats)
        write_run_outputs(rundir, cfg)     # summary.json with the replicas
    return stats


def flat_results(summary: dict, prefix: str = "") -> dict[str, float]:
    """Every number of a summary.json (nested keys dotted; lists and bookkeeping left out)."""
    out = {}
    for key, value in summary.items():
        if not prefix and key in NOT_RESULTS:
            continue
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flat_results(value, f"{name}."))
        elif isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
            out[name] = float(value)
    return out


def statistics(reps: Replicas, summaries: list[dict]) -> dict:
    """Per result: mean and sample s.d. over the replicas that have it, and each replica's value."""
    flats = [flat_results(s) for s in summaries]
    keys = list(dict.fromkeys(k for f in flats for k in f))
    results = {}
    for key in keys:
        values = [f[key] for f in flats if key in f]
        results[key] = {"mean": float(np.mean(values)), "sd": float(np.std(values, ddof=1)) if len(values) > 1 else 0.0,
                        "n": len(values), "values": values}
    how = (f"the bed {reps.stage} starts from, every particle moved by up to {reps.amplitude_m:g} m"
           if reps.mode == "disturb" else "the whole chain on seeds seed, seed + 1, ...")
    return {"count": reps.count, "mode": reps.mode, "stage": reps.stage if reps.mode == "disturb" else None,
            "amplitude_m": reps.amplitude_m if reps.mode == "disturb" else None, "how": how, "results": results}
