"""The engines' files, read from their own headers: dumps ('dump custom', 'write_dump'), data files
of spheres (read_data / write_data) and the deck's history (fix print with its title line).
Every reader and writer of these files in granlab goes through here."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd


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


# ---- data files of spheres (atom_style sphere) -----------------------------------------------

@dataclass(frozen=True)
class SphereData:
    """The atoms of a data file, sorted by id: 'Atoms # sphere' rows (id type diameter density x y
    z) and their 'Velocities' rows (id vx vy vz wx wy wz)."""

    ids: np.ndarray
    types: np.ndarray
    diameter: np.ndarray
    density: np.ndarray
    position: np.ndarray        # (n, 3)
    velocity: np.ndarray        # (n, 3); zero where the file has no Velocities section
    omega: np.ndarray           # (n, 3)


def _section(text: str, title: str) -> list[str]:
    """The rows of one section of a data file (after its title line, up to the next title)."""
    lines = text.splitlines()
    start = next((k for k, ln in enumerate(lines) if ln.split("#")[0].strip() == title), None)
    if start is None:
        return []
    rows = []
    for ln in lines[start + 1:]:
        if ln.strip() and not ln.strip()[0].isdigit() and not ln.strip()[0] == "-":
            break
        if ln.strip():
            rows.append(ln)
    return rows


def read_sphere_data(text: str) -> SphereData:
    atoms = np.loadtxt(_section(text, "Atoms"), ndmin=2)
    atoms = atoms[np.argsort(atoms[:, 0])]
    vel_rows = _section(text, "Velocities")
    vel = np.loadtxt(vel_rows, ndmin=2) if vel_rows else np.zeros((len(atoms), 7))
    vel = vel[np.argsort(vel[:, 0])]
    return SphereData(atoms[:, 0].astype(int), atoms[:, 1].astype(int), atoms[:, 2], atoms[:, 3],
                      atoms[:, 4:7].copy(), vel[:, 1:4].copy(), vel[:, 4:7].copy())


def sphere_data(title: str, box: tuple[tuple[float, float], ...], types: int, atom_type, diameter,
                density: float, position, velocity) -> str:
    """A data file of spheres (atom_style sphere) with every atom at rest in spin."""
    (xlo, xhi), (ylo, yhi), (zlo, zhi) = box
    lines = [title, "", f"{len(diameter)} atoms", f"{types} atom types", "",
             f"{xlo!r} {xhi!r} xlo xhi", f"{ylo!r} {yhi!r} ylo yhi", f"{zlo!r} {zhi!r} zlo zhi", "",
             "Atoms # sphere", ""]
    lines += [f"{i + 1} {t} {d!r} {density!r} {x!r} {y!r} {z!r}"
              for i, (t, d, (x, y, z)) in enumerate(zip(atom_type, diameter, position))]
    lines += ["", "Velocities", ""]
    lines += [f"{i + 1} {vx!r} {vy!r} {vz!r} 0 0 0" for i, (vx, vy, vz) in enumerate(velocity)]
    return "\n".join(lines) + "\n"


def with_atom_types(text: str, types: int) -> str:
    """The same data file declaring ``types`` atom types (its header's 'N atom types' line)."""
    lines = text.splitlines(keepends=True)
    for k, line in enumerate(lines):
        words = line.split()
        if words[1:] == ["atom", "types"] and words[0].isdigit():
            lines[k] = line.replace(words[0], str(types), 1)
            return "".join(lines)
        if words[:1] == ["Atoms"]:
            break
    raise ValueError("a data file without its 'N atom types' header line")


# ---- the deck's history ----------------------------------------------------------------------

def history_header(path: Path) -> list[str]:
    """The column names of a history file: its first line, '# name name ...' (fix print title)."""
    with open(path) as fh:
        first = fh.readline()
    if not first.startswith("#"):
        raise ValueError(f"{path}: no '# column ...' title line at its top")
    return first.lstrip("# ").split()


def read_history(path: Path) -> pd.DataFrame:
    """The history rows under their title's names (title lines repeated by appending decks skip)."""
    names = history_header(path)
    return pd.read_csv(path, sep=r"\s+", comment="#", header=None, names=names)
