"""Shared test helpers: real LAMMPS through granlab's engine boundary, small scenes only."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from granlab.engines import lammps
from granlab.engines.plugin import plugin_path

# the tests' stages record their rates and simulated times in a file of their own, not in this
# machine's record that a user's estimates draw on (run/estimate.py)
os.environ.setdefault("GRANLAB_RATES", str(Path(tempfile.mkdtemp(prefix="granlab-rates-")) / "rates.json"))

ROOT = Path(__file__).resolve().parents[1]      # the checkout
DATA = Path(__file__).parent / "data"
TINY = DATA / "tiny.toml"
TINY_DCP = DATA / "tiny-dcp.toml"


def run_lammps(commands: str, workdir: Path):
    """Run LAMMPS commands in-process in ``workdir``; return the open instance for extraction."""
    return lammps.run_commands(commands, workdir)


def run_lmp(workdir: Path, deck: str, ranks: int = 1) -> None:
    """Run a deck with the wheel's ``lmp`` on ``ranks`` MPI ranks in a fresh process (a plugin
    loads into one LAMMPS instance per process); fail with the log's tail."""
    (workdir / "in.lmp").write_text(deck)
    cmd = [str(lammps.mpich_bin("mpiexec")), "-n", str(ranks), str(lammps.lmp_binary()), "-in", "in.lmp",
           "-screen", "none", "-nocite"]
    proc = subprocess.run(cmd, cwd=workdir, env=lammps.engine_env(), capture_output=True, text=True)
    log = workdir / "log.lammps"
    assert proc.returncode == 0, (log.read_text()[-2000:] if log.exists() else proc.stderr)


def moving_block(types: int = 1) -> str:
    """Deck lines of a block of 512 polydisperse spheres on a lattice, some touching, some within
    a moisture reach, moving at random (up to 0.15 m/s); every other site of the last type.
    Sizes and velocities come from the lattice site (atom IDs and atom-style random() depend on
    the decomposition)."""
    return f"""
region box block -0.03 0.03 -0.03 0.03 -0.03 0.03
create_box {types} box
lattice sc 0.0058 origin 0.5 0.5 0.5
region block block -0.0232 0.0232 -0.0232 0.0232 -0.0232 0.0232 units box
create_atoms 1 region block
variable site atom "floor((x+0.0203)/0.0058+0.5)*64+floor((y+0.0203)/0.0058+0.5)*8+floor((z+0.0203)/0.0058+0.5)+1"
variable d atom 0.00574+0.00008*((v_site*7919)%101)/100
set group all diameter v_d
set group all density 2650
variable vx atom 0.3*(((v_site*104729)%97)/96-0.5)
variable vy atom 0.3*(((v_site*15485863)%89)/88-0.5)
variable vz atom 0.3*(((v_site*32452843)%83)/82-0.5)
velocity all set v_vx v_vy v_vz
variable odd atom v_site%2
group odd variable odd
set group odd type {types}
"""


def lammps_wall_impact(workdir: Path, wall_args: str, radius: float, vx: float, vz: float):
    """One granite sphere (density 2650) hitting the wall/gran plane z = 0; final v and omega."""
    lmp = run_lammps(f"""
units si
atom_style sphere
boundary f f f
comm_modify vel yes
region box block -0.5 0.5 -0.05 0.05 -0.01 0.05
create_box 1 box
create_atoms 1 single 0 0 {radius + 1e-7}
set type 1 diameter {2 * radius}
set type 1 density 2650
set atom 1 vx {vx} vz {vz}
pair_style granular
pair_coeff 1 1 {wall_args}
fix 1 all nve/sphere
fix 2 all wall/gran granular {wall_args} zplane 0.0 NULL
timestep 1e-8
run 8000
""", workdir)
    v = np.array(lmp.numpy.extract_atom("v")[0], dtype=float)
    w = np.array(lmp.numpy.extract_atom("omega")[0], dtype=float)
    lmp.close()
    return v, w


def granlab_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "granlab", *args], capture_output=True, text=True, cwd=cwd,
                          check=False)


@pytest.fixture(scope="session")
def plugin() -> str:
    return str(plugin_path())


def run_tiny_chain(tmp_path_factory, test: str, stage_file: Path, dirname: str):
    """A whole chain of the demo preset with a tiny-scene stage file laid over it."""
    from granlab.config.chain import load_config
    from granlab.run.runs import run_chain
    cfg, _ = load_config(test, "demo", files=(stage_file,))
    rundir = tmp_path_factory.mktemp(f"tiny{test}") / dirname
    run_chain(rundir, test, cfg, lammps.Launch(), "demo", progress=lambda m: None)
    return rundir, cfg


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory):
    """The whole tiny LWD chain (demo preset under tests/data/tiny.toml)."""
    return run_tiny_chain(tmp_path_factory, "lwd", TINY, "run dir")


TINY_SWEEP = DATA / "tiny-sweep.toml"


@pytest.fixture(scope="session")
def tiny_sweep(tmp_path_factory):
    """The tiny 2 x 2 sweep, interrupted (SIGINT) once its first member is done, then resumed."""
    out = tmp_path_factory.mktemp("sweep") / "tiny"
    cmd = [sys.executable, "-m", "granlab", "sweep", str(TINY_SWEEP), "--out", str(out), "--fit"]
    # SIGINT at its default in the sweep: a shell's background job (CI started with '&') ignores
    # it, and Python keeps an ignored SIGINT ignored
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    first = []
    for line in proc.stdout:
        first.append(line)
        if line.startswith("[1/4]"):
            proc.send_signal(signal.SIGINT)
            break
    first.append(proc.stdout.read())
    interrupted = proc.wait()
    second = subprocess.run(cmd, capture_output=True, text=True, check=False)
    return out, interrupted, "".join(first), second


# tiny_plates' bed: 200 particles of the report's unimodal 10 mm mixture (as the demo) and a
# 22 mm plate, 0.2 MPa on it: its rim-to-wall gap (13 mm) passes the largest particle (11 mm)
TINY_PLATE_SETS = ("mixture.radii_m=[0.005]", "mixture.volume_fractions=[1.0]", "mixture.count=200",
                   "plate.radius_m=0.022", "load.peak_force_n=304.1")


def tiny_plates(tmp_path: Path, engines: tuple[str, ...]):
    """The LWD plate loaded on the tiny bed (settled 1 s, seated 0.3 s, a 5 + 5 ms pulse) on
    each engine from the same seated state (crosscheck.loaded_bed). Not the tiny scene's Class 5
    under its 25 mm plate: a 22 mm particle wedged at the plate's rim kept the plate rattling 2 mm
    through the seating, and whether it had seated was luck of the round-off."""
    import dataclasses
    from granlab.studies.crosscheck import runners as cc_run, scenes as cc_scenes
    from granlab.config.chain import load_config
    cfg, _ = load_config("lwd", "demo", files=(TINY,), sets=TINY_PLATE_SETS)
    plate = dataclasses.replace(cc_scenes.LoadedBody.plate(cfg), rise_s=0.005, fall_s=0.005, after_s=0.0025)
    return cc_run.loaded_bed(cfg, tmp_path, 1.0, 0.3, plate, engines=engines), plate
