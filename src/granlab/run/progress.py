"""Progress of a running stage: on an interactive terminal one line kept up to date (phase
reached, simulated time, the measured wall time per simulated second, and what the phase's and
the stage's caps leave at that rate); in a log or CI one line as each phase ends (how and when
it ended). GRANLAB_PROGRESS=0 turns both off, =1 gives the terminal's line even without a
terminal."""

from __future__ import annotations

import json
import os
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

from granlab.chain.model import PLAN
from granlab.outputs.tables import ENDED, end_reason, last_time



def say(message: str) -> None:
    """A line of a chain's or a sweep's log, out at once (a pipe would hold it back), on stderr
    (stdout holds the results: --json)."""
    print(message, file=sys.stderr, flush=True)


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
            # the measured rate times what the caps leave: a phase ends earlier once at rest, so
            # the phase's own bound is given beside the stage's
            rate = (now - wall0) / (t - t0)
            phase_start = events[-1]["t_end_s"] if events else t0
            phase_left = max(0.0, phases[done]["max_s"] - (t - phase_start))
            stage_left = phase_left + sum(p["max_s"] for p in phases[done + 1:])
            text += (f", {clock(rate)} wall per simulated s; this phase at most {clock(rate * phase_left)}"
                     f" more, the stage at most {clock(rate * stage_left)} (phases end earlier once at rest)")
        return text


def phase_lines(name: str, work: Path, seen: int, started: float) -> tuple[list[str], int]:
    """A line for each phase that ended since the first ``seen`` (events.jsonl), and their count."""
    path = work / "events.jsonl"
    events = [json.loads(x) for x in path.read_text().splitlines() if x.strip()] if path.exists() else []
    lines = [f"{name}: {e['tag']} ended {ENDED[end_reason(e)]} at t = {e['t_end_s']:.4g} s "
             f"({clock(time.time() - started)} wall)" for e in events[seen:]]
    return lines, max(seen, len(events))


@contextmanager
def watch(name: str, work: Path, stream=sys.stderr, interval_s: float = 2.0):
    """Show the stage's progress while the body runs (LAMMPS releases the GIL)."""
    if os.environ.get("GRANLAB_PROGRESS") == "0":
        yield
        return
    if not wanted(stream):
        with phase_ends(name, work, stream, interval_s):
            yield
        return
    watcher, width = Watcher(name, work), [0]

    def show() -> None:
        try:
            text = watcher.line()
        except (OSError, ValueError, KeyError):
            return
        stream.write("\r" + text.ljust(width[0]))
        stream.flush()
        width[0] = len(text)

    def clear() -> None:
        stream.write("\r" + " " * width[0] + "\r")
        stream.flush()

    with every(interval_s, show, clear):
        yield


@contextmanager
def phase_ends(name: str, work: Path, stream, interval_s: float):
    """Without a terminal: a line as each phase of the stage ends."""
    rec = json.loads((work / "stage.json").read_text()) if (work / "stage.json").exists() else {}
    started = rec.get("started", time.time())    # the stage's start, not this deck's
    # a resumed stage's phases that ended before are not told again
    seen = [phase_lines(name, work, 0, started)[1]]

    def tell() -> None:
        try:
            lines, seen[0] = phase_lines(name, work, seen[0], started)
        except (OSError, ValueError, KeyError):
            return
        for text in lines:
            stream.write(text + "\n")
        stream.flush()

    with every(interval_s, tell, tell):
        yield


@contextmanager
def every(interval_s: float, tick, last):
    """tick() every interval_s in a thread while the body runs, last() once after it."""
    stop = threading.Event()

    def loop() -> None:
        while not stop.wait(interval_s):
            tick()

    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()
        last()
