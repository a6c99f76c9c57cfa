"""The LAMMPS boundary: how LAMMPS is found, launched and judged.

Nothing outside this module knows how LAMMPS is started (in-process through
the ``lammps`` Python module, or ``mpiexec -n N lmp`` from the wheels) or how
its failures look. Decks are rendered to text elsewhere (``engines/decks.py``); this
module runs a deck in a directory and either returns or raises
``LammpsRunError`` with the stage name and LAMMPS's own error line.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import os
import re
import select
import signal
import subprocess
import sys
import threading
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from granlab.engines.process import run_group
from granlab.errors import EngineMissing, LammpsRunError

DONE_MARKER = "GRANLAB_DECK_DONE"
INTERRUPTED = "granlab: interrupted; run the same command again to continue"
STOP_SIGNALS = {int(signal.SIGINT), int(signal.SIGTERM)}
LAMMPS_WHEEL_VERSION = "2025.7.22.4.0"


@functools.cache
def mpich_lib_dir() -> Path:
    """Directory of the MPICH wheel's libmpi.so.12, which liblammps.so needs."""
    try:
        files = metadata.files("mpich") or []
    except metadata.PackageNotFoundError:
        raise EngineMissing("the MPICH wheel is not installed; install granlab with pip "
                            "(it depends on lammps[mpi])") from None
    for f in files:
        if f.name == "libmpi.so.12":
            return Path(f.locate()).parent
    raise EngineMissing("the MPICH wheel has no libmpi.so.12; reinstall 'lammps[mpi]'")


@functools.cache
def mpich_bin(name: str) -> Path:
    for f in metadata.files("mpich") or []:
        if f.name == name and "bin" in f.parts:
            return Path(f.locate()).resolve()
    raise EngineMissing(f"the MPICH wheel has no {name}; reinstall 'lammps[mpi]'")


@functools.cache
def lammps_dir() -> Path:
    """The lammps wheel's package directory (liblammps.so, lmp, include/)."""
    try:
        dist = metadata.distribution("lammps")
    except metadata.PackageNotFoundError:
        raise EngineMissing("the LAMMPS wheel is not installed; pip install 'lammps[mpi]=="
                            f"{LAMMPS_WHEEL_VERSION}'") from None
    return Path(dist.locate_file("lammps")).resolve()


def lmp_binary() -> Path:
    return lammps_dir() / "lmp"


def include_dir() -> Path:
    return lammps_dir() / "include" / "lammps"


def engine_env() -> dict[str, str]:
    """Environment for a LAMMPS child process: the MPICH library on the loader path."""
    env = dict(os.environ)
    paths = [str(mpich_lib_dir())] + [p for p in env.get("LD_LIBRARY_PATH", "").split(":") if p]
    env["LD_LIBRARY_PATH"] = ":".join(paths)
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


@functools.cache
def _preload_mpi() -> None:
    # liblammps.so has no rpath to the MPICH wheel: load libmpi globally first
    ctypes.CDLL(str(mpich_lib_dir() / "libmpi.so.12"), mode=ctypes.RTLD_GLOBAL)


def lammps_module():
    """The ``lammps`` Python module, importable without LD_LIBRARY_PATH."""
    _preload_mpi()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import lammps  # noqa: PLC0415  (heavy: import only where used)

    return lammps


@functools.cache
def lammps_version() -> str:
    """LAMMPS's version line, e.g. '22 Jul 2025 - Update 4'."""
    out = subprocess.run([str(lmp_binary()), "-h"], env=engine_env(), capture_output=True, text=True,
                         check=False).stdout
    m = re.search(r"Simulator - (.+)", out)
    return m.group(1).strip() if m else "unknown"


def plugin_version_string() -> str:
    """The string LAMMPS compares with a plugin's version ('22 Jul 2025')."""
    return lammps_version().split(" - ")[0]


@dataclass(frozen=True)
class Launch:
    """How to start LAMMPS: ``np`` MPI ranks (1 = in-process Python module)."""

    np: int = 1
    in_process: bool = True

    def describe(self, engine: str = "lammps") -> str:
        if engine == "liggghts":
            return "liggghts, 1 rank"
        return "in-process lammps module" if self.np == 1 and self.in_process else f"mpiexec -n {self.np} lmp"


