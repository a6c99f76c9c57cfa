"""Progress of a running stage on an interactive terminal (phase reached, simulated time against
the stage's most, wall time, time left at most); nothing when the output is a log or CI.
GRANLAB_PROGRESS=0 turns it off, =1 on even without a terminal."""

from __future__ import annotations

import json
import os
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

PLAN = "plan.json"   # written by stages.prepare: the phases a deck will run, with their caps


def say(message: str) -> None:
    """A line of a chain's or a sweep's log, out at once (a pipe would hold it back)."""
    print(message, flush=True)


def wanted(stream) -> bool:
    flag = os.environ.get("GRANLAB_PROGRESS")
    return flag == "1" if flag in ("0", "1") else stream.isatty()


def clock(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else (f"{seconds / 60:.0f} min" if seconds < 7200 else f"{seconds / 3600:.1f} h")


class Watcher:
    """Progress lines from the files the running deck writes (plan.json, events.jsonl, history.txt)."""

    def __init__(self, name: str, work: Path) -> None:
        self.name, self.work = name, work
        self.seen: tuple[float, float] | None = None   # (wall, simulated time) first seen

    def line(self) -> str:
        from .status import last_time
        plan = json.loads((self.work / PLAN).read_text()) if (self.work / PLAN).exists() else {"phases": []}
        phases = plan["phases"]
        path = self.work / "events.jsonl"
        events = [json.loads(x) for x in path.read_text().splitlines() if x.strip()] if path.exists() else []
        done, t, now = len(events), last_time(self.work), time.time()
        text = f"{self.name}: phase {min(done + 1, len(phases))}/{len(phases)}"
        if done < len(phases):
            text += f" ({phases[done]['what'].split(' (')[0]})"
        if t is None:
            return text
        self.seen = self.seen or (now, t)
        text += f", t = {t:.4g} s"
        wall0, t0 = self.seen
        if t > t0 and done < len(phases):
            in_phase = t - (events[-1]["t_end_s"] if events else t0)
            most = max(0.0, phases[done]["max_s"] - in_phase) + sum(p["max_s"] for p in phases[done + 1:])
            text += f", at most {clock((now - wall0) / (t - t0) * most)} left"
        return text


@contextmanager
def watch(name: str, work: Path, stream=sys.stderr, interval_s: float = 2.0):
    """Show the stage's progress line while the body runs (LAMMPS releases the GIL)."""
    if not wanted(stream):
        yield
        return
    stop, watcher = threading.Event(), Watcher(name, work)

    def loop():
        width = 0
        while not stop.wait(interval_s):
            try:
                text = watcher.line()
            except (OSError, ValueError, KeyError):
                continue
            stream.write("\r" + text.ljust(width))
            stream.flush()
            width = len(text)
        stream.write("\r" + " " * width + "\r")
        stream.flush()

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
