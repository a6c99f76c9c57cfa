"""A run directory holds one chain (LWD or DCP): its configuration, the stage directories,
summary.json and history.h5. Later stage commands on the same directory reuse the recorded
configuration."""

from __future__ import annotations

import warnings
from pathlib import Path

from granlab import __version__
from granlab.engines import lammps
from granlab.engines.engine import ENGINES
from granlab.run import estimate
from granlab.outputs import tables as outputs
from granlab.run.progress import say
from granlab.chain.registry import CHAINS, STAGES, SUMMARIES
from granlab.config.chain import ChainConfig, as_dict, load_config, with_overrides
from granlab.errors import ConfigError, StageOrderError
from granlab.config.migrations import CONFIG_FORMAT, config_as_made
from granlab.rundir import diff_keys, link_stage, read_json, write_json
from granlab.run.runner import StageResult, run_stage
from granlab.chain.model import chain_timestep
from granlab.run.status import stage_status
from granlab.run.manifest import CONFIG_FILE, complete_with, manifest, started_from

REPLICAS_FILE = "replicas.json"   # granlab run --replicas: the replicas' results, mean and s.d. (studies/replicas.py)


def resolve_config(rundir: Path, test: str, preset: str | None, files: tuple[Path, ...],
                   sets: tuple[str, ...]) -> ChainConfig:
    """The run's configuration: recorded in the run directory, or built from preset/files/sets.

    A directory that already has a configuration takes --config/--set on top of it; a different
    --preset, or a stage of the other test, is refused (use a new --run directory).
    """
    path = rundir / CONFIG_FILE
    if path.exists():
        rec = read_json(path)
        made = rec.get("test", "lwd")
        if made != test:
            raise ConfigError(f"{rundir} holds a {made.upper()} chain; run {test.upper()} stages in a new "
                              "--run directory")
        if preset is not None and preset != rec["preset"]:
            raise ConfigError(f"--preset {preset}: {rundir} was made with preset {rec['preset']}; "
                              "use a new --run directory")
        return with_overrides(test, config_as_made(rec["data"], rec.get("format", 1)), files, sets)[0]
    return load_config(test, preset or "demo", files, sets)[0]


def record_config(rundir: Path, cfg: ChainConfig, preset: str | None, start: dict | None = None) -> None:
    """config.json: the test, preset and configuration, and (--from) where the chain starts."""
    path = rundir / CONFIG_FILE
    prev = read_json(path) if path.exists() else {}
    start = start or prev.get("from")
    write_json(path, {"test": cfg.test, "preset": prev.get("preset") or preset or "demo", "format": CONFIG_FORMAT,
                      "data": as_dict(cfg), **({"from": start} if start else {})})


def start_from(rundir: Path, source: Path, upto: str, test: str, files: tuple[Path, ...],
               sets: tuple[str, ...], preset: str | None) -> ChainConfig:
    """A variant on another run's bed: its complete stages up to ``upto`` taken (hard-linked) and
    the rest of the chain run with that run's configuration changed by ``files`` and ``sets``
    (the same seated bed loaded under another law, time step or moisture rule; report 9.5.1)."""
    chain = CHAINS[test]
    if upto not in chain[:-1]:
        raise ConfigError(f"--from {source}/{upto}: give one of the {test.upper()} chain's stages before its last "
                          f"({', '.join(chain[:-1])})")
    if not (source / CONFIG_FILE).exists():
        raise ConfigError(f"--from {source}/{upto}: {source} is not a granlab run directory (no config.json)")
    record = {"run": str(source.resolve()), "stage": upto, "stages": chain[:chain.index(upto) + 1]}
    made = started_from(rundir)
    if made is not None or (rundir / CONFIG_FILE).exists():
        if made is None or {k: made[k] for k in record} != record:
            raise ConfigError(f"--from {source}/{upto}: {rundir} was made "
                              + (f"from {made['run']}/{made['stage']}" if made else "as a chain of its own")
                              + "; use a new --run directory")
        return resolve_config(rundir, test, preset, files, sets)
    for name in record["stages"]:
        if stage_status(source, name).state != "complete":     # complete, its final restart unedited
            raise StageOrderError(f"--from {source}/{upto}: {name} is not complete (or was changed after it "
                                  f"completed) in {source}; finish it there first ('granlab status --run {source}')")
    cfg = resolve_config(source, test, preset, files, sets)
    record["changes"] = diff_keys(as_dict(resolve_config(source, test, None, (), ())), as_dict(cfg))
    for name in record["stages"]:
        link_stage(source, rundir, name)
    record_config(rundir, cfg, read_json(source / CONFIG_FILE)["preset"], record)
    taken = STAGES[chain[chain.index(upto) + 1]].sections
    if not any(change.split(".")[0] in taken for change in record["changes"]):
        warnings.warn(f"--from {source}/{upto}: the configuration after {upto} is that run's own; the variant "
                      "changes nothing its later stages take (a copy of them, not a variant)")
    return cfg


