"""Ctrl-C and kill end a run at once, with exit code 130 and the README's message, leave no engine
process behind, and the same command resumes (README: running; granlab.engine)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest



def processes_in(run: Path) -> list[int]:
    """Processes whose working directory is inside the run directory (LAMMPS ranks, mpiexec)."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            cwd = os.readlink(proc / "cwd")
        except OSError:
            continue
        if cwd.startswith(str(run)):
            found.append(int(proc.name))
    return found


def started(run: Path, np: int, timeout_s: float = 120.0) -> subprocess.Popen:
    """granlab run on the demo scene, returned once LAMMPS has been running for a moment."""
    cmd = [sys.executable, "-m", "granlab", "run", "lwd", "--run", str(run), "--np", str(np)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    end = time.time() + timeout_s
    while time.time() < end:
        logs = list(run.glob(".lwd-drop.*/log.lammps"))
        if logs and "Step" in logs[0].read_text(errors="replace"):
            time.sleep(1.0)
            return proc
        time.sleep(0.2)
    proc.kill()
    raise AssertionError("the drop did not start")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
@pytest.mark.parametrize("np", [1, 2])
def test_a_signal_ends_the_run_at_once_with_exit_130_and_no_engine_left(tmp_path, sig, np):
    run = tmp_path / "run"
    proc = started(run, np)
    sent = time.time()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=30)
    assert time.time() - sent < 10.0              # not at the end of the deck (the demo drop: 35 s)
    assert proc.returncode == 130, err
    assert "interrupted; run the same command again to continue" in err
    time.sleep(0.5)
    assert processes_in(run) == []
    assert list(run.glob(".lwd-drop.*"))          # the stage's scratch is kept for the resume


@pytest.mark.slow
def test_an_interrupted_stage_resumes_with_the_same_command(tmp_path):
    run = tmp_path / "run"
    proc = started(run, 1)
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=30)
    again = subprocess.run([sys.executable, "-m", "granlab", "stage", "lwd-drop", "--run", str(run)],
                           capture_output=True, text=True, timeout=900)
    assert again.returncode == 0, again.stderr
    assert (run / "lwd-drop" / "stage.json").exists()
