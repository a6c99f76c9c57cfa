"""The LAMMPS boundary: how LAMMPS is found, launched and judged.

Nothing outside this module knows how LAMMPS is started (in-process through
the ``lammps`` Python module, or ``mpiexec -n N lmp`` from the wheels; or a site's
own build, GRANLAB_LMP, under its MPI launcher, GRANLAB_MPIEXEC) or how its
failures look. Decks are rendered to text elsewhere (``engines/decks.py``); this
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
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import warnings
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from granlab.engines.process import run_group
from granlab.errors import ConfigError, EngineMissing, LammpsRunError

DONE_MARKER = "GRANLAB_DECK_DONE"
INTERRUPTED = "granlab: interrupted; run the same command again to continue"
STOP_SIGNALS = {int(signal.SIGINT), int(signal.SIGTERM)}
LAMMPS_WHEEL_VERSION = "2025.7.22.4.0"
LMP_ENV = "GRANLAB_LMP"                # a LAMMPS executable that is not the wheel's (a site's build)
LAUNCHER_ENV = "GRANLAB_MPIEXEC"       # its MPI launcher and arguments ('mpiexec', 'srun --mpi=pmix'); -n N follows
INCLUDE_ENV = "GRANLAB_LMP_INCLUDE"    # that build's headers, for granlab's plugin
MPICXX_ENV = "GRANLAB_MPICXX"          # the C++ compiler wrapper of its MPI
# GRANULAR: pair granular and fix wall/gran; PLUGIN: the plugin command that loads granlab's own styles
NEEDED_PACKAGES = ("GRANULAR", "PLUGIN")
HOST_ONLY = ("KOKKOS", "GPU")           # accelerator packages whose styles granlab does not use
# LAMMPS's switches that turn styles into accelerated variants: granlab's own styles have none
SUFFIX_SWITCHES = ("-sf", "-suffix", "-k", "-kokkos", "-pk", "-package")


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


@dataclass(frozen=True)
class Build:
    """The LAMMPS executable granlab runs: the wheel's, or the one GRANLAB_LMP names."""

    lmp: Path
    version: str                       # its version line, e.g. '22 Jul 2025 - Update 4'
    packages: tuple[str, ...]          # its installed packages (lmp -h)
    system: bool                       # not the wheel's: launched by GRANLAB_MPIEXEC, never in-process

    @property
    def host_only(self) -> tuple[str, ...]:
        return tuple(p for p in HOST_ONLY if p in self.packages)


def described(lmp: Path, env: dict[str, str]) -> tuple[str, tuple[str, ...]]:
    """Version line and installed packages from ``lmp -h``."""
    try:
        proc = subprocess.run([str(lmp), "-h"], env=env, capture_output=True, text=True, check=False)
    except OSError as exc:
        raise EngineMissing(f"{lmp}: cannot be run ({exc})") from None
    out = proc.stdout
    m = re.search(r"Simulator - (.+)", out)
    if m is None:
        said = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        raise EngineMissing(f"{lmp} -h did not run as LAMMPS does ({said}); set up that build's environment "
                            "first (its modules, LD_LIBRARY_PATH)")
    block = re.search(r"Installed packages:\s*\n(.*?)\n\s*\n", out, re.S)
    return m.group(1).strip(), tuple(block.group(1).split() if block else ())


@functools.cache
def build() -> Build:
    """The build granlab runs, checked: a site's (GRANLAB_LMP) must have GRANULAR and PLUGIN."""
    given = os.environ.get(LMP_ENV)
    if not given:
        lmp = lammps_dir() / "lmp"
        return Build(lmp, *described(lmp, wheel_env()), system=False)
    found = shutil.which(given)
    if found is None:
        raise EngineMissing(f"{LMP_ENV}={given}: no such LAMMPS executable; give the path of the site's lmp "
                            f"(or unset {LMP_ENV} to use the wheel's)")
    lmp = Path(found).resolve()
    site_launcher()
    version, packages = described(lmp, system_env())
    missing = [p for p in NEEDED_PACKAGES if p not in packages]
    if missing:
        raise EngineMissing(f"{LMP_ENV}={given} is LAMMPS {version} without the {' and '.join(missing)} "
                            f"package{'s' if len(missing) > 1 else ''} granlab needs (GRANULAR: pair granular and "
                            "fix wall/gran; PLUGIN: the plugin command that loads granlab's pair style and fixes); "
                            "build LAMMPS with -D PKG_GRANULAR=on -D PKG_PLUGIN=on, or unset "
                            f"{LMP_ENV} to use the wheel's")
    found = Build(lmp, version, packages, system=True)
    if found.host_only:
        warnings.warn(f"{LMP_ENV}: this LAMMPS has {', '.join(found.host_only)}; granlab's pair granlab/hill and its "
                      "fixes run on the host CPU (granlab gives LAMMPS no -sf or -k suffix)")
    return found


