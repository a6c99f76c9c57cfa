"""LAMMPS and LIGGGHTS dump files ('dump custom', 'write_dump'), read from their headers: every
reader of particle dumps in granlab goes through here."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Frame:
    """One frame of a dump: its header and its atom rows, columns as the ATOMS line names them."""

    timestep: int | None
    time: float | None                      # with dump_modify time yes
    box: tuple[tuple[float, float], ...]    # (lo, hi) per direction, as the header gives them
    columns: tuple[str, ...]
    rows: np.ndarray                        # one row per atom

    def column(self, name: str) -> np.ndarray:
        return self.rows[:, self.columns.index(name)]

    def columns_of(self, *names: str) -> np.ndarray:
        return self.rows[:, [self.columns.index(n) for n in names]]


def frames(path: Path) -> list[Frame]:
    """Every frame of a dump file."""
    lines = Path(path).read_text().splitlines()
    out, k = [], 0
    timestep = time = None
    box: list[tuple[float, float]] = []
    while k < len(lines):
        line = lines[k]
        if line.startswith("ITEM: TIMESTEP"):
            timestep, k = int(lines[k + 1]), k + 2
        elif line.startswith("ITEM: TIME"):
            time, k = float(lines[k + 1]), k + 2
        elif line.startswith("ITEM: NUMBER OF ATOMS"):
            k += 2
        elif line.startswith("ITEM: BOX BOUNDS"):
            box = [tuple(map(float, lines[k + 1 + d].split()[:2])) for d in range(3)]
            k += 4
        elif line.startswith("ITEM: ATOMS"):
            columns = tuple(line.split()[2:])
            end = k + 1
            while end < len(lines) and not lines[end].startswith("ITEM:"):
                end += 1
            rows = np.array([ln.split() for ln in lines[k + 1:end] if ln.strip()], dtype=float).reshape(-1, len(columns))
            out.append(Frame(timestep, time, tuple(box), columns, rows))
            timestep = time = None
            k = end
        else:
            k += 1
    return out


def last_frame(path: Path) -> Frame:
    found = frames(path)
    if not found:
        raise ValueError(f"{path}: no ITEM: ATOMS frame in it")
    return found[-1]
