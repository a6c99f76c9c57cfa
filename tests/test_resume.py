"""A stage killed with kill -9 between impacts continues from its last impact restart."""

from __future__ import annotations

import glob
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

from conftest import DATA, TINY, TINY_DCP, run_lammps
from granlab.config.chain import load_config
from granlab.engines.plugin import plugin_path
from granlab.chain.model import BED_DUMP, Scene
from granlab.chain.deck import prepare
from granlab.chain.registry import STAGES
from granlab.run.manifest import dropped_bed, manifest, stage_scene
from granlab.run.provenance import deck_sha256, source_commit
from granlab.run.runs import resolve_config


def kill_after(cmd: list[str], pattern: str, linger_s: float) -> None:
    """Start cmd, kill -9 its process group linger_s after a file matching pattern appears."""
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 300
        while not glob.glob(pattern):
            assert proc.poll() is None and time.time() < deadline
            time.sleep(0.05)
        time.sleep(linger_s)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def test_killed_compaction_resumes_after_its_last_completed_impact(tmp_path):
    run = tmp_path / "run"
    subprocess.run([sys.executable, "-m", "granlab", "stage", "dcp-drop", "--run", str(run), "--config",
                    str(TINY_DCP)], check=True, capture_output=True)
    cmd = [sys.executable, "-m", "granlab", "stage", "dcp-compact", "--run", str(run)]
    kill_after(cmd, f"{run}/.dcp-compact.*/impact_1.restart", 0.3)  # into the second impact
    assert not (run / "dcp-compact").exists()
    # as if the kill had cut the next event line while LAMMPS wrote it
    with open(glob.glob(f"{run}/.dcp-compact.*/events.jsonl")[0], "a") as fh:
        fh.write('{"event": "phase_end", "phase": 2, "ta')
    subprocess.run(cmd, check=True, capture_output=True)
    man = json.loads((run / "dcp-compact" / "stage.json").read_text())
    assert man["status"] == "complete"
    assert man["resumed_after_phases"] >= 1
    assert [e["phase"] for e in man["events"]] == [1, 2, 3]  # 2 drops and the settling, once each
    assert not glob.glob(f"{run}/.dcp-compact.*")
    times = [float(line.split()[1]) for line in (run / "dcp-compact" / "history.txt").read_text().splitlines()
             if not line.startswith("#")]
    assert times == sorted(times)  # the cut history continues without a repeated stretch


def drop_cmd(stage: str, run, config, checkpoint_s: float, min_s: float, *more: str) -> list[str]:
    """granlab's drop stage with checkpoints every checkpoint_s and at least min_s of dropping."""
    return [sys.executable, "-m", "granlab", "stage", stage, "--run", str(run), "--config", str(config),
            "--set", f"numerics.checkpoint_interval_s={checkpoint_s}", "--set", f"drop.min_time_s={min_s}", *more]


def test_killed_drop_resumes_from_its_last_checkpoint(tmp_path):
    run = tmp_path / "run"
    cmd = drop_cmd("dcp-drop", run, TINY_DCP, 0.02, 0.2)
    kill_after(cmd, f"{run}/.dcp-drop.*/checkpoint.json", 0.5)  # past the first checkpoint
    checkpoint = json.loads(open(glob.glob(f"{run}/.dcp-drop.*/checkpoint.json")[0]).read())
    assert not (run / "dcp-drop").exists()
    status = subprocess.run([sys.executable, "-m", "granlab", "status", "--run", str(run)], capture_output=True,
                            text=True)
    assert status.returncode == 8 and "dcp-drop     interrupted" in status.stdout
    assert f"checkpoint at {checkpoint['t_s']:.4g} s" in status.stdout
    subprocess.run(cmd, check=True, capture_output=True)
    man = json.loads((run / "dcp-drop" / "stage.json").read_text())
    assert man["status"] == "complete"
    assert man["resumed_at_s"] >= checkpoint["t_s"] > 0.0
    assert [e["phase"] for e in man["events"]] == [1]
    assert man["events"][0]["t_start_s"] == 0.0 and man["events"][0]["t_end_s"] >= 0.2
    assert not glob.glob(f"{run}/dcp-drop/checkpoint*") and not glob.glob(f"{run}/.dcp-drop.*")
    times = [float(line.split()[1]) for line in (run / "dcp-drop" / "history.txt").read_text().splitlines()
             if not line.startswith("#")]
    assert times == sorted(times) and times[0] < checkpoint["t_s"] < times[-1]
    status = subprocess.run([sys.executable, "-m", "granlab", "status", "--run", str(run)], capture_output=True,
                            text=True)
    assert status.returncode == 8 and "dcp-drop     complete" in status.stdout  # the rest not started


