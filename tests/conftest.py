"""Shared test helpers: real LAMMPS through granlab's engine boundary, small scenes only."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from granlab import engine
from granlab.plugin import plugin_path

DATA = Path(__file__).parent / "data"
TINY = DATA / "tiny.toml"


def run_lammps(commands: str, workdir: Path):
    """Run LAMMPS commands in-process in ``workdir``; return the open instance for extraction."""
    lammps = engine.lammps_module()
    lmp = lammps.lammps(cmdargs=["-log", str(workdir / "log.lammps"), "-screen", "none", "-nocite"])
    cwd = os.getcwd()
    os.chdir(workdir)
    try:
        lmp.commands_string(commands)
    finally:
        os.chdir(cwd)
    return lmp


def granlab_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "granlab", *args], capture_output=True, text=True, cwd=cwd,
                          check=False)


@pytest.fixture(scope="session")
def plugin() -> str:
    return str(plugin_path())
