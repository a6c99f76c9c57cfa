"""One error hierarchy; each class carries the CLI exit code documented in the README."""

from __future__ import annotations

import re


def without_source(line: str) -> str:
    """An engine's error line without the source file and line it names ("(src/modify.cpp:948)"):
    what the user reads is the error and the keys to change; the log keeps the whole line."""
    return re.sub(r"\s*\([^()]*\.(?:cpp|h):\d+\)", "", line)


class GranlabError(Exception):
    """Base of granlab's errors; ``exit_code`` is what the CLI returns."""

    exit_code = 1


class ConfigError(GranlabError):
    """A stage file, override or command line is invalid (nothing was run)."""

    exit_code = 2


class EngineMissing(GranlabError):
    """LAMMPS, MPI or the C++ compiler needed for the plugin is not available."""

    exit_code = 3


class StageOrderError(GranlabError):
    """A stage's parent is missing, unfinished or was made with other parameters."""

    exit_code = 4


class LammpsRunError(GranlabError):
    """LAMMPS stopped with an error; carries the stage name and the LAMMPS error line."""

    exit_code = 5

    def __init__(self, stage: str, error_line: str, log_path: str, engine: str = "LAMMPS"):
        super().__init__(f"stage {stage}: {engine} failed: {without_source(error_line)} (log: {log_path})")
        self.stage, self.error_line, self.log_path, self.engine = stage, error_line, log_path, engine


class InstabilityError(GranlabError):
    """The simulation became unstable (lost particles, NaN, deep overlaps)."""

    exit_code = 6


class OutputError(GranlabError):
    """A stage's outputs are missing or do not parse."""

    exit_code = 7


class RunDirError(GranlabError):
    """The run directory cannot be written (read-only file system, no permission, disk full)."""

    exit_code = 10


class RunBusyError(GranlabError):
    """Another granlab process is running a stage in the same run directory (nothing was run)."""

    exit_code = 11
