"""The engines a stage's deck runs on, behind one protocol: run the deck in its directory (the log
is log.lammps for either, where status and report look) and name the engine's version."""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

from granlab.engines import lammps, liggghts
from granlab.engines.lammps import DONE_MARKER, Launch


class Engine(Protocol):
    name: str

    def run_stage_deck(self, stage: str, workdir: Path, deck: str, launch: Launch) -> None:
        """Run ``workdir/deck``; raise LammpsRunError with the engine's error line if it fails."""

    def version(self) -> str:
        """The engine and its version, as stage.json records it."""

    def launched(self, launch: Launch) -> str:
        """How a deck is launched on this engine, as stage.json and the log name it."""


class Lammps:
    """LAMMPS (the PyPI wheel): in-process on one rank, else mpiexec."""

    name = "lammps"

    def run_stage_deck(self, stage: str, workdir: Path, deck: str, launch: Launch) -> None:
        lammps.run_deck(stage, workdir, deck, launch)

    def version(self) -> str:
        return f"LAMMPS {lammps.lammps_version()}"

    def launched(self, launch: Launch) -> str:
        return launch.describe()


class Liggghts:
    """Debian's LIGGGHTS-PUBLIC 3.8 (one rank; the deck in its dialect: liggghts.dialect)."""

    name = "liggghts"

    def run_stage_deck(self, stage: str, workdir: Path, deck: str, launch: Launch) -> None:
        liggghts.run_deck(stage, workdir, deck, done=DONE_MARKER, log_name="log.lammps")

    def version(self) -> str:
        return liggghts.version()     # 'LIGGGHTS-PUBLIC 3.8.0'

    def launched(self, launch: Launch) -> str:
        return "liggghts, 1 rank"     # Debian's build runs serial, whatever --np says


ENGINES: dict[str, Engine] = {e.name: e for e in (Lammps(), Liggghts())}

