"""The bad-input corpus: every bad stage file in tests/data/bad and every bad command
line below is refused before LAMMPS starts, with a message naming the key or the mistake and
what is allowed, and an exit code from the documented set (README, granlab.cli)."""

from __future__ import annotations

import contextlib
import os
import subprocess
from pathlib import Path

import pytest

from conftest import DATA, granlab_cli

BAD = sorted((DATA / "bad").glob("*.toml"))


def expected(path: Path) -> str:
    return path.read_text().splitlines()[0].removeprefix("# expect:").strip()


@pytest.mark.parametrize("path", BAD, ids=[p.stem for p in BAD])
def test_bad_stage_file_is_refused_before_anything_runs(tmp_path, path):
    run = tmp_path / "a run with spaces and 'quotes'"
    proc = granlab_cli("run", "lwd", "--run", str(run), "--config", str(path))
    assert proc.returncode == 2, proc.stderr
    assert expected(path) in proc.stderr
    assert not run.exists() or not any(run.glob("lwd-*"))   # no stage started


COMMANDS = [
    (["stage", "lwd-load", "--run", "{run}"], 4, "needs lwd-plate, which is missing"),
    (["run", "lwd", "--run", "{run}", "--np", "0"], 2, "--np 0: need at least 1 MPI rank"),
    (["stage", "lwd-load", "--run", "{run}", "--extend", "-1"], 2, "--extend -1.0: give a positive number"),
    (["stage", "lwd-lift", "--run", "{run}"], 2, "invalid choice: 'lwd-lift'"),
    (["run", "lwd", "--run", "{run}", "--preset", "huge"], 2, "invalid choice: 'huge'"),
    (["run", "lwd", "--run", "{run}", "--set", "plate.mass_kg"], 2, "--set 'plate.mass_kg': expected section.key=value"),
    (["status", "--run", "{run}"], 2, "is not a granlab run directory"),
    (["crosscheck", "--out", "{run}", "--dt-us", "-1"], 2, "time steps must be > 0"),
    (["crosscheck", "--out", "{run}", "--moist-bed-s", "0.5"], 2, "add liggghts to --engines"),
]


@pytest.mark.parametrize("args,code,message", COMMANDS, ids=[" ".join(c[0][:2]) + f" {i}" for i, c in
                                                            enumerate(COMMANDS)])
def test_bad_command_line_is_refused_with_a_documented_exit_code(tmp_path, args, code, message):
    run = tmp_path / "run"
    proc = granlab_cli(*[a.format(run=run) for a in args])
    assert proc.returncode == code, proc.stderr
    assert message in proc.stderr
    assert not any(run.glob("lwd-*")) if run.exists() else True


def corpus() -> list[tuple[str, str]]:
    """(key, value) for every key of the LWD configuration: inf, nan and an out-of-range value,
    from the key specifications (config.describe); a word for keys of choices."""
    from granlab.config.chain import LwdConfig, describe
    cases = []
    for row in describe(LwdConfig):
        key, default = row["key"], row["default"]
        if isinstance(default, bool):
            cases.append((key, "maybe"))
        elif isinstance(default, str):
            cases.append((key, "no-such-choice"))
        else:
            wrap = (lambda v: f"[{v}]") if isinstance(default, tuple) else (lambda v: v)
            cases += [(key, wrap("inf")), (key, wrap("-inf")), (key, wrap("nan"))]
            low, high = _bounds(key)
            if high is not None and high != float("inf"):
                cases.append((key, wrap(repr(2 * high + 1))))
            elif low is not None:
                cases.append((key, wrap(repr(low - 1))))
    return cases


def _bounds(key: str) -> tuple:
    from dataclasses import fields
    from granlab.config.chain import LwdConfig
    section, name = key.split(".")
    cls = next(f.default_factory for f in fields(LwdConfig) if f.name == section)
    meta = next(f.metadata for f in fields(cls) if f.name == name)
    return meta.get("low"), meta.get("high")


def checksums(root: Path) -> dict[str, str]:
    import hashlib
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_every_bad_value_of_every_key_leaves_a_finished_run_as_it_was(tmp_path, tiny_run, capsys):
    import shutil
    from granlab.cli import main
    src, _ = tiny_run
    run = tmp_path / "finished"
    shutil.copytree(src, run)
    before = checksums(run)
    cases = corpus()
    assert len(cases) > 250
    for key, value in cases:
        code = main(["run", "lwd", "--run", str(run), "--set", f"{key}={value}"])
        err = capsys.readouterr().err
        assert code == 2, (key, value, err)
        assert key.split(".")[-1] in err, (key, value, err)
    assert checksums(run) == before


@contextlib.contextmanager
def read_only(path: Path):
    """``path`` read-only for this process: a read-only bind mount over it as root (who ignores
    permission bits), its write permission removed otherwise."""
    if os.geteuid() == 0:
        if subprocess.run(["mount", "--bind", "-o", "ro", str(path), str(path)], capture_output=True).returncode:
            pytest.skip("cannot make a read-only bind mount here")
        try:
            yield
        finally:
            subprocess.run(["umount", str(path)], check=True)
        return
    modes = {p: p.stat().st_mode for p in [path, *path.rglob("*")]}
    for p in modes:
        p.chmod(modes[p] & ~0o222)
    try:
        yield
    finally:
        for p, mode in modes.items():
            p.chmod(mode)


@pytest.mark.parametrize("command", [["run", "lwd", "--run"], ["stage", "lwd-load", "--run"], ["report"],
                                     ["report", "--run"]])
def test_a_read_only_run_directory_is_refused_with_a_message_and_left_as_it_was(tmp_path, tiny_run, command):
    import shutil
    src, _ = tiny_run
    run = tmp_path / "finished"
    shutil.copytree(src, run)
    before = checksums(run)
    with read_only(run):
        proc = granlab_cli(*command, str(run))
    assert proc.returncode == 10, proc.stderr
    assert f"cannot write in {run}" in proc.stderr and "Traceback" not in proc.stderr
    assert checksums(run) == before


def test_a_run_directory_in_use_by_another_granlab_is_refused_and_left_as_it_was(tmp_path):
    from granlab.rundir import hold_run
    run = tmp_path / "busy"
    run.mkdir()
    with hold_run(run, "lwd-drop"):
        before = checksums(run)
        proc = granlab_cli("run", "lwd", "--run", str(run), "--config", str(DATA / "tiny.toml"))
        assert checksums(run) == before     # no config.json, no stage, no scratch
    assert proc.returncode == 11, proc.stderr
    assert f"{run} is in use: granlab pid {os.getpid()} running stage lwd-drop" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_a_killed_run_leaves_no_lock_behind(tmp_path):
    import signal
    import sys

    from granlab.errors import RunBusyError
    from granlab.rundir import hold_run
    script = ("import sys, time; from pathlib import Path; from granlab.rundir import hold_run\n"
              "with hold_run(Path(sys.argv[1]), 'lwd-load'):\n"
              "    print('held', flush=True); time.sleep(120)")
    holder = subprocess.Popen([sys.executable, "-c", script, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(RunBusyError, match=f"granlab pid {holder.pid} running stage lwd-load"), \
                hold_run(tmp_path, "lwd-load"):
            pass
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    with hold_run(tmp_path, "lwd-load"):
        assert f"granlab pid {os.getpid()}" in (tmp_path / ".granlab.lock").read_text()