def final_state(run, tmp_path) -> str:
    """The drop's end state from its final restart, to the last bit: every particle's position,
    velocity and spin."""
    out = tmp_path / f"{run.name}.state"
    run_lammps(f"""plugin load {plugin_path()}
read_restart {run / 'lwd-drop' / 'final.restart'}
write_dump all custom {out} id x y z vx vy vz omegax omegay omegaz modify sort id format float %.17g
""", tmp_path)
    return out.read_text().split("ITEM: ATOMS", 1)[1]


def test_a_drop_killed_past_a_checkpoint_ends_as_the_uninterrupted_drop_on_two_ranks(tmp_path):
    """Nothing lost, nothing changed: a drop of three size classes (per-type bins and ghosts) on 2
    MPI ranks, killed past a checkpoint and resumed, ends bit for bit where the same drop run
    without a break ends (the resumed deck sets up once at the checkpoint, as the uninterrupted
    one did; a second setup there changed the order of the force sums, and the drop ended 0.16 m
    apart)."""
    whole, killed = (drop_cmd("lwd-drop", tmp_path / name, TINY, 0.05, 0.15, "--np", "2")
                     for name in ("whole", "killed"))
    subprocess.run(whole, check=True, capture_output=True)
    kill_after(killed, f"{tmp_path}/killed/.lwd-drop.*/checkpoint.json", 0.3)
    subprocess.run(killed, check=True, capture_output=True)
    man = json.loads((tmp_path / "killed" / "lwd-drop" / "stage.json").read_text())
    assert man["resumed_at_s"] > 0.0
    assert re.search(r"^neighbor\s+\S+ multi$", (tmp_path / "killed" / "lwd-drop" / "deck.lmp").read_text(), re.M)
    assert final_state(tmp_path / "killed", tmp_path) == final_state(tmp_path / "whole", tmp_path)


# a tiny LWD drop made by granlab before granlab/hill became the dry law (commit ad927a2, with
# tests/data/tiny.toml and a history every 4 ms): config.json of format 1, pair granular
MADE_BEFORE_HILL_DRY = DATA / "run-made-before-hill-dry"


