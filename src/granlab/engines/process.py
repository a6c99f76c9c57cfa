"""An engine's process: started in granlab's process group, stopped on an interrupt."""

from __future__ import annotations

import signal
import subprocess


def run_group(cmd: list[str], **kw) -> subprocess.CompletedProcess:
    """Run an engine command, its output captured; on an interrupt (Ctrl-C, kill) or any error
    here the engine is stopped (mpiexec passes the signal on to every rank), then the interrupt
    goes on. The engine stays in granlab's process group: a kill of the group (kill -9 -PGID)
    reaches it too."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)
    try:
        out, err = proc.communicate()
    except BaseException:
        stop(proc)
        raise
    return subprocess.CompletedProcess(cmd, proc.returncode, out, err)


def stop(proc: subprocess.Popen, grace_s: float = 5.0) -> None:
    """SIGTERM to the engine, SIGKILL if it is still there after grace_s."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            proc.send_signal(sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=grace_s)
            return
        except subprocess.TimeoutExpired:
            continue
