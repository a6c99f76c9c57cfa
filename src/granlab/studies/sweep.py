"""Parameter sweeps (report Table 5 and Chapter 8): a grid of stage-file overrides run as whole
chains, one dry drop shared per test and mixture, members in parallel worker processes,
resumable, collected into one results table (CSV and HDF5) with an optional Chapter 8 fit.

A sweep file (TOML) says what to vary:

    test = "lwd"                       # lwd | dcp
    preset = "demo"                    # paper | demo
    config = ["my-material.toml"]      # optional stage files over the preset (paths relative to this file)
    [set]                              # overrides every member shares (section.key = value, SI units)
    "moisture.model" = "hybrid"
    [grid]                             # every combination is one member
    "moisture.tau_kpa" = [27.5, 250.0]
    "moisture.friction_fines" = [0.2, 0.4]
    [[members]]                        # or (also) members listed one by one: each listed member
    "moisture.tau_kpa" = 250.0         # takes every grid combination
    [[members]]
    "moisture.tau_kpa" = 27.5
    shared = "lwd-plate"               # optional: variants on one bed (the chain up to this stage
                                       # made once with [set], each member's rest from it: --from)

Layout of the sweep directory: sweep.json (the members), drops/KEY/ (one dry drop per distinct
drop input; drops/base/ the variants' base run), members/NAME/ (a run directory each, with member.toml = its overrides and
sweep.log), results.csv, results.h5, fit.json and the plots.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pandas as pd

from granlab.chain.registry import CHAINS, STAGES
from granlab.config.chain import PRESETS, ChainConfig, load_config, merge, read_toml, stage_dir, stage_file, with_overrides
from granlab.errors import ConfigError, GranlabError
from granlab.physics.moisture import suction_of
from granlab.run.progress import say
from granlab.rundir import atomic_write_text, link_stage, read_json, write_json
from granlab.run.manifest import complete_with, stage_inputs
from granlab.run.status import alive, run_status
from granlab.physics.calibration import calibrate

SWEEP_KEYS = {"test", "preset", "config", "set", "grid", "members", "shared"}
BASE = "base"            # drops/base/: the chain up to `shared`, made once with [set] (variants)
OBSERVABLE = {"lwd": "delta_um", "dcp": "dpi_mm"}
MAX_MEMBERS = 1000


@dataclass(frozen=True)
class SweepSpec:
    test: str
    preset: str
    files: tuple[Path, ...]            # stage files over the preset, absolute
    common: dict[str, Any]             # dotted key -> value, every member
    grid: dict[str, tuple]             # dotted key -> its values
    source: Path
    listed: tuple[dict[str, Any], ...] = ({},)   # [[members]]: dotted key -> value, one per member
    shared: str = ""                   # variants: every member starts from this stage of one base run ('' = drop)

    @property
    def varied(self) -> list[str]:
        """The keys that differ between members: the listed members' keys, then the grid's."""
        return list(dict.fromkeys([k for m in self.listed for k in m] + list(self.grid)))


@dataclass(frozen=True)
class Member:
    name: str
    values: dict[str, Any]             # grid key -> this member's value
    cfg: ChainConfig
    overrides: dict                    # nested: common + values (member.toml)

    @property
    def drop_key(self) -> str:
        """Members with the same drop inputs share one dry drop."""
        drop = STAGES[CHAINS[self.cfg.test][0]]
        text = json.dumps(stage_inputs(self.cfg, drop), sort_keys=True, default=float)
        return hashlib.sha256(text.encode()).hexdigest()[:12]


def builtin_sweeps() -> list[str]:
    """The names of the sweep files shipped in stages/ (NAME.sweep.toml)."""
    return sorted(p.name.removesuffix(".sweep.toml") for p in stage_dir().glob("*.sweep.toml"))


def resolve_sweep_file(name: str | Path) -> Path:
    """A path, or the name of a built-in sweep file in stages/ (e.g. 'demo-lwd')."""
    path = Path(name)
    if path.is_file():    # (a sweep directory of the same name is not the file)
        return path
    builtin = stage_file(f"{path.stem.removesuffix('.sweep')}.sweep")
    if builtin.exists():
        return builtin
    raise ConfigError(f"{name}: no such sweep file (built-in ones: {', '.join(builtin_sweeps())})")


def load_sweep(path: Path) -> SweepSpec:
    """Read and validate a sweep file (every member's configuration is checked in members())."""
    data = read_toml(path)
    unknown = sorted(set(data) - SWEEP_KEYS)
    if unknown:
        raise ConfigError(f"{path}: unknown key(s) {', '.join(unknown)}; a sweep file has {', '.join(sorted(SWEEP_KEYS))}")
    test, preset = data.get("test"), data.get("preset", "demo")
    if test not in CHAINS:
        raise ConfigError(f"{path}: test = {test!r}; give test = \"lwd\" or \"dcp\"")
    if preset not in PRESETS:
        raise ConfigError(f"{path}: preset = {preset!r}; choose one of {', '.join(PRESETS)}")
    grid, listed = data.get("grid", {}), data.get("members", [{}])
    if not isinstance(grid, dict) or not isinstance(listed, list) or not all(isinstance(m, dict) for m in listed):
        raise ConfigError(f"{path}: [grid] must be a table of \"section.key\" = [values] and [[members]] "
                          f"tables of \"section.key\" = value")
    if not grid and listed == [{}]:
        raise ConfigError(f"{path}: no members: give a [grid] of \"section.key\" = [values] or [[members]] tables")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{path}: grid key {key!r} must be a non-empty list of values")
    common = data.get("set", {})
    if not isinstance(common, dict):
        raise ConfigError(f"{path}: [set] must be a table of \"section.key\" = value")
    for key in list(grid) + list(common) + [k for m in listed for k in m]:
        if len(key.split(".")) < 2:
            raise ConfigError(f"{path}: key {key!r}: write it as \"section.key\", e.g. \"moisture.tau_kpa\"")
    shared = data.get("shared", "")
    if shared and shared not in CHAINS[test][:-1]:
        raise ConfigError(f"{path}: shared = {shared!r}; give one of the {test.upper()} chain's stages before its "
                          f"last ({', '.join(CHAINS[test][:-1])}), or leave it out to share the dry drop")
    files = tuple((path.parent / f).resolve() for f in data.get("config", []))
    return SweepSpec(test, preset, files, dict(common), {k: tuple(v) for k, v in grid.items()}, path.resolve(),
                     tuple(dict(m) for m in listed), shared)


def nested(dotted: dict[str, Any]) -> dict:
    out: dict = {}
    for key, value in dotted.items():
        node: Any = value
        for part in reversed(key.split(".")):
            node = {part: node}
        out = merge(out, node)
    return out


def member_name(index: int, values: dict[str, Any]) -> str:
    parts = [f"{k.split('.')[-1]}-{v:g}" if isinstance(v, float) else f"{k.split('.')[-1]}-{v}" for k, v in values.items()]
    return f"m{index:03d}_" + "_".join(parts).replace("/", "-").replace(" ", "")


def members(spec: SweepSpec) -> list[Member]:
    """Every grid point of every listed member as a validated configuration (bad values are
    refused here, before any run)."""
    count = int(np.prod([len(v) for v in spec.grid.values()])) * len(spec.listed)
    if count > MAX_MEMBERS:
        raise ConfigError(f"{spec.source}: the sweep has {count} members; at most {MAX_MEMBERS}")
    _, base = load_config(spec.test, spec.preset, spec.files)
    out = []
    points = itertools.product(spec.listed, itertools.product(*spec.grid.values()))
    for i, (listed, combo) in enumerate(points):
        values = {**listed, **dict(zip(spec.grid, combo))}
        overrides = nested({**spec.common, **values})
        try:
            cfg, _ = with_overrides(spec.test, merge(base, overrides))
        except ConfigError as exc:
            raise ConfigError(f"{spec.source}: member {values}: {exc}") from None
        out.append(Member(member_name(i, values), values, cfg, overrides))
    return out


def toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return json.dumps(str(v))


def to_toml(tables: dict) -> str:
    """A two-level dict (section -> key -> value) as TOML."""
    lines = ["# member overrides written by granlab sweep (SI units, keys as in the stage files)"]
    for section, keys in tables.items():
        lines += [f"[{section}]"] + [f"{k} = {toml_value(v)}" for k, v in keys.items()]
    return "\n".join(lines) + "\n"


def chain_complete(rundir: Path, cfg: ChainConfig) -> bool:
    return all(complete_with(rundir, cfg, name) for name in CHAINS[cfg.test])


def running_elsewhere(rundir: Path) -> int | None:
    """pid of a live granlab process working in this run directory (a sweep killed with -9
    leaves its members running)."""
    for st in rundir.glob(".*/stage.json"):
        pid = read_json(st).get("pid")
        if pid != os.getpid() and alive(pid):
            return pid
    return None


def finished(futures):
    """Futures as they finish; waits in short slices so that Ctrl-C / kill reach the main thread
    (a wait without a timeout is not interrupted by signals on Linux)."""
    pending = set(futures)
    while pending:
        done, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
        yield from done


class Workers:
    """Child granlab processes, each in its own process group, stopped together on interrupt
    (one that was about to start does not start)."""

    def __init__(self) -> None:
        self.procs: set[subprocess.Popen] = set()
        self.lock = threading.Lock()
        self.stopping = False

    def run(self, args: list[str], log: Path) -> int:
        with open(log, "ab") as fh:
            with self.lock:
                if self.stopping:
                    return -signal.SIGTERM
                proc = subprocess.Popen([sys.executable, "-m", "granlab", *args], stdout=fh,
                                        stderr=subprocess.STDOUT, start_new_session=True)
                self.procs.add(proc)
            try:
                return proc.wait()
            finally:
                with self.lock:
                    self.procs.discard(proc)

    def stop(self) -> None:
        with self.lock:
            self.stopping = True
            procs = list(self.procs)
        for proc in procs:
            try:
                os.killpg(proc.pid, signal.SIGTERM)
            except ProcessLookupError:
                pass


@dataclass
class SweepRun:
    spec: SweepSpec
    out: Path
    jobs: int = 1
    np: int = 1
    progress: Any = say
    given: list[Member] | None = None    # members made by the caller (granlab bench) instead of the grid

    def member_args(self, verb: list[str], rundir: Path, m: Member) -> list[str]:
        args = [*verb, "--run", str(rundir), "--preset", self.spec.preset, "--np", str(self.np)]
        for f in (*self.spec.files, rundir / "member.toml"):
            args += ["--config", str(f)]
        return args

    def prepare(self, m: Member, rundir: Path) -> None:
        rundir.mkdir(parents=True, exist_ok=True)
        text = to_toml(m.overrides)
        if not (rundir / "member.toml").exists() or (rundir / "member.toml").read_text() != text:
            atomic_write_text(rundir / "member.toml", text)

    def drops(self, mems: list[Member], pool: ThreadPoolExecutor, workers: Workers) -> None:
        """Run each distinct shared part once (in parallel): a dry drop, or the variants' base run."""
        first = {}
        for m in mems:
            first.setdefault(self.shared_key(m), m)
        todo = {key: pool.submit(workers.run, self.drop_args(m), self.drop_dir(m) / "sweep.log")
                for key, m in first.items() if not self.drop_complete(m)}
        list(finished(todo.values()))
        for key, fut in todo.items():
            if fut.result() != 0:
                raise GranlabError(f"sweep: the shared drop {key} failed; see {self.out / 'drops' / key / 'sweep.log'}")
            self.progress(f"drop {key}: done")

    def shared_key(self, m: Member) -> str:
        """The shared part a member starts from: its dry drop's key, or the variants' base run."""
        return BASE if self.spec.shared else m.drop_key

    def base(self) -> Member:
        """The variants' base run: the chain up to ``shared`` with the sweep's [set] only."""
        _, preset = load_config(self.spec.test, self.spec.preset, self.spec.files)
        overrides = nested(self.spec.common)
        return Member(BASE, {}, with_overrides(self.spec.test, merge(preset, overrides))[0], overrides)

    def drop_complete(self, m: Member) -> bool:
        """Whether the member's shared part is complete: its dry drop, or the base run's stages
        up to ``shared``."""
        if not self.spec.shared:
            return complete_with(self.drop_dir(m), m.cfg, CHAINS[self.spec.test][0]) is not None
        chain = CHAINS[self.spec.test]
        b = self.base()
        return all(complete_with(self.drop_dir(m), b.cfg, s) for s in chain[:chain.index(self.spec.shared) + 1])

    def record(self) -> list[Member]:
        """The members, written to sweep.json."""
        mems = self.given or members(self.spec)
        self.out.mkdir(parents=True, exist_ok=True)
        write_json(self.out / "sweep.json", {"source": str(self.spec.source), "test": self.spec.test,
                                             "preset": self.spec.preset, "grid": self.spec.grid,
                                             "listed": list(self.spec.listed), "shared": self.spec.shared,
                                             "set": self.spec.common, "files": [str(f) for f in self.spec.files],
                                             "members": {m.name: m.values for m in mems}})
        return mems

    def member_dir(self, m: Member) -> Path:
        return self.out / "members" / m.name

    def drop_dir(self, m: Member) -> Path:
        return self.out / "drops" / self.shared_key(m)

    def drop_args(self, m: Member) -> list[str]:
        """granlab's command line of the member's shared part (its directory prepared): the dry
        drop, or the base run up to ``shared``."""
        if self.spec.shared:
            b = self.base()
            self.prepare(b, self.drop_dir(m))
            return self.member_args(["run", self.spec.test, "--upto", self.spec.shared], self.drop_dir(m), b)
        self.prepare(m, self.drop_dir(m))
        return self.member_args(["stage", CHAINS[self.spec.test][0]], self.drop_dir(m), m)

    def chain_args(self, m: Member) -> list[str]:
        """granlab's command line of the member's chain: its shared dry drop linked in (complete),
        or a variant from the base run's ``shared`` stage."""
        rundir = self.member_dir(m)
        self.prepare(m, rundir)
        if self.spec.shared:
            return self.member_args(["run", self.spec.test, "--from", f"{self.drop_dir(m)}/{self.spec.shared}"],
                                    rundir, m)
        link_stage(self.drop_dir(m), rundir, CHAINS[self.spec.test][0])
        return self.member_args(["run", self.spec.test], rundir, m)

    def finish(self, mems: list[Member], failed: list[str]) -> pd.DataFrame:
        """The results table of the members (results.csv, results.h5); an error naming the failed ones."""
        table = collect(self.out, mems)
        write_table(self.out, table)
        if failed:
            raise GranlabError(f"sweep: {len(failed)} member(s) failed: {', '.join(failed)} (see their sweep.log); "
                               "the others are in results.csv; rerun the sweep to retry")
        return table

    def run(self) -> pd.DataFrame:
        mems = self.record()
        todo, busy = [], []
        for m in mems:
            rundir = self.out / "members" / m.name
            if chain_complete(rundir, m.cfg):
                continue
            pid = running_elsewhere(rundir) if rundir.exists() else None
            (busy if pid else todo).append(m)
            if pid:
                self.progress(f"{m.name}: being run by process {pid}; left alone")
        self.progress(f"sweep {self.spec.source.name}: {len(mems)} members, {len(mems) - len(todo) - len(busy)} "
                      f"complete, {len(todo)} to run ({self.jobs} at a time)")
        workers = Workers()
        started, failed = time.time(), []
        with ThreadPoolExecutor(max_workers=self.jobs) as pool:
            try:
                if todo:
                    self.drops(todo, pool, workers)
                futs = {}
                for m in todo:
                    futs[pool.submit(workers.run, self.chain_args(m), self.member_dir(m) / "sweep.log")] = m
                for done, fut in enumerate(finished(futs), 1):
                    m = futs[fut]
                    if fut.result() != 0:
                        failed.append(m.name)
                    left = (time.time() - started) / done * (len(futs) - done)
                    self.progress(f"[{done}/{len(futs)}] {m.name}: {'failed' if fut.result() else 'done'}"
                                  f" (about {left / 60:.1f} min left)")
            except BaseException:
                # stop the members now (their checkpoints stay: a rerun resumes them)
                pool.shutdown(wait=False, cancel_futures=True)
                workers.stop()
                raise
        return self.finish(mems, failed)


def member_state(rundir: Path) -> str:
    """A member's state from its run directory: complete, or its first stage that is not."""
    if not (rundir / "config.json").exists():
        return "not started"
    states = [st.state for st in run_status(rundir)[1]]
    return next((x for x in states if x != "complete"), "complete")


def status_lines(out: Path) -> list[str] | None:
    """granlab status on a sweep directory: each member's state (None for another directory)."""
    if not (out / "sweep.json").exists():
        return None
    return [f"member {name}: {member_state(out / 'members' / name)}" for name in read_json(out / "sweep.json")["members"]]


def effective_parameters(cfg: ChainConfig) -> dict[str, float]:
    """The Model III pair (mu, tau_DEM,eq) a member ran with (report Table 5)."""
    m = cfg.moisture
    mu = (m.friction_fines if m.model == "hybrid" and m.friction_fines else 0.0) or cfg.contact.friction_particle
    tau = suction_of(m)[0] if m.model in ("suction", "hybrid") else float("nan")
    return {"mu": mu, "tau_kpa": tau}


def flatten(d: dict, prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if k == "stages":
            continue
        if isinstance(v, dict):
            out.update(flatten(v, f"{prefix}{k}."))
        elif isinstance(v, (int, float, str)) and not isinstance(v, bool):
            out[f"{prefix}{k}"] = v
    return out


def collect(out: Path, mems: list[Member]) -> pd.DataFrame:
    """One row per member: its grid values, (mu, tau), whether complete, and its summary numbers."""
    rows = []
    for m in mems:
        rundir = out / "members" / m.name
        summary = read_json(rundir / "summary.json") if (rundir / "summary.json").exists() else {}
        rows.append({"member": m.name, **m.values, **effective_parameters(m.cfg),
                     "complete": chain_complete(rundir, m.cfg), **flatten(summary)})
    return pd.DataFrame(rows)


def write_table(out: Path, table: pd.DataFrame) -> None:
    atomic_write_text(out / "results.csv", table.to_csv(index=False))
    tmp = out / ".results.h5.tmp"
    with h5py.File(tmp, "w") as h5:
        for col in table.columns:
            values = table[col].to_numpy()
            h5.create_dataset(col, data=values.astype(str).astype(object) if values.dtype == object else values,
                              dtype=h5py.string_dtype() if values.dtype == object else None)
    os.replace(tmp, out / "results.h5")


def fit(out: Path, test: str, table: pd.DataFrame) -> dict:
    """Chapter 8 fit of the complete members (calibration.calibrate); written to fit.json."""
    done = table[table["complete"]] if "complete" in table else table
    col = OBSERVABLE[test]
    if col not in done:
        raise ValueError(f"no complete member has {col}")
    c = calibrate(test, done["mu"].to_numpy(float), done["tau_kpa"].to_numpy(float), done[col].to_numpy(float))
    result = {"test": test, "observable": col, "members": int(len(done)), "model": asdict(c.model),
              "scale": asdict(c.scale), "field": asdict(c.field), "maps": asdict(c.maps),
              "iterations": c.iterations, "anchor_w_pct": c.anchor_w}
    write_json(out / "fit.json", result)
    return result


def fit_text(f: dict) -> str:
    """fit.json in one line: the fitted form, the scale to the field and the maps (report 8)."""
    m, g, col = f["maps"], f["model"], f["observable"]
    return (f"{f['members']} members, R2 {g['r2']:.3f}: {col} = {g['a']:.4g} + {g['b']:.4g}/"
            f"{'(tau mu^2)' if g['p'] else 'mu^2'} + {g['c']:.4g} ln(1/tau); field = model "
            f"{'x' if f['scale']['kind'] == 'multiply' else '+'} {f['scale']['value']:.4g}; GN = {m['g0']:.4g} + "
            f"{m['g1']:.4g}/mu^2; w = {m['w0']:.4g} + {m['w1']:.4g}/tau + {m['w2']:.4g} ln(1/tau) (tau in kPa, w in %)")