def lmp_binary() -> Path:
    return build().lmp


def include_dir() -> Path:
    """The headers granlab's plugin is compiled against: the wheel's, or the site build's
    (GRANLAB_LMP_INCLUDE; else the src/ beside a CMake build directory, or its install prefix's
    include/lammps)."""
    b = build()
    if not b.system:
        return lammps_dir() / "include" / "lammps"
    given = os.environ.get(INCLUDE_ENV)
    # a CMake build directory beside src/, or an install prefix (PREFIX/bin/lmp, PREFIX/include/lammps)
    candidates = [Path(given)] if given else [b.lmp.parent.parent / "src", b.lmp.parent.parent / "include" / "lammps"]
    for c in candidates:
        if all((c / h).exists() for h in ("lammps.h", "pair.h", "fix.h", "neigh_list.h")):
            return c
    raise EngineMissing(f"{LMP_ENV}: no LAMMPS headers (lammps.h, pair.h, fix.h, neigh_list.h) found for {b.lmp} (tried "
                        f"{', '.join(map(str, candidates))}); set {INCLUDE_ENV} to the build's src/ directory")


def wheel_env() -> dict[str, str]:
    env = dict(os.environ)
    paths = [str(mpich_lib_dir())] + [p for p in env.get("LD_LIBRARY_PATH", "").split(":") if p]
    env["LD_LIBRARY_PATH"] = ":".join(paths)
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def system_env() -> dict[str, str]:
    """A site build's environment as the user set it up (its modules, its MPI), nothing of the wheels."""
    env = dict(os.environ)
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def engine_env() -> dict[str, str]:
    """Environment for a LAMMPS child process: the wheel's MPICH library on the loader path, or
    the site build's own environment."""
    return system_env() if build().system else wheel_env()


def site_launcher() -> list[str]:
    """GRANLAB_MPIEXEC as arguments; a LAMMPS accelerator switch in it is refused."""
    given = shlex.split(os.environ.get(LAUNCHER_ENV, "mpiexec"))
    suffix = [t for t in given if t in SUFFIX_SWITCHES]
    if suffix:
        raise ConfigError(f"{LAUNCHER_ENV}: {' '.join(suffix)} is a LAMMPS switch for accelerated styles "
                          "(KOKKOS, GPU, OPENMP); granlab's pair granlab/hill and fixes run on the host and have "
                          f"no such variants: leave it out ({LAUNCHER_ENV} is the MPI launcher only)")
    return given


def launcher(np: int) -> list[str]:
    """The MPI launcher of ``np`` ranks: the MPICH wheel's mpiexec, or GRANLAB_MPIEXEC for a site build."""
    if build().system:
        return [*site_launcher(), "-n", str(np)]
    return [str(mpich_bin("mpiexec")), "-n", str(np)]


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


def lammps_version() -> str:
    """LAMMPS's version line, e.g. '22 Jul 2025 - Update 4'."""
    return build().version


def plugin_version_string() -> str:
    """The string LAMMPS compares with a plugin's version ('22 Jul 2025')."""
    return lammps_version().split(" - ")[0]


@dataclass(frozen=True)
class Launch:
    """How to start LAMMPS: ``np`` MPI ranks (1 = in-process Python module)."""

    np: int = 1
    in_process: bool = True

    def describe(self) -> str:
        """How LAMMPS is launched: in-process, the wheel's mpiexec, or a site's launcher and build."""
        if build().system:
            return f"{shlex.join(launcher(self.np))} {build().lmp} (LAMMPS {build().version})"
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
    if launch.np == 1 and launch.in_process and not build().system:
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
    cmd = [*launcher(np), str(lmp_binary()), "-in", deck, "-log", log.name, "-screen", "none", "-nocite"]
    proc = run_group(cmd, cwd=workdir, env=engine_env())
    if proc.returncode != 0:
        text = log.read_text(errors="replace") if log.exists() else ""
        msg = error_line(text) or error_line(proc.stdout) or (proc.stderr.strip().splitlines() or ["?"])[-1]
        raise LammpsRunError(stage, f"{msg} (exit code {proc.returncode})", str(log))
