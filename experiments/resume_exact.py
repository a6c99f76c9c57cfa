"""A finished LWD run's load stage run again with another peak force, once uninterrupted and once
killed with kill -9 after its second pulse's restart and started again: both must end with the
same peaks to the last bit (the restarts and the decks' setups, templates/macros.lmp.j2).

    python experiments/resume_exact.py --parent runs/demo --run runs/resume-exact [--np 2] [--force 700]

Prints each copy's peak deflections and Delta, and whether they are identical.
"""

from __future__ import annotations

import argparse
import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path


def kill_after(cmd: list[str], pattern: str) -> None:
    """Start cmd, kill -9 its process group as soon as a file matching pattern appears."""
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        while not glob.glob(pattern):
            if proc.poll() is not None:
                sys.exit(f"{cmd} ended before {pattern} appeared")
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parent", type=Path, required=True, help="a finished LWD run")
    ap.add_argument("--run", type=Path, required=True, help="directory for the two copies")
    ap.add_argument("--np", type=int, default=1)
    ap.add_argument("--force", type=float, default=700.0, help="the new load.peak_force_n (N)")
    a = ap.parse_args()
    copies = {name: a.run / name for name in ("uninterrupted", "killed")}
    for work in copies.values():
        shutil.rmtree(work, ignore_errors=True)
        shutil.copytree(a.parent, work)

    def cmd(work: Path) -> list[str]:
        return [sys.executable, "-m", "granlab", "run", "lwd", "--run", str(work), "--np", str(a.np),
                "--set", f"load.peak_force_n={a.force!r}"]
    subprocess.run(cmd(copies["uninterrupted"]), check=True, capture_output=True)
    kill_after(cmd(copies["killed"]), f"{copies['killed']}/.lwd-load.*/impact_2.restart")
    subprocess.run(cmd(copies["killed"]), check=True, capture_output=True)
    got = {}
    for name, work in copies.items():
        s = json.loads((work / "summary.json").read_text())
        man = json.loads((work / "lwd-load" / "stage.json").read_text())
        got[name] = (s["peak_deflections_um"], s["delta_um"])
        print(f"{name:14s} Delta {s['delta_um']!r} um, peaks {s['peak_deflections_um']}, "
              f"resumed after {man['resumed_after_phases']} phases")
    print("identical" if got["uninterrupted"] == got["killed"] else "DIFFERENT")


if __name__ == "__main__":
    main()
