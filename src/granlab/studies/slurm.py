"""Sweeps on a Slurm cluster: each shared dry drop (a variants sweep's base run) is a job of its own, the members that use it a
job array that starts after it (afterok); the job ids and scripts stay in the sweep directory
(slurm/). The same command run again looks at each member's run directory and at Slurm, collects
what has finished and resubmits only what ended without completing (failed, timed out, preempted,
cancelled): a member resumes from its own checkpoints and restarts.

Each job asks for SIGTERM a while before its time limit (--signal B:TERM@s): granlab stops LAMMPS
at once and the stage's scratch directory keeps its last checkpoint and phase restarts
(numerics.checkpoint_interval_s), from which the resubmitted job goes on. Job scripts hold one
command, quoted by shlex; every sbatch option is an argument of sbatch, never shell text.
"""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd

from granlab.chain.registry import CHAINS
from granlab.engines import lammps
from granlab.errors import ConfigError, EngineMissing, GranlabError
from granlab.rundir import atomic_write_text, read_json, write_json
from granlab.run.status import stage_status
from granlab.studies.sweep import Member, SweepRun, chain_complete, member_state, members

SLURM_DIR = "slurm"
JOBS = "jobs.json"
ARRAY_TASK = "SLURM_ARRAY_TASK_ID"
# states of a job still in Slurm's hands (squeue); any other end without a complete chain is resubmitted
QUEUED = {"PENDING", "CONFIGURING", "RUNNING", "COMPLETING", "SUSPENDED", "REQUEUED", "REQUEUE_HOLD",
          "REQUEUE_FED", "RESIZING", "SIGNALING", "STAGE_OUT", "RESV_DEL_HOLD"}


@dataclass(frozen=True)
class SlurmOptions:
    """What each job asks of Slurm. ``extra``: sbatch options passed on as given (site options)."""

    partition: str | None = None
    time: str | None = None              # --time, in Slurm's formats (minutes, HH:MM:SS, D-HH:MM)
    ntasks: int = 1                      # MPI ranks of each member's chain (--np)
    account: str | None = None
    extra: tuple[str, ...] = ()
    signal_s: int = 120                  # SIGTERM this long before the time limit

    def __post_init__(self) -> None:
        if self.ntasks < 1:
            raise ConfigError("--ntasks: need at least 1 (the MPI ranks of each member's chain)")
        if self.signal_s < 0:
            raise ConfigError("--signal-s: seconds before the time limit, 0 or more")

    def sbatch_args(self, name: str, log: Path) -> list[str]:
        args = ["--job-name", name, "--ntasks", str(self.ntasks), "--output", str(log),
                f"--signal=B:TERM@{self.signal_s}"]
        for flag, value in (("--partition", self.partition), ("--time", self.time), ("--account", self.account)):
            if value:
                args += [flag, value]
        return args + list(self.extra)


def require_slurm() -> None:
    missing = [c for c in ("sbatch", "squeue", "scontrol") if shutil.which(c) is None]
    if missing:
        raise EngineMissing(f"--executor slurm: {', '.join(missing)} not found; run on a Slurm login node "
                            "(or install Debian's slurm-client and point SLURM_CONF at the cluster's slurm.conf)")


