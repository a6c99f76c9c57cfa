"""Sweeps on a Slurm cluster (studies/slurm.py), on a one-node Slurm the tests start themselves
(Debian's slurmctld, slurmd and munge; no cgroups): the tiny 2 x 2 sweep submitted, one member's
job cancelled with scancel while it runs, the same command again, every member complete and
equal to the same sweep run locally (conftest.tiny_sweep, the same --np)."""

from __future__ import annotations

import glob
import json
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from conftest import DATA, TINY_SWEEP
from granlab.errors import EngineMissing
from granlab.studies import slurm, sweep

DAEMONS = ("slurmctld", "slurmd", "munged", "sbatch", "squeue", "scancel")
REQUIRED = os.environ.get("GRANLAB_REQUIRE_SLURM") == "1"
SEARCH = os.environ.get("GRANLAB_SLURM_PATH")     # where to look for them (default: the PATH; CI hides them)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def slurm_conf(root: Path) -> str:
    host = socket.gethostname().split(".")[0]
    return f"""ClusterName=granlabtest
SlurmctldHost={host}
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation={root}/state
SlurmdSpoolDir={root}/spool
SlurmctldPidFile={root}/slurmctld.pid
SlurmdPidFile={root}/slurmd.pid
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldLogFile={root}/slurmctld.log
SlurmdLogFile={root}/slurmd.log
MinJobAge=3600
KillWait=10
NodeName={host} CPUs={os.cpu_count()} RealMemory=2000 State=UNKNOWN
PartitionName=test Nodes={host} Default=YES MaxTime=INFINITE State=UP
"""


def munge_running() -> bool:
    cred = subprocess.run(["munge", "-n"], capture_output=True, check=False)
    return cred.returncode == 0 and subprocess.run(["unmunge"], input=cred.stdout, capture_output=True,
                                                   check=False).returncode == 0


