"""granlab run --replicas: copies of one seated bed disturbed by 1e-9 m (the chaos floor), or other
seeds, with the mean and s.d. of every result."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from granlab.studies import replicas
from granlab.config.chain import load_config
from granlab.errors import ConfigError
from granlab.chain.registry import STAGES
from granlab.chain.model import Scene
from granlab.chain.deck import prepare
from conftest import TINY, granlab_cli


@pytest.fixture(scope="module")
def replicated(tiny_run, tmp_path_factory):
    """The tiny LWD run and 2 more copies of its seated bed, each moved by up to 1e-9 m."""
    rundir = tmp_path_factory.mktemp("replicas") / "run"
    shutil.copytree(tiny_run[0], rundir)
    proc = granlab_cli("run", "lwd", "--run", str(rundir), "--config", str(TINY), "--replicas", "3", "--json")
    assert proc.returncode == 0, proc.stderr
    return rundir, json.loads(proc.stdout)


def test_replicas_share_the_stages_before_the_disturbed_one(replicated):
    rundir, _ = replicated
    for k in (2, 3):
        rep = rundir / "replicas" / f"r{k:02d}"
        for name in ("lwd-drop", "lwd-compact", "lwd-plate"):
            assert (rep / name / "final.restart").stat().st_ino == (rundir / name / "final.restart").stat().st_ino
        man = json.loads((rep / "lwd-load" / "stage.json").read_text())
        assert man["inputs"]["replica"] == {"stage": "lwd-load", "amplitude_m": 1e-9, "seed": k}
        deck = (rep / "lwd-load" / "deck.lmp").read_text()
        assert "set             group all z v_moved_z" in deck and f"random(0,1,{3 * k + 2})" in deck


def test_the_summary_holds_each_results_mean_and_sd_over_the_replicas(replicated):
    rundir, summary = replicated
    spread = summary["replicas"]["results"]["delta_um"]
    own = [json.loads((d / "summary.json").read_text())["delta_um"]
           for d in (rundir, rundir / "replicas" / "r02", rundir / "replicas" / "r03")]
    assert summary["replicas"]["count"] == 3 and spread["values"] == own and spread["n"] == 3
    assert spread["mean"] == pytest.approx(np.mean(own)) and spread["sd"] == pytest.approx(np.std(own, ddof=1))
    # a 1e-9 m move of every particle changes the peaks (the chaos floor is not zero) ...
    assert len(set(own)) == 3
    # ... and the stages before the disturbance are the run's own: their results have no spread
    assert summary["replicas"]["results"]["fill_height_m"]["sd"] == 0.0


def test_status_shows_each_replica_and_the_spread(replicated):
    rundir, _ = replicated
    proc = granlab_cli("status", "--run", str(rundir))
    assert proc.returncode == 0, proc.stdout
    assert "replica r02: lwd-drop complete" in proc.stdout and "replica r03:" in proc.stdout
    assert "over the replicas: " in proc.stdout and "delta_um" in proc.stdout


def test_status_shows_each_complete_copys_results_and_their_spread_before_the_last_is_in(replicated, tmp_path):
    rundir = tmp_path / "run"
    shutil.copytree(replicated[0], rundir, symlinks=True)
    # the third copy's load not finished (its scratch directory): no final statistics yet
    (rundir / "replicas" / "r03" / "lwd-load").rename(rundir / "replicas" / "r03" / ".lwd-load.abcd1234")
    (rundir / "replicas.json").unlink()
    summary = json.loads((rundir / "summary.json").read_text())
    summary.pop("replicas")
    (rundir / "summary.json").write_text(json.dumps(summary))
    proc = granlab_cli("status", "--run", str(rundir))
    deltas = [summary["delta_um"], json.loads((rundir / "replicas" / "r02" / "summary.json").read_text())["delta_um"]]
    assert f"lwd-load complete; fill_height_m" in proc.stdout and f"delta_um {deltas[1]:.4g}" in proc.stdout
    r03 = next(line for line in proc.stdout.splitlines() if line.startswith("  replica r03:"))
    assert r03.startswith("  replica r03: lwd-drop complete, lwd-compact complete, lwd-plate complete, lwd-load ")
    assert "complete" not in r03.split("lwd-load ")[1] and ";" not in r03     # no results while it runs
    assert (f"so far, over the run and its complete copies: fill_height_m" in proc.stdout
            and f"delta_um {np.mean(deltas):.4g} +- {np.std(deltas, ddof=1):.2g} (n 2)" in proc.stdout)


def row(text: str, label: str) -> str:
    return next(line for line in text.splitlines() if line.startswith(f"| {label}"))


def test_compare_sets_the_copies_mean_and_floor_beside_the_reports_table13(replicated):
    rundir, summary = replicated
    proc = granlab_cli("compare", str(rundir))
    assert proc.returncode == 0, proc.stderr
    spread = summary["replicas"]["results"]["delta_um"]
    delta = row(proc.stdout, "Delta (um)")
    assert f"| {spread['mean']:.4g} +- {spread['sd']:.2g} (n 3) | 137 | 590 |" in delta and " the floor (p " in delta
    # the copies share the compaction: its numbers have no floor to be judged by
    assert "no floor: its copies share the stage" in row(proc.stdout, "fill height after compaction")


def test_compare_finds_a_run_against_itself_within_the_floor(replicated):
    rundir, _ = replicated
    proc = granlab_cli("compare", str(rundir), str(rundir))
    assert proc.returncode == 0, proc.stderr
    assert row(proc.stdout, "delta_um").endswith("| +0 | within the floor (p 1) |")
    assert "Table 13" not in proc.stdout


def test_compare_refuses_the_other_tests_table_and_a_moist_run_without_its_column(replicated, tmp_path):
    rundir, _ = replicated
    proc = granlab_cli("compare", str(rundir), "--table", "14")
    assert proc.returncode == 2 and "give --table 13" in proc.stderr
    moist = tmp_path / "run"
    shutil.copytree(rundir, moist, symlinks=True)
    config = json.loads((moist / "config.json").read_text())
    config["data"]["moisture"]["model"] = "suction"
    (moist / "config.json").write_text(json.dumps(config))
    proc = granlab_cli("compare", str(moist))
    assert proc.returncode == 2 and "--column (dry, 5, 8)" in proc.stderr
    assert granlab_cli("compare", str(moist), "--column", "8").returncode == 0


def test_a_replica_that_is_complete_is_not_run_again(replicated):
    rundir, summary = replicated
    proc = granlab_cli("run", "lwd", "--run", str(rundir), "--config", str(TINY), "--replicas", "3", "--json")
    assert proc.returncode == 0 and proc.stderr.count("lwd-load: complete, skipped") == 3
    assert json.loads(proc.stdout)["replicas"] == summary["replicas"]


@pytest.mark.parametrize("args, message", [
    (["--replicas-from", "lwd-drop"], "after its drop"),
    (["--replicas", "0"], "at least 1"),
    (["--replica-amplitude-m=0"], "replica.amplitude_m"),
    (["--replicas-from", "dcp-load"], "after its drop"),
])
def test_bad_replicas_are_refused_before_anything_runs(tmp_path, args, message):
    proc = granlab_cli("run", "lwd", "--run", str(tmp_path / "r"), "--config", str(TINY), "--replicas", "2", *args)
    assert proc.returncode == 2 and message in proc.stderr and not (tmp_path / "r").exists()


def test_a_replica_stage_of_the_other_chain_or_on_liggghts_is_refused():
    with pytest.raises(ConfigError, match="not a stage of the LWD chain"):
        load_config("lwd", "demo", files=(TINY,), sets=("replica.stage=dcp-load",))
    with pytest.raises(ConfigError, match="LIGGGHTS"):
        load_config("lwd", "demo", files=(TINY,), sets=("replica.stage=lwd-load", "numerics.engine=liggghts"))


def test_only_the_disturbed_stages_fresh_deck_moves_the_particles():
    cfg, _ = load_config("lwd", "demo", files=(TINY,), sets=("replica.stage=lwd-load", "replica.seed=2"))
    parent = {"results": {"surface_m": 0.05, "plate_z_m": 0.051}}
    fresh = prepare(STAGES["lwd-load"], Scene(cfg), parent)["deck.lmp"]
    resumed = prepare(STAGES["lwd-load"], Scene(cfg), parent, resume=1)["deck.lmp"]
    plate = prepare(STAGES["lwd-plate"], Scene(cfg), parent)["deck.lmp"]
    assert fresh.count("v_moved_") == 3 and "v_moved_" not in resumed and "v_moved_" not in plate


def test_replicas_on_seeds_take_the_next_seeds():
    cfg, _ = load_config("lwd", "demo", files=(TINY,))
    reps = replicas.Replicas(3, "seeds").check("lwd")
    assert [reps.config(cfg, k).numerics.seed for k in (1, 2, 3)] == [cfg.numerics.seed + i for i in range(3)]
    assert reps.config(cfg, 2).replica.stage == "none"


def test_copies_of_the_compaction_made_upto_it_give_the_floor_of_its_results(tiny_run, tmp_path):
    rundir = tmp_path / "run"
    shutil.copytree(tiny_run[0], rundir)
    proc = granlab_cli("run", "lwd", "--run", str(rundir), "--config", str(TINY), "--replicas", "3",
                       "--replicas-from", "lwd-compact", "--upto", "lwd-compact", "--json")
    assert proc.returncode == 0, proc.stderr
    for copy in ("r02", "r03"):
        assert (rundir / "replicas" / copy / "lwd-compact" / "stage.json").exists()
        assert not (rundir / "replicas" / copy / "lwd-plate").exists()
    fill = json.loads(proc.stdout)["replicas"]["results"]["fill_height_m"]
    assert fill["n"] == 3 and fill["sd"] > 0.0     # each copy compacted its own disturbed drop
    shown = row(granlab_cli("compare", str(rundir)).stdout, "fill height after compaction")
    assert "(n 3)" in shown and "the floor (p " in shown
    proc = granlab_cli("run", "lwd", "--run", str(rundir), "--config", str(TINY), "--replicas", "2",
                       "--upto", "lwd-plate")
    assert proc.returncode == 2 and "stop before their disturbed stage lwd-load" in proc.stderr
