"""granlab bench, the tiny version the suite runs (the real one is a benchmark): members at two
time steps, their error against the finest, and bare LAMMPS on the same drop in the same run."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pandas as pd
import pytest
from conftest import DATA, ROOT, TINY, granlab_cli

from granlab.chain.registry import CHAINS

TINY_BENCH = DATA / "tiny-bench.toml"


@pytest.fixture(scope="module")
def bench_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    proc = granlab_cli("bench", "--test", "lwd", "--out", str(out), "--config", str(TINY), "--config", str(TINY_BENCH),
                       "--dt-factors", "1", "0.5", "--counts", "120", "--ranks", "1")
    assert proc.returncode == 0, proc.stderr
    return out, proc.stdout


def test_bench_measures_each_time_step_against_the_finest(bench_out):
    out, stdout = bench_out
    t = pd.read_csv(out / "bench-lwd.csv")
    assert sorted(t["dt_factor"]) == [0.5, 1.0]
    assert t.loc[t["dt_factor"] == 0.5, "error"].item() == 0.0
    fine, coarse = (t.loc[t["dt_factor"] == f].iloc[0] for f in (0.5, 1.0))
    assert coarse["dt_s"] == pytest.approx(2 * fine["dt_s"], rel=1e-12)
    assert coarse["error"] == pytest.approx(coarse["delta_um"] / fine["delta_um"] - 1.0)
    assert "error" in stdout and (out / "bench-lwd.png").read_bytes()[:4] == b"\x89PNG"


def test_bench_runs_bare_lammps_over_the_same_drop_steps(bench_out):
    out, _ = bench_out
    t = pd.read_csv(out / "bench-lwd.csv")
    assert (t["bare_particle_steps_per_s"] > 0).all() and (t["drop_steps"] > 1000).all()
    for _, r in t.iterrows():
        member = out / "np1" / "members" / f"n120_dt{r['dt_factor']:g}"
        bare = (member / "bare-drop" / "log.lammps").read_text()
        assert f"run {r['drop_steps']}" in bare and "pair_style granular" in bare
        # timed again right before the bare run: the member's own drop deck
        assert (member / "timed-drop" / "deck.lmp").read_text() == (member / "lwd-drop" / "deck.lmp").read_text()


def test_bench_measures_the_time_step_on_one_seated_bed_against_its_chaos_floor(bench_out):
    """Whole chains at other dt pack differently; the same seated bed loaded at each dt, and at
    the default dt from two 1e-9 m disturbances of it, tells the time step's own error."""
    out, stdout = bench_out
    t = pd.read_csv(out / "same-bed-lwd.csv")
    assert sorted(t.loc[t["perturbed"] == 0, "dt_factor"]) == [0.5, 1.0]
    assert t.loc[(t["perturbed"] == 0) & (t["dt_factor"] == 0.5), "error"].item() == 0.0
    assert (t.loc[t["perturbed"] > 0, "dt_factor"] == 1.0).all() and len(t) == 4
    assert (t["peak_sink_um"] > 0.0).all()
    assert "chaos floor" in stdout


def test_the_chain_benchmark_sets_each_stage_beside_bare_lammps_from_its_own_start(tiny_run, tmp_path):
    """benchmarks/paper_chain.py on a copy of the complete tiny chain (nothing rerun; a path with a
    space, which the bare windows' read_data and read_restart must quote): a row per stage, each
    with its bare window from the stage's own starting state."""
    run, _ = tiny_run
    copy = tmp_path / "chain copy"
    shutil.copytree(run, copy)
    proc = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "paper_chain.py"), "--test", "lwd",
                           "--run", str(copy), "--np", "1", "--bare-s", "0.0005", "--preset", "demo",
                           "--config", str(TINY)], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr
    table = json.loads((copy / "paper_chain.json").read_text())
    assert [r["stage"] for r in table["stages"]] == list(CHAINS["lwd"])
    for row in table["stages"]:
        assert row["bare_sim_s"] == pytest.approx(0.0005, rel=0.5) and row["bare_wall_s"] > 0
    assert proc.stdout.splitlines()[-1].startswith("results: ")