@pytest.fixture(scope="session")
def slurm_cluster(tmp_path_factory):
    missing = [d for d in DAEMONS if shutil.which(d, path=SEARCH) is None]
    if missing:
        if REQUIRED:
            pytest.fail(f"GRANLAB_REQUIRE_SLURM=1 but {', '.join(missing)} missing (apt-get install slurm-wlm munge)")
        pytest.skip(f"no Slurm here ({', '.join(missing)}): Debian's slurm-wlm and munge")
    if os.geteuid() != 0:
        pytest.skip("the one-node Slurm of the tests runs its daemons as root")
    root = tmp_path_factory.mktemp("slurm")
    (root / "state").mkdir()
    (root / "spool").mkdir()
    conf = root / "slurm.conf"
    conf.write_text(slurm_conf(root))
    if not munge_running():
        Path("/run/munge").mkdir(parents=True, exist_ok=True)
        shutil.chown("/run/munge", "munge", "munge")
        subprocess.run(["munged", "--force"], check=True, capture_output=True)
    old = os.environ.get("SLURM_CONF")
    os.environ["SLURM_CONF"] = str(conf)
    daemons = [subprocess.Popen([d, "-D", "-f", str(conf)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
               for d in ("slurmctld", "slurmd")]
    try:
        deadline = time.time() + 60
        while "idle" not in subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True).stdout:
            assert time.time() < deadline, (root / "slurmctld.log").read_text()[-2000:]
            time.sleep(0.5)
        yield root
    finally:
        for d in daemons:
            d.terminate()
            d.wait(timeout=30)
        if old is None:
            os.environ.pop("SLURM_CONF", None)
        else:
            os.environ["SLURM_CONF"] = old


def queue_state(job: str) -> str | None:
    out = subprocess.run(["squeue", "-h", "-r", "-j", job.split("_")[0], "-o", "%i %T"], capture_output=True,
                         text=True).stdout
    return dict(line.split() for line in out.splitlines() if line.strip()).get(job)


def without_wall_times(d):
    if isinstance(d, dict):
        return {k: without_wall_times(v) for k, v in d.items() if "wall" not in k}
    return d


def test_a_sweep_on_slurm_resubmits_a_cancelled_member_and_equals_the_local_sweep(slurm_cluster, tiny_sweep,
                                                                                   tmp_path):
    local = tiny_sweep[0]
    out = tmp_path / "on-slurm"
    cmd = [sys.executable, "-m", "granlab", "sweep", str(TINY_SWEEP), "--out", str(out), "--executor", "slurm",
           "--time", "10:00"]
    first = subprocess.run(cmd, capture_output=True, text=True, check=True)
    assert "submitted as job" in first.stdout + first.stderr
    assert pd.read_csv(out / "results.csv")["complete"].tolist() == [False] * 4     # collected: none finished yet
    jobs = json.loads((out / "slurm" / "jobs.json").read_text())
    assert len(jobs["drops"]) == 1 and len(jobs["members"]) == 4
    victim, record = sorted(jobs["members"].items())[-1]
    deadline = time.time() + 600
    while not glob.glob(str(out / "members" / victim / ".lwd-*")):     # its chain is under way
        assert time.time() < deadline and queue_state(record["job"]) is not None
        time.sleep(0.2)
    subprocess.run(["scancel", record["job"]], check=True)
    while queue_state(record["job"]) is not None:
        assert time.time() < deadline
        time.sleep(0.5)
    again = subprocess.run(cmd + ["--wait", "2"], capture_output=True, text=True, check=True)
    said = again.stdout + again.stderr
    assert f"{victim}: CANCELLED; submitted as job" in said
    assert said.count("submitted as job") == 1       # only the cancelled member went again
    status = subprocess.run([sys.executable, "-m", "granlab", "status", "--run", str(out)], capture_output=True,
                            text=True)
    assert status.returncode == 0 and status.stdout.count(": complete (job") == 5, status.stdout
    for name in jobs["members"]:
        ours, theirs = (json.loads((d / "members" / name / "summary.json").read_text()) for d in (out, local))
        assert without_wall_times(ours) == without_wall_times(theirs), name
    script = (out / "slurm" / "members-1.sh").read_text()
    assert script.startswith("#!/bin/sh\n") and "exec " in script and "--array-members" in script


def test_a_sweep_of_variants_on_slurm_runs_its_base_first_then_each_member_from_it(slurm_cluster, tmp_path):
    out = tmp_path / "variants"
    done = subprocess.run([sys.executable, "-m", "granlab", "sweep", str(DATA / "tiny-variants.toml"), "--out", str(out),
                           "--executor", "slurm", "--time", "10:00", "--wait", "2"], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    jobs = json.loads((out / "slurm" / "jobs.json").read_text())
    assert list(jobs["drops"]) == ["base"] and len(jobs["members"]) == 2
    assert "--upto lwd-plate" in (out / "slurm" / "drop-base.sh").read_text()
    status = subprocess.run([sys.executable, "-m", "granlab", "status", "--run", str(out)], capture_output=True,
                            text=True)
    assert status.returncode == 0 and status.stdout.count(": complete (job") == 3, status.stdout
    for member in (out / "members").iterdir():
        load = json.loads((member / "lwd-load" / "stage.json").read_text())
        assert load["started_from"].endswith("drops/base/lwd-plate")


def test_a_slurm_sweep_without_slurm_says_where_to_run_it(tmp_path):
    env = dict(os.environ, PATH=str(tmp_path))       # no sbatch, squeue or scontrol on it
    proc = subprocess.run([sys.executable, "-m", "granlab", "sweep", str(TINY_SWEEP), "--out", str(tmp_path / "s"),
                           "--executor", "slurm"], env=env, capture_output=True, text=True)
    assert proc.returncode == EngineMissing.exit_code
    assert "sbatch, squeue, scontrol not found" in proc.stderr and "login node" in proc.stderr
    assert not (tmp_path / "s").exists()


def test_a_jobs_command_names_the_sites_lammps_itself(monkeypatch, tmp_path):
    """A site whose jobs start with a clean environment (SBATCH_EXPORT=NONE) still runs its own LAMMPS."""
    run = sweep.SweepRun(sweep.load_sweep(TINY_SWEEP), tmp_path / "s")
    monkeypatch.setenv("GRANLAB_LMP", "/opt/lammps/bin/lmp")
    command = slurm.SlurmSweep(run, slurm.SlurmOptions(ntasks=4)).member_command(["--array-members", "x.txt"])
    assert command[-2:] == ["--lmp", "/opt/lammps/bin/lmp"] and command[command.index("--np") + 1] == "4"
    monkeypatch.delenv("GRANLAB_LMP")
    assert "--lmp" not in slurm.SlurmSweep(run).member_command([])