def stage(rundir: Path, name: str, cfg: ChainConfig, launch: lammps.Launch, preset: str | None,
          extend_s: float = 0.0) -> StageResult:
    # the configuration is recorded once the stage has checked its inputs and its decks render,
    # as its run starts: a refused change leaves the run directory as it was
    result = run_stage(rundir, name, cfg, launch, extend_s, on_start=lambda: record_config(rundir, cfg, preset))
    if not extend_s:
        estimate.record_rate(cfg, launch.np, result.manifest)
    write_run_outputs(rundir, cfg)
    return result


def run_chain(rundir: Path, chain: str, cfg: ChainConfig, launch: lammps.Launch, preset: str | None,
              progress=say, upto: str = "") -> list[StageResult]:
    """Run every stage of a chain (``upto``: its stages up to that one), skipping those already
    complete with the same inputs."""
    results = []
    names = CHAINS[chain][:CHAINS[chain].index(upto) + 1] if upto else CHAINS[chain]
    # a stage's completeness depends on its own manifest only: known before any stage runs
    done = {name: complete_with(rundir, cfg, name) for name in names}
    cost = estimate.before_run(cfg, [n for n, man in done.items() if not man], chain_timestep(cfg).dt_s, launch.np)
    if cost:
        progress(cost)
    for name, man in done.items():
        if man:
            progress(f"{name}: complete, skipped")
            results.append(StageResult(name, rundir / name, man, skipped=True))
            continue
        progress(f"{name}: running ({ENGINES[cfg.numerics.engine].launched(launch)})")
        res = stage(rundir, name, cfg, launch, preset)
        progress(f"{name}: done in {res.manifest['wall_time_s']:.1f} s, ended by "
                 f"{', '.join(sorted(set(res.manifest['results']['end_reasons'])))}")
        results.append(res)
    if all(r.skipped for r in results):
        write_run_outputs(rundir, cfg)   # a run killed after its last stage, before summary.json
    return results


def complete_manifests(rundir: Path, test: str) -> dict[str, dict]:
    mans = {n: manifest(rundir / n) for n in CHAINS[test]}
    return {n: m for n, m in mans.items() if m and m.get("status") == "complete"}


def summary(rundir: Path, cfg: ChainConfig) -> dict:
    """summary.json: the run's key numbers so far (report Tables 13 and 14 quantities)."""
    out: dict = {"test": cfg.test, "granlab_version": __version__, "lammps_version": lammps.lammps_version(),
                 "engine": ENGINES[cfg.numerics.engine].version(), "seed": cfg.numerics.seed, "stages": {}}
    mans = complete_manifests(rundir, cfg.test)
    for name, man in mans.items():
        out["stages"][name] = {"wall_time_s": man["wall_time_s"], "timestep_s": man["timestep_s"],
                               "end_reasons": man["results"]["end_reasons"],
                               "ended_by_cap": man["results"]["ended_by_cap"]}
    # every phase the results stand on came to rest (None: unknown, a stage made before the flag)
    flags = [m["results"]["at_rest"] for m in mans.values()]
    out["at_rest"] = None if None in flags else all(flags)
    out.update(SUMMARIES[cfg.test]({n: m["results"] for n, m in mans.items()}, cfg))
    if (rundir / REPLICAS_FILE).exists():
        out["replicas"] = read_json(rundir / REPLICAS_FILE)
    return out


def write_run_outputs(rundir: Path, cfg: ChainConfig) -> None:
    write_json(rundir / "summary.json", summary(rundir, cfg))
    histories = {n: outputs.parse_history(rundir / n, cfg.test) for n in complete_manifests(rundir, cfg.test)}
    attrs = {"config": as_dict(cfg), "test": cfg.test, "granlab_version": __version__,
             "lammps_version": lammps.lammps_version(), "engine": ENGINES[cfg.numerics.engine].version(),
             "seed": cfg.numerics.seed}
    outputs.write_hdf5(rundir / "history.h5", histories, attrs)
