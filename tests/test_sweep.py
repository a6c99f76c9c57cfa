"""granlab sweep (report Table 5): a grid of overrides as whole chains, one shared dry drop,
interrupted and resumed, one results table, the Chapter 8 fit."""

from __future__ import annotations

import json
import math
import os

import h5py
import pandas as pd
import pytest
from conftest import DATA, TINY_SWEEP, granlab_cli

from granlab.config.chain import load_config
from granlab.errors import ConfigError
from granlab.studies import sweep as sw

TINY_VARIANTS = DATA / "tiny-variants.toml"


def test_an_interrupted_sweep_stops_its_members_and_resumes_the_rest(tiny_sweep):
    out, interrupted, first, second = tiny_sweep
    assert interrupted == 130 and "run the same command again" in first
    assert second.returncode == 0, second.stdout + second.stderr
    assert "4 members, 1 complete, 3 to run" in second.stderr    # the log on stderr, the results on stdout
    table = pd.read_csv(out / "results.csv")
    assert len(table) == 4 and table["complete"].all() and (table["delta_um"] > 0).all()


def test_the_members_share_one_dry_drop(tiny_sweep):
    out = tiny_sweep[0]
    drops = list((out / "drops").iterdir())
    assert len(drops) == 1
    shared = (drops[0] / "lwd-drop" / "final.restart").stat().st_ino
    for member in (out / "members").iterdir():
        assert (member / "lwd-drop" / "final.restart").stat().st_ino == shared


def test_the_results_table_has_the_grid_and_the_model_iii_pair(tiny_sweep):
    out = tiny_sweep[0]
    table = pd.read_csv(out / "results.csv")
    assert sorted(zip(table["moisture.tau_kpa"], table["moisture.friction_fines"])) == [
        (27.5, 0.2), (27.5, 0.4), (250.0, 0.2), (250.0, 0.4)]
    assert (table["mu"] == table["moisture.friction_fines"]).all() and (table["tau_kpa"] == table["moisture.tau_kpa"]).all()
    with h5py.File(out / "results.h5") as h5:
        assert list(h5["delta_um"][()]) == pytest.approx(list(table["delta_um"]))
        assert h5["member"][0].decode() == table["member"][0]


def test_the_fit_is_written_for_the_complete_members(tiny_sweep):
    out, _, _, second = tiny_sweep
    assert "fit: 4 members" in second.stdout and (out / "fit.json").exists()


def test_a_member_that_is_complete_is_not_run_again(tiny_sweep):
    out = tiny_sweep[0]
    proc = granlab_cli("sweep", str(TINY_SWEEP), "--out", str(out))
    assert proc.returncode == 0 and "4 complete, 0 to run" in proc.stderr


def test_status_on_a_sweep_directory_gives_each_members_state(tiny_sweep, tmp_path):
    out = tiny_sweep[0]
    proc = granlab_cli("status", "--run", str(out))
    assert proc.returncode == 0 and proc.stdout.count(": complete") == 4
    half = tmp_path / "half"
    (half / "members").mkdir(parents=True)
    (half / "sweep.json").write_text((out / "sweep.json").read_text())
    proc = granlab_cli("status", "--run", str(half))
    assert proc.returncode == 8 and proc.stdout.count(": not started") == 4


@pytest.mark.parametrize("text,message", [
    ('test = "lwd"\n', r"no members"),
    ('test = "lwd"\n[[members]]\n"tau_kpa" = 27.5\n', 'as "section.key"'),
    ('test = "abc"\n[grid]\n"moisture.tau_kpa" = [1.0]\n', 'give test = "lwd" or "dcp"'),
    ('test = "lwd"\ncolour = 1\n[grid]\n"moisture.tau_kpa" = [1.0]\n', "unknown key"),
    ('test = "lwd"\n[grid]\n"moisture.tau_kpa" = 27.5\n', "non-empty list"),
    ('test = "lwd"\n[grid]\n"tau_kpa" = [27.5]\n', 'as "section.key"'),
    ('test = "lwd"\n[set]\n"moisture.model" = "hybrid"\n[grid]\n"moisture.tau_kpa" = [27.5, -1.0]\n',
     r"member \{'moisture.tau_kpa': -1.0\}: moisture.tau_kpa"),
])
def test_a_bad_sweep_file_is_refused_before_anything_runs(tmp_path, text, message):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message):
        sw.members(sw.load_sweep(path))
    proc = granlab_cli("sweep", str(path), "--out", str(tmp_path / "out"))
    assert proc.returncode == 2 and not (tmp_path / "out").exists()


def test_listed_members_each_take_every_grid_point_and_share_a_drop_where_they_can(tmp_path):
    path = tmp_path / "listed.toml"
    path.write_text('test = "lwd"\npreset = "paper"\n[set]\n"moisture.model" = "hybrid"\n'
                    '[grid]\n"numerics.seed" = [1, 2]\n'
                    '[[members]]\n"moisture.tau_kpa" = 27.5\n"moisture.friction_fines" = 0.4\n'
                    '[[members]]\n"moisture.tau_kpa" = 250.0\n"moisture.friction_fines" = 0.2\n')
    spec = sw.load_sweep(path)
    mems = sw.members(spec)
    assert [(m.cfg.moisture.tau_kpa, m.cfg.moisture.friction_fines, m.cfg.numerics.seed) for m in mems] == \
        [(27.5, 0.4, 1), (27.5, 0.4, 2), (250.0, 0.2, 1), (250.0, 0.2, 2)]
    assert len({m.drop_key for m in mems}) == 2     # one dry drop per seed
    assert spec.varied == ["moisture.tau_kpa", "moisture.friction_fines", "numerics.seed"]


