"""A variant on another run's bed (granlab run --from RUN/STAGE): that run's stages taken as they
were made, the rest of the chain run with its configuration changed (report 9.5.1: which of the
two codes' differences moves the result, on the same seated bed)."""

from __future__ import annotations

import json
import os

import pytest

from conftest import granlab_cli


def record(path):
    return json.loads(path.read_text())


@pytest.fixture(scope="module")
def variant(tiny_run, tmp_path_factory):
    """The tiny run's seated plate loaded under DEMP-3D's tangential rule."""
    rundir, _ = tiny_run
    new = tmp_path_factory.mktemp("variant") / "demp"
    proc = granlab_cli("run", "lwd", "--run", str(new), "--from", f"{rundir}/lwd-plate",
                       "--set", "contact.tangential_rule=demp")
    assert proc.returncode == 0, proc.stderr
    return rundir, new, proc


def test_a_variant_takes_the_other_runs_stages_as_they_were_made(variant):
    rundir, new, _ = variant
    for name in ("lwd-drop", "lwd-compact", "lwd-plate"):
        assert os.path.samefile(new / name / "final.restart", rundir / name / "final.restart")
        assert record(new / name / "stage.json") == record(rundir / name / "stage.json")
    assert record(new / "config.json")["from"] == {"run": str(rundir.resolve()), "stage": "lwd-plate",
                                                   "stages": ["lwd-drop", "lwd-compact", "lwd-plate"],
                                                   "changes": ["contact.tangential_rule ('memo' -> 'demp')"]}


def test_a_variants_later_stages_run_with_its_change_and_say_so(variant):
    rundir, new, _ = variant
    load = record(new / "lwd-load" / "stage.json")
    assert load["contact_law"].endswith("tangential demp") and "demp" not in record(rundir / "lwd-load" / "stage.json")["contact_law"]
    assert load["started_from"] == f"{rundir.resolve()}/lwd-plate"
    assert load["changed_from_parent"] == ["contact.tangential_rule ('memo' -> 'demp')"]
    assert load["parent_final_restart_sha256"] == record(rundir / "lwd-plate" / "stage.json")["final_restart_sha256"]
    assert "delta_um" in record(new / "summary.json")


def test_a_variant_run_again_runs_nothing_and_its_status_names_its_start(variant):
    rundir, new, _ = variant
    before = (new / "lwd-load" / "final.restart").stat().st_mtime_ns
    again = granlab_cli("run", "lwd", "--run", str(new))
    assert again.returncode == 0, again.stderr
    assert again.stderr.count("complete, skipped") == 4
    assert (new / "lwd-load" / "final.restart").stat().st_mtime_ns == before
    status = granlab_cli("status", "--run", str(new))
    assert status.returncode == 0 and f"  from {rundir.resolve()}/lwd-plate:" in status.stdout


def test_a_variants_replicas_disturb_its_load_on_the_same_bed(tiny_run, tmp_path):
    rundir, _ = tiny_run
    new = tmp_path / "demp"
    proc = granlab_cli("run", "lwd", "--run", str(new), "--from", f"{rundir}/lwd-plate", "--set",
                       "contact.tangential_rule=demp", "--replicas", "2")
    assert proc.returncode == 0, proc.stderr
    copy = new / "replicas" / "r02"
    assert os.path.samefile(copy / "lwd-plate" / "final.restart", rundir / "lwd-plate" / "final.restart")
    load = record(copy / "lwd-load" / "stage.json")
    assert load["contact_law"].endswith("tangential demp") and load["inputs"]["replica"]["seed"] == 2
    assert record(new / "summary.json")["replicas"]["count"] == 2


def test_from_the_last_stage_or_with_replicas_is_refused_before_anything_is_written(tiny_run, tmp_path):
    rundir, _ = tiny_run
    for extra, said in (([f"{rundir}/lwd-load"], "stages before its last"), ([f"{rundir}/nowhere"], "one of its stages"),
                        ([f"{rundir}/lwd-plate", "--replicas", "3", "--replica-mode", "seeds"], "share its bed"),
                        ([f"{rundir}/lwd-plate", "--replicas", "3", "--replicas-from", "lwd-plate"], "after lwd-plate")):
        proc = granlab_cli("run", "lwd", "--run", str(tmp_path / "new"), "--from", *extra)
        assert proc.returncode == 2 and said in proc.stderr, proc.stderr
        assert not (tmp_path / "new").exists()


def test_from_a_stage_that_is_not_complete_is_refused(tiny_run, tmp_path):
    rundir, _ = tiny_run
    source = tmp_path / "source"
    source.mkdir()
    (source / "config.json").write_text((rundir / "config.json").read_text())
    proc = granlab_cli("run", "lwd", "--run", str(tmp_path / "new"), "--from", f"{source}/lwd-compact")
    assert proc.returncode == 4 and "lwd-drop is not complete" in proc.stderr, proc.stderr


def test_a_variant_directory_is_not_reused_from_another_start(variant):
    rundir, new, _ = variant
    proc = granlab_cli("run", "lwd", "--run", str(new), "--from", f"{rundir}/lwd-compact")
    assert proc.returncode == 2 and f"was made from {rundir.resolve()}/lwd-plate" in proc.stderr, proc.stderr
