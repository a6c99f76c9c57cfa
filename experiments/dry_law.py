"""Pair granular against granlab/hill, dry, on the same seated bed: what the two particle laws
give where their conventions agree (the check behind granlab/hill as the dry default).

From a parent run whose lwd-drop is complete, each law compacts the same seated bed with one lid
drop (compact.impacts = compact.max_impacts = 1), each in its own run directory under --run and
its own process, side by side. The drop is copied into each and its manifest relabelled with the
member's law (the bed is the same: only the stages after it use the law). With --pulse, the plate
is then placed on the bed pair granular compacted (under pair granular), and that seated plate is
loaded with one pulse under each law (members pulse-granular, pulse-hill: the compacted bed and
the placed plate copied and relabelled the same way). Prints, per law: the surface after the lid
is taken off, the solid fraction, the simulated and wall time; with --pulse the pulse's peak
deflection. Every member is an ordinary run directory: the same command again resumes them from
their checkpoints.

    python experiments/dry_law.py --parent runs/paper --run runs/dry-law [--pulse]
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
from pathlib import Path

from granlab.outputs.tables import simulated_s
from granlab.rundir import read_json, write_json

LAWS = ("granular", "hill")
ONE_LID_DROP = ("compact.impacts=1", "compact.max_impacts=1")
ONE_PULSE = ("load.impacts=1", "load.averaged_impacts=1", "load.max_impacts=1")


def member(parent: Path, work: Path, law: str, stages: tuple[str, ...] = ("lwd-drop",)) -> Path:
    """A run directory with the parent's configuration under this law, and the parent's complete
    ``stages`` copied in, their manifests relabelled with the law (the same bed for every law)."""
    if not (work / stages[-1] / "stage.json").exists():
        rec = read_json(parent / "config.json")
        rec["data"]["contact"]["pair_style"] = law
        write_json(work / "config.json", rec)
        for stage in stages:
            shutil.copytree(parent / stage, work / stage, dirs_exist_ok=True)
            man = read_json(work / stage / "stage.json")
            man["inputs"]["contact"]["pair_style"] = law
            man["relabelled_from"] = str(parent / stage)
            write_json(work / stage / "stage.json", man)
    return work


def run_members(members: list[Path], stage: str, sets: tuple[str, ...], np: int) -> None:
    """One stage in every member at once, each in its own granlab process (resumes a killed one;
    a member whose stage is complete is left as it is)."""
    procs = []
    for work in members:
        done = work / stage / "stage.json"
        if done.exists() and read_json(done).get("status") == "complete":
            continue
        cmd = [sys.executable, "-m", "granlab", "stage", stage, "--run", str(work), "--np", str(np)]
        for s in sets:
            cmd += ["--set", s]
        log = open(work / f"{stage}.log", "a")
        procs.append((work, subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT), log))
    failed = []
    for work, proc, log in procs:
        if proc.wait() != 0:
            failed.append(f"{work} ({stage}: see {work / (stage + '.log')})")
        log.close()
    if failed:
        sys.exit("failed: " + ", ".join(failed))


def results(work: Path, stage: str) -> dict:
    man = read_json(work / stage / "stage.json")
    events = man.get("events", [])
    simulated = simulated_s(events) if events else None
    return dict(man["results"], wall_s=man["wall_time_s"], simulated_s=simulated,
                ends=[f"{e['tag']}: {e.get('reason', '?')}" for e in events])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parent", type=Path, required=True, help="an LWD run with lwd-drop complete")
    ap.add_argument("--run", type=Path, required=True, help="directory for the members (one per law)")
    ap.add_argument("--np", type=int, default=1, help="MPI ranks per member (the members run side by side)")
    ap.add_argument("--pulse", action="store_true", help="then place the plate and run one pulse")
    a = ap.parse_args()
    members = [member(a.parent, a.run / law, law) for law in LAWS]
    run_members(members, "lwd-compact", ONE_LID_DROP, a.np)
    table = {law: {"lwd-compact": results(work, "lwd-compact")} for law, work in zip(LAWS, members)}
    if a.pulse:
        seated = members[0]    # pair granular's compacted bed, the plate placed under pair granular
        run_members([seated], "lwd-plate", ONE_LID_DROP, a.np)
        pulsed = [member(seated, a.run / f"pulse-{law}", law, ("lwd-drop", "lwd-compact", "lwd-plate"))
                  for law in LAWS]
        run_members(pulsed, "lwd-load", ONE_LID_DROP + ONE_PULSE, a.np)
        for law, work in zip(LAWS, pulsed):
            table[law]["lwd-load"] = results(work, "lwd-load")
    (a.run / "dry_law.json").write_text(json.dumps(table, indent=1))
    for law in LAWS:
        for stage, res in table[law].items():
            shown = {k: v for k, v in res.items() if not isinstance(v, (list, dict))}
            print(f"{law:9s} {stage:12s} " + "  ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}"
                                                      for k, v in shown.items()))
            print(f"{'':9s} {'':12s} phases: {'; '.join(res['ends'])}")


if __name__ == "__main__":
    main()