def test_a_run_made_when_auto_meant_pair_granular_goes_on_with_pair_granular(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(MADE_BEFORE_HILL_DRY, run)
    subprocess.run([sys.executable, "-m", "granlab", "stage", "lwd-compact", "--run", str(run)],
                   check=True, capture_output=True)
    restart = "lwd-drop/final.restart"    # the drop's inputs still match: it was not run again
    assert (run / restart).read_bytes() == (MADE_BEFORE_HILL_DRY / restart).read_bytes()
    assert json.loads((run / "lwd-compact" / "stage.json").read_text())["contact_law"] == "granular"
    assert re.search(r"^pair_style\s+granular$", (run / "lwd-compact" / "deck.lmp").read_text(), re.M)


def test_a_drop_made_before_bed_dump_gets_one_from_its_final_restart(tmp_path):
    drop = tmp_path / "lwd-drop"
    shutil.copytree(MADE_BEFORE_HILL_DRY / "lwd-drop", drop)
    assert not (drop / BED_DUMP).exists()
    radii, position = dropped_bed(drop)
    assert (drop / BED_DUMP).exists() and len(radii) == len(position) > 0
    again = dropped_bed(drop)                    # read from the file now written
    assert (again[0] == radii).all() and (again[1] == position).all()
    assert len(radii) == load_config("lwd", "demo", files=(TINY,))[0].mixture.count and (radii > 0).all()


# a tiny LWD run made by the layout before the subpackages (commit b02b949, tests/data/tiny.toml
# with a history every 2 ms): drop, compaction and plate complete, the load killed after its
# first pulse (its scratch directory holds impact_1.restart)
MADE_BY_THE_OLD_LAYOUT = DATA / "run-made-by-the-old-layout"


def test_a_run_made_by_the_old_layout_resumes_its_load_and_completes(tmp_path):
    run = tmp_path / "run"
    shutil.copytree(MADE_BY_THE_OLD_LAYOUT, run)
    subprocess.run([sys.executable, "-m", "granlab", "run", "lwd", "--run", str(run)], check=True, capture_output=True)
    for stage in ("lwd-drop", "lwd-compact", "lwd-plate"):     # complete with the same inputs: not run again
        restart = f"{stage}/final.restart"
        assert (run / restart).read_bytes() == (MADE_BY_THE_OLD_LAYOUT / restart).read_bytes()
    load = json.loads((run / "lwd-load" / "stage.json").read_text())
    assert load["status"] == "complete" and load["resumed_after_phases"] == 1
    assert len(load["results"]["peak_deflections_um"]) == 3
    assert "delta_um" in json.loads((run / "summary.json").read_text())


def interrupted_load_made_by(tmp_path, **code) -> tuple:
    """The old layout's run with its interrupted load's record saying it was made by ``code``."""
    run = tmp_path / "run"
    shutil.copytree(MADE_BY_THE_OLD_LAYOUT, run)
    scratch = next(run.glob(".lwd-load.*"))
    rec = json.loads((scratch / "stage.json").read_text())
    (scratch / "stage.json").write_text(json.dumps(dict(rec, **code)))
    return run, scratch


def this_codes_load_deck(run) -> str:
    cfg = resolve_config(run, "lwd", None, (), ())
    stage = STAGES["lwd-load"]
    parent = manifest(run / "lwd-plate")
    return deck_sha256(prepare(stage, stage_scene(stage, cfg, run), parent))


def test_a_stage_interrupted_under_another_deck_is_refused_and_kept(tmp_path):
    run, scratch = interrupted_load_made_by(tmp_path, commit="0123abc", deck_sha256="0" * 64)
    before = sorted(p.name for p in scratch.iterdir())
    done = subprocess.run([sys.executable, "-m", "granlab", "run", "lwd", "--run", str(run)], capture_output=True,
                          text=True)
    assert done.returncode != 0
    assert "made by another deck (commit 0123abc" in done.stderr and "git checkout 0123abc" in done.stderr
    assert f"remove {scratch}" in done.stderr
    assert sorted(p.name for p in scratch.iterdir()) == before and not (run / "lwd-load").exists()


def test_a_stage_interrupted_under_the_same_deck_resumes_and_records_the_code(tmp_path):
    run, scratch = interrupted_load_made_by(tmp_path, commit="0123abc", deck_sha256=None)
    deck = this_codes_load_deck(run)
    rec = json.loads((scratch / "stage.json").read_text())
    (scratch / "stage.json").write_text(json.dumps(dict(rec, deck_sha256=deck)))
    subprocess.run([sys.executable, "-m", "granlab", "run", "lwd", "--run", str(run)], check=True, capture_output=True)
    load = json.loads((run / "lwd-load" / "stage.json").read_text())
    assert load["resumed_after_phases"] == 1 and load["deck_sha256"] == deck
    assert load["commit"] == source_commit() and load["plugin_build"].startswith(plugin_path().parent.name)
    assert manifest(run / "lwd-drop")["commit"] is None     # made before commits were recorded


def test_a_new_run_is_dry_under_the_reports_law():
    cfg, _ = load_config("lwd", "demo", files=(TINY,))
    assert Scene(cfg).contact_law()[0] == "granlab/hill tangential memo"
    granular, _ = load_config("lwd", "demo", files=(TINY,), sets=("contact.pair_style=granular",))
    assert Scene(granular).contact_law()[0] == "granular"


def test_a_stage_record_made_before_its_newer_fields_reads_as_it_was_meant(tmp_path):
    """config/migrations.py: a complete stage.json without at_rest, ended_by_cap (and, for a drop,
    atom_types) reads as unknown, none capped and one atom type; today's records are left as they are."""
    stage = tmp_path / "lwd-drop"
    stage.mkdir()
    old = json.loads((MADE_BEFORE_HILL_DRY / "lwd-drop" / "stage.json").read_text())
    for key in ("at_rest", "ended_by_cap", "atom_types"):
        old["results"].pop(key, None)
    (stage / "stage.json").write_text(json.dumps(old))
    results = manifest(stage)["results"]
    assert results["at_rest"] is None and results["ended_by_cap"] == [] and results["atom_types"] == 1
    made = dict(old, results=dict(old["results"], at_rest=True, ended_by_cap=["drop"], atom_types=3))
    (stage / "stage.json").write_text(json.dumps(made))
    assert manifest(stage)["results"] == made["results"]
