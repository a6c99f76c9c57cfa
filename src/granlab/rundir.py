"""Run directories: atomic writes, checksums and per-stage manifests (restart chain as data)."""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from granlab.errors import RunBusyError, RunDirError

LOCK_FILE = ".granlab.lock"   # who runs a stage in this run directory (held with flock while it runs)


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write to a temporary file beside ``path``, then rename: readers never see half a file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)   # mkstemp makes 0600; outputs are for everyone who may read the run
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def check_writable(path: Path) -> None:
    """Refuse, before anything runs, a run directory that cannot be written (read-only file system,
    no permission, disk full): a file is created and removed in it, or in its nearest existing
    parent when it does not exist yet."""
    where = path
    while not where.exists() and where != where.parent:
        where = where.parent
    try:
        fd, probe = tempfile.mkstemp(dir=where, prefix=".granlab-write-test.")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise RunDirError(cannot_write(path, exc)) from None


def cannot_write(path: Path, exc: OSError) -> str:
    """What to tell the user when a run directory cannot be written."""
    return (f"cannot write in {path}: {exc.strerror or exc}; make it writable (or free disk space), "
            f"or copy the run elsewhere (cp -a {path} NEW) and give --run NEW")


@contextlib.contextmanager
def hold_run(rundir: Path, stage: str):
    """Hold the run directory for this process while it runs ``stage``: a second granlab started
    on the same directory (two shells, a queue script and a resume) would clear the first one's
    scratch and write over its stages, so it is refused before it touches anything. The lock is
    the kernel's (flock), so a killed process leaves none behind; the file only says who held it."""
    with open(rundir / LOCK_FILE, "a+") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            held = fh.read().strip() or "another granlab process"
            raise RunBusyError(f"{rundir} is in use: {held}; wait for it to end ('granlab status --run "
                               f"{rundir}') or stop it, then run the same command again") from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"granlab pid {os.getpid()} running stage {stage} since "
                 f"{time.strftime('%Y-%m-%d %H:%M:%S')} ({' '.join(['granlab', *sys.argv[1:]])})\n")
        fh.flush()
        yield    # closing the file at the block's end lets the lock go


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def write_json(path: Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True, default=float) + "\n")


def read_json(path: Path) -> Any:
    with open(path) as fh:
        return json.load(fh)


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def digest(data: Any) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=float).encode()).hexdigest()[:16]


def diff_keys(a: dict, b: dict, where: str = "") -> list[str]:
    """Dotted keys whose values differ between two nested dicts."""
    out = []
    for k in sorted(set(a) | set(b)):
        key = f"{where}.{k}" if where else k
        va, vb = a.get(k), b.get(k)
        if isinstance(va, dict) and isinstance(vb, dict):
            out += diff_keys(va, vb, key)
        elif va != vb:
            out.append(f"{key} ({va!r} -> {vb!r})")
    return out


def link_stage(src_run: Path, dst_run: Path, name: str) -> None:
    """Hard-link a complete stage of one run directory into another (a copy where links are not
    possible): members of a sweep share a dry drop, replicas the stages before their disturbance.
    A stage the destination already has is left as it is."""
    if (dst_run / name / "stage.json").exists():
        return
    tmp = dst_run / f".{name}.link"
    shutil.rmtree(tmp, ignore_errors=True)

    def link(a, b):
        try:
            os.link(a, b)
        except OSError:
            shutil.copy2(a, b)
    dst_run.mkdir(parents=True, exist_ok=True)
    shutil.copytree(src_run / name, tmp, copy_function=link)
    os.replace(tmp, dst_run / name)