def error_line(log_text: str) -> str:
    """LAMMPS's first 'ERROR' line (with its 'Last input line' when present)."""
    lines = log_text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("ERROR"):
            nxt = lines[i + 1] if i + 1 < len(lines) and lines[i + 1].startswith("Last input line") else ""
            return f"{line.strip()} {nxt.strip()}".strip()
    return ""


def run_deck(stage: str, workdir: Path, deck: str, launch: Launch) -> None:
    """Run ``workdir/deck`` with ``workdir`` as the current directory; log to log.lammps."""
    log = workdir / "log.lammps"
    if launch.np == 1 and launch.in_process:
        _run_in_process(stage, workdir, deck, log)
    else:
        _run_mpiexec(stage, workdir, deck, log, launch.np)
    text = log.read_text(errors="replace") if log.exists() else ""
    if DONE_MARKER not in text:
        raise LammpsRunError(stage, error_line(text) or "deck ended without its completion marker", str(log))


def run_commands(commands: str, workdir: Path):
    """Run LAMMPS commands in-process with ``workdir`` as the current directory (its log there);
    return the open instance, for extraction (cross-checks, tests). The caller closes it."""
    lmp = lammps_module().lammps(cmdargs=["-log", str(workdir / "log.lammps"), "-screen", "none", "-nocite"])
    cwd = os.getcwd()
    os.chdir(workdir)
    try:
        lmp.commands_string(commands)
    finally:
        os.chdir(cwd)
    return lmp


@contextlib.contextmanager
def interrupts_end_the_process():
    """While LAMMPS runs in this process, Ctrl-C or kill (SIGINT, SIGTERM) end the process at
    once with exit code 130: Python runs its signal handlers only between its own instructions,
    never inside a LAMMPS run that may take hours. What the stage has written stays as a kill
    leaves it (checkpoints, the scratch directory): the same command resumes. The signal's
    number reaches a watcher thread through Python's wake-up descriptor, whichever thread the
    kernel delivered it to."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handlers = {sig: signal.getsignal(sig) for sig in STOP_SIGNALS}
    for sig, handler in handlers.items():
        if handler in (signal.SIG_DFL, signal.SIG_IGN, None):
            signal.signal(sig, signal.default_int_handler)
    read_end, write_end = os.pipe()
    os.set_blocking(write_end, False)
    old_fd = signal.set_wakeup_fd(write_end, warn_on_full_buffer=False)
    done = threading.Event()

    def watch() -> None:
        while not done.is_set():
            if select.select([read_end], [], [], 0.2)[0] and STOP_SIGNALS & set(os.read(read_end, 64)):
                print(INTERRUPTED, file=sys.stderr, flush=True)
                os._exit(130)

    watcher = threading.Thread(target=watch, name="granlab-interrupts", daemon=True)
    watcher.start()
    try:
        yield
    finally:
        done.set()
        watcher.join()
        signal.set_wakeup_fd(old_fd)
        os.close(read_end)
        os.close(write_end)
        for sig, handler in handlers.items():
            if handler is not None:
                signal.signal(sig, handler)


def _run_in_process(stage: str, workdir: Path, deck: str, log: Path) -> None:
    lammps = lammps_module()
    cwd = os.getcwd()
    os.chdir(workdir)
    lmp = None
    try:
        # the signals blocked first: threads MPI starts with LAMMPS inherit the block
        with interrupts_end_the_process():
            lmp = lammps.lammps(cmdargs=["-log", log.name, "-screen", "none", "-nocite"])
            lmp.file(deck)
    except Exception as exc:  # LAMMPS raises its own exception type with the error text
        text = log.read_text(errors="replace") if log.exists() else ""
        raise LammpsRunError(stage, error_line(text) or str(exc).strip(), str(log)) from None
    finally:
        if lmp is not None:
            lmp.close()
        os.chdir(cwd)


def _run_mpiexec(stage: str, workdir: Path, deck: str, log: Path, np: int) -> None:
    cmd = [str(mpich_bin("mpiexec")), "-n", str(np), str(lmp_binary()), "-in", deck, "-log", log.name,
           "-screen", "none", "-nocite"]
    proc = run_group(cmd, cwd=workdir, env=engine_env())
    if proc.returncode != 0:
        text = log.read_text(errors="replace") if log.exists() else ""
        msg = error_line(text) or error_line(proc.stdout) or (proc.stderr.strip().splitlines() or ["?"])[-1]
        raise LammpsRunError(stage, f"{msg} (exit code {proc.returncode})", str(log))