def slurm(*args: str) -> str:
    """A Slurm command's output; its own message if it refuses."""
    proc = subprocess.run(list(args), capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise GranlabError(f"{args[0]} refused: {(proc.stderr or proc.stdout).strip()} (command: {shlex.join(args)})")
    return proc.stdout


def site_lammps() -> list[str]:
    """--lmp of a site's LAMMPS, named in the job itself: a site whose jobs start with a clean
    environment (SBATCH_EXPORT=NONE) would otherwise run the wheel's."""
    given = os.environ.get(lammps.LMP_ENV)
    return ["--lmp", given] if given else []


def job_script(argv: list[str], what: str) -> str:
    """A job script of one command (shlex-quoted), exec'd so that Slurm's signals reach granlab."""
    return f"#!/bin/sh\n# granlab sweep job: {what}\nexec {shlex.join(argv)}\n"


def submit(script: Path, text: str, args: list[str]) -> str:
    atomic_write_text(script, text)
    script.chmod(0o755)
    return slurm("sbatch", "--parsable", *args, str(script)).strip().split(";")[0]


def queued(job_ids: set[str]) -> dict[str, str]:
    """Job (or array task: '12_3') -> state, for those still in the queue."""
    arrays = {j.split("_")[0] for j in job_ids}
    if not arrays:
        return {}
    # the user's own jobs, not -j: squeue refuses a job id Slurm has already forgotten
    out = slurm("squeue", "-h", "-r", "--me", "-o", "%i %T")
    rows = (line.split() for line in out.splitlines() if line.strip())
    return {job: state for job, state in rows if job.split("_")[0] in arrays}


def ended(job: str) -> str:
    """How a job that left the queue ended (scontrol, while Slurm still remembers it)."""
    array, _, task = job.partition("_")
    proc = subprocess.run(["scontrol", "show", "job", "-o", array], capture_output=True, text=True, check=False)
    for line in proc.stdout.splitlines():
        fields = dict(f.split("=", 1) for f in line.split() if "=" in f)
        if not task or fields.get("ArrayTaskId") == task:
            return fields.get("JobState", "ENDED")
    return "ENDED"


@dataclass
class SlurmSweep:
    """A sweep's members as Slurm jobs (SweepRun gives the members, their directories and commands)."""

    sweep: SweepRun
    options: SlurmOptions = field(default_factory=SlurmOptions)

    @property
    def dir(self) -> Path:
        return self.sweep.out / SLURM_DIR

    def jobs(self) -> dict:
        path = self.dir / JOBS
        return read_json(path) if path.exists() else {"drops": {}, "members": {}, "submissions": []}

    def member_command(self, extra: list[str]) -> list[str]:
        spec = self.sweep.spec
        return [sys.executable, "-m", "granlab", "sweep", str(spec.source.resolve()), "--out",
                str(self.sweep.out.resolve()), "--np", str(self.options.ntasks), *extra, *site_lammps()]

    def states(self, mems: list[Member], jobs: dict) -> tuple[dict[str, str], dict[str, str]]:
        """Each drop's and member's state: complete (its run directory), a Slurm state while queued,
        or how its last job ended."""
        q = queued_jobs(jobs)
        key = self.sweep.shared_key
        drops = {key(m): job_state(jobs["drops"].get(key(m)), q, self.sweep.drop_complete(m)) for m in mems}
        members = {m.name: job_state(jobs["members"].get(m.name), q,
                                     chain_complete(self.sweep.member_dir(m), m.cfg)) for m in mems}
        return drops, members

    def run(self, wait_s: float | None = None) -> pd.DataFrame | None:
        """Submit what is not complete nor queued; with ``wait_s``, poll that often until nothing is
        queued. The finished members are collected each time (results.csv, its complete column);
        the results table is returned once every member is complete, else None."""
        require_slurm()
        mems = self.sweep.record()
        self.dir.mkdir(parents=True, exist_ok=True)
        jobs = self.jobs()
        drops, members = self.states(mems, jobs)
        self.submit(mems, jobs, drops, members)
        while True:
            drops, members = self.states(mems, jobs)
            self.show(mems, jobs, members)
            if wait_s is None or not any(s in QUEUED for s in (*drops.values(), *members.values())):
                break
            time.sleep(wait_s)
        table = self.sweep.finish(mems, [])      # the finished members collected (results.csv), complete or not
        return table if all(s == "complete" for s in members.values()) else None

    def submit(self, mems: list[Member], jobs: dict, drops: dict[str, str], members: dict[str, str]) -> None:
        first: dict[str, Member] = {}
        for m in mems:
            first.setdefault(self.sweep.shared_key(m), m)
        n = sum(1 for sub in jobs["submissions"] if "members" in sub)    # member arrays so far
        for key, m in first.items():
            if drops[key] == "complete" or drops[key] in QUEUED:
                continue
            script = self.dir / f"drop-{key}.sh"
            job = submit(script, job_script([sys.executable, "-m", "granlab", *self.sweep.drop_args(m), *site_lammps()],
                                            f"the shared dry drop {key}"),
                         self.options.sbatch_args(f"granlab-drop-{key}", self.dir / f"drop-{key}-%j.log"))
            jobs["drops"][key] = {"job": job, "script": script.name, "after": drops[key]}
            jobs["submissions"].append({"drop": key, "job": job})
            self.sweep.progress(f"drop {key}: {drops[key]}; submitted as job {job}")
            drops[key] = "PENDING"
        for key in first:
            todo = [m for m in mems if self.sweep.shared_key(m) == key and members[m.name] != "complete"
                    and members[m.name] not in QUEUED]
            if not todo:
                continue
            n += 1
            listing = self.dir / f"members-{n}.txt"
            atomic_write_text(listing, "".join(f"{m.name}\n" for m in todo))
            args = self.options.sbatch_args(f"granlab-members-{n}", self.dir / "member-%A_%a.log")
            args += [f"--array=0-{len(todo) - 1}"]
            if drops[key] in QUEUED:
                args += [f"--dependency=afterok:{jobs['drops'][key]['job']}", "--kill-on-invalid-dep=yes"]
            script = self.dir / f"members-{n}.sh"
            array = submit(script, job_script(self.member_command(["--array-members", str(listing.resolve())]),
                                              f"the members listed in {listing.name}, one per array task"), args)
            for k, m in enumerate(todo):
                jobs["members"][m.name] = {"job": f"{array}_{k}", "script": script.name, "after": members[m.name]}
                self.sweep.progress(f"{m.name}: {members[m.name]}; submitted as job {array}_{k}")
            jobs["submissions"].append({"members": [m.name for m in todo], "job": array})
        write_json(self.dir / JOBS, jobs)

    def show(self, mems: list[Member], jobs: dict, members: dict[str, str]) -> None:
        for m in mems:
            rec = jobs["members"].get(m.name)
            self.sweep.progress(f"{m.name}: {members[m.name]}" + (f" (job {rec['job']})" if rec else ""))


def member_from_array(listing: Path) -> str:
    """The member of this array task: line SLURM_ARRAY_TASK_ID of the job's listing."""
    task = os.environ.get(ARRAY_TASK)
    names = listing.read_text().split()
    if task is None or not task.isdigit() or int(task) >= len(names):
        raise ConfigError(f"--array-members {listing}: run as a task of the Slurm job array it was written for "
                          f"({ARRAY_TASK} is {task!r}, {len(names)} members listed)")
    return names[int(task)]


def exec_member(sweep: SweepRun, name: str) -> None:
    """Become the member's chain (the job's process: Slurm's signals reach granlab itself)."""
    member = next((m for m in sweep.given or members(sweep.spec) if m.name == name), None)
    if member is None:
        raise ConfigError(f"sweep {sweep.spec.source.name}: no member named {name}")
    args = sweep.chain_args(member)
    os.execv(sys.executable, [sys.executable, "-m", "granlab", *args])


def sweep_status(out: Path) -> list[str] | None:
    """Each member's state from its run directory and from Slurm, for granlab status on a sweep
    directory that was run with --executor slurm (None for another directory)."""
    path = out / SLURM_DIR / JOBS
    if not path.exists():
        return None
    jobs = read_json(path)
    q = queued_jobs(jobs)
    made = read_json(out / "sweep.json")
    drop = made.get("shared") or CHAINS[made["test"]][0]     # the shared part's last stage
    lines = []
    for kind in ("drops", "members"):
        for name, rec in sorted(jobs[kind].items()):
            rundir = out / kind / name
            done = (member_state(rundir) if kind == "members" else stage_status(rundir, drop).state) == "complete"
            lines.append(f"{kind[:-1]} {name}: {job_state(rec, q, done)} (job {rec['job']})")
    return lines


def queued_jobs(jobs: dict) -> dict[str, str]:
    """The Slurm state of each of jobs.json's jobs still in the queue."""
    return queued({r["job"] for kind in ("drops", "members") for r in jobs[kind].values()})


def job_state(record: dict | None, queue: dict[str, str], done: bool) -> str:
    """A drop's or member's state: complete (its run directory says so), not submitted, its Slurm
    state while queued, or how its last job ended."""
    if done:
        return "complete"
    if record is None:
        return "not submitted"
    return queue.get(record["job"]) or ended(record["job"])