def test_the_built_in_table_5_sweeps_have_twelve_members_and_one_drop():
    for test in ("lwd", "dcp"):
        mems = sw.members(sw.load_sweep(sw.resolve_sweep_file(f"table5-{test}")))
        assert len(mems) == 12 and len({m.drop_key for m in mems}) == 1


def test_the_built_in_table_13_and_fig_57_sweeps_list_their_members():
    t13 = sw.members(sw.load_sweep(sw.resolve_sweep_file("table13-lwd")))
    assert [(m.cfg.moisture.fmax_n, m.cfg.moisture.scr_m) for m in t13] == [(0.225111633, 1.064675e-3),
                                                                          (0.2382, 0.9062e-3)]
    f57 = sw.members(sw.load_sweep(sw.resolve_sweep_file("fig57-lwd")))
    assert len(f57) == 7 and len({m.drop_key for m in f57}) == 3 and len({m.drop_key for m in t13}) == 1


def test_the_built_in_trend_sweep_scales_every_length_of_the_demo_scene_but_the_particles():
    """Each size k = (count / 450)^(1/3): cylinder and plate k times the demo's, the 0.2 MPa peak
    stress and the lid's and plate's static stresses kept; one dry drop per size and seed."""
    demo, _ = load_config("lwd", "demo")
    mems = sw.members(sw.load_sweep(sw.resolve_sweep_file("trend-lwd")))
    assert len(mems) == 4 * 4 * 3 and len({m.drop_key for m in mems}) == 4 * 3
    for m in mems:
        c = m.cfg
        k = (c.mixture.count / demo.mixture.count) ** (1 / 3)
        assert c.mixture.radii_m == demo.mixture.radii_m
        assert c.container.radius_m == pytest.approx(k * demo.container.radius_m, rel=1e-3)
        assert c.plate.radius_m == pytest.approx(k * demo.plate.radius_m, rel=1e-3)
        stress = c.load.peak_force_n / (math.pi * c.plate.radius_m ** 2)
        assert stress == pytest.approx(0.2e6, rel=1e-5)
        for mass, demo_mass in ((c.plate.mass_kg, demo.plate.mass_kg), (c.compact.lid_mass_kg, demo.compact.lid_mass_kg)):
            assert mass == pytest.approx(k ** 2 * demo_mass, rel=1e-3)
    assert {(m.cfg.moisture.tau_kpa, m.cfg.moisture.friction_fines) for m in mems} == \
        {(27.5, 0.2), (27.5, 0.4), (250.0, 0.2), (250.0, 0.4)}


def test_the_built_in_gap_sweeps_are_the_reports_differences_on_one_shared_bed():
    """Report 9.5.1: the tangential rules, dt x 0.5 and, from the drop, when 8 % bridges form."""
    load = sw.load_sweep(sw.resolve_sweep_file("gap-lwd-load"))
    chain = sw.load_sweep(sw.resolve_sweep_file("gap-lwd-chain"))
    assert (load.shared, chain.shared) == ("lwd-plate", "lwd-drop")
    rules = [(m.cfg.contact.tangential_rule, m.cfg.numerics.timestep_s) for m in sw.members(load)]
    assert rules == [("incremental", 0.0), ("demp", 0.0), ("memo", 5e-7)]
    moist = [m.cfg.moisture.bridges for m in sw.members(chain) if m.cfg.moisture.model == "exponential"]
    assert moist == ["reach", "contact"]


def test_a_built_in_sweep_is_found_beside_its_own_output_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "demo-lwd").mkdir()           # the default --out of 'granlab sweep demo-lwd'
    assert sw.resolve_sweep_file("demo-lwd").name == "demo-lwd.sweep.toml"


def test_a_sweep_of_variants_loads_one_seated_bed_under_each_members_change(tmp_path):
    out = tmp_path / "variants"
    proc = granlab_cli("sweep", str(TINY_VARIANTS), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    base = out / "drops" / sw.BASE
    assert sorted(p.name for p in base.iterdir() if (p / "stage.json").exists()) == ["lwd-compact", "lwd-drop", "lwd-plate"]
    assert "tangential memo" in json.loads((base / "lwd-plate" / "stage.json").read_text())["contact_law"]
    table = pd.read_csv(out / "results.csv")
    assert sorted(table["contact.tangential_rule"]) == ["demp", "incremental"] and table["complete"].all()
    for member in (out / "members").iterdir():
        assert os.path.samefile(member / "lwd-plate" / "final.restart", base / "lwd-plate" / "final.restart")
        load = json.loads((member / "lwd-load" / "stage.json").read_text())
        rule = load["inputs"]["contact"]["tangential_rule"]
        assert load["contact_law"].endswith(f"tangential {rule}")
        assert load["changed_from_parent"] == [f"contact.tangential_rule ('memo' -> '{rule}')"]
    again = granlab_cli("sweep", str(TINY_VARIANTS), "--out", str(out))
    assert again.returncode == 0 and "2 complete, 0 to run" in again.stderr


def test_a_sweep_shares_only_a_stage_before_the_chains_last(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('test = "lwd"\nshared = "lwd-load"\n[grid]\n"contact.tangential_rule" = ["demp"]\n')
    with pytest.raises(ConfigError, match="before its last"):
        sw.load_sweep(path)
