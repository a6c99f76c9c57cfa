"""A stage killed with kill -9 between impacts continues from its last impact restart."""

from __future__ import annotations

import glob
import json
import os
import signal
import subprocess
import sys
import time

from conftest import TINY_DCP


def kill_after(cmd: list[str], pattern: str, linger_s: float) -> None:
    """Start cmd, kill -9 its process group linger_s after a file matching pattern appears."""
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 300
        while not glob.glob(pattern):
            assert proc.poll() is None and time.time() < deadline
            time.sleep(0.05)
        time.sleep(linger_s)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def test_killed_compaction_resumes_after_its_last_completed_impact(tmp_path):
    run = tmp_path / "run"
    subprocess.run([sys.executable, "-m", "granlab", "stage", "dcp-drop", "--run", str(run), "--config",
                    str(TINY_DCP)], check=True, capture_output=True)
    cmd = [sys.executable, "-m", "granlab", "stage", "dcp-compact", "--run", str(run)]
    kill_after(cmd, f"{run}/.dcp-compact.*/impact_1.restart", 0.3)  # into the second impact
    assert not (run / "dcp-compact").exists()
    # as if the kill had cut the next event line while LAMMPS wrote it
    with open(glob.glob(f"{run}/.dcp-compact.*/events.jsonl")[0], "a") as fh:
        fh.write('{"event": "phase_end", "phase": 2, "ta')
    subprocess.run(cmd, check=True, capture_output=True)
    man = json.loads((run / "dcp-compact" / "stage.json").read_text())
    assert man["status"] == "complete"
    assert man["resumed_after_phases"] >= 1
    assert [e["phase"] for e in man["events"]] == [1, 2, 3]  # 2 drops and the settling, once each
    assert not glob.glob(f"{run}/.dcp-compact.*")
    times = [float(line.split()[1]) for line in (run / "dcp-compact" / "history.txt").read_text().splitlines()
             if not line.startswith("#")]
    assert times == sorted(times)  # the cut history continues without a repeated stretch


def test_killed_drop_resumes_from_its_last_checkpoint(tmp_path):
    run = tmp_path / "run"
    cmd = [sys.executable, "-m", "granlab", "stage", "dcp-drop", "--run", str(run), "--config", str(TINY_DCP),
           "--set", "numerics.checkpoint_interval_s=0.02", "--set", "drop.min_time_s=0.2"]
    kill_after(cmd, f"{run}/.dcp-drop.*/checkpoint.json", 0.5)  # past the first checkpoint
    checkpoint = json.loads(open(glob.glob(f"{run}/.dcp-drop.*/checkpoint.json")[0]).read())
    assert not (run / "dcp-drop").exists()
    status = subprocess.run([sys.executable, "-m", "granlab", "status", "--run", str(run)], capture_output=True,
                            text=True)
    assert status.returncode == 8 and "dcp-drop     interrupted" in status.stdout
    assert f"checkpoint at {checkpoint['t_s']:.4g} s" in status.stdout
    subprocess.run(cmd, check=True, capture_output=True)
    man = json.loads((run / "dcp-drop" / "stage.json").read_text())
    assert man["status"] == "complete"
    assert man["resumed_at_s"] >= checkpoint["t_s"] > 0.0
    assert [e["phase"] for e in man["events"]] == [1]
    assert man["events"][0]["t_start_s"] == 0.0 and man["events"][0]["t_end_s"] >= 0.2
    assert not glob.glob(f"{run}/dcp-drop/checkpoint*") and not glob.glob(f"{run}/.dcp-drop.*")
    times = [float(line.split()[1]) for line in (run / "dcp-drop" / "history.txt").read_text().splitlines()
             if not line.startswith("#")]
    assert times == sorted(times) and times[0] < checkpoint["t_s"] < times[-1]
    status = subprocess.run([sys.executable, "-m", "granlab", "status", "--run", str(run)], capture_output=True,
                            text=True)
    assert status.returncode == 8 and "dcp-drop     complete" in status.stdout  # the rest not started
