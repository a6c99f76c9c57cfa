"""Stage files and overrides are validated before anything runs."""

from __future__ import annotations

import math
import re

import pytest

from granlab.config.chain import LwdConfig, describe, load_config, parse_set
from granlab.errors import ConfigError
from conftest import granlab_cli


def test_paper_preset_holds_every_default_of_appendix_c3():
    cfg, _ = load_config("lwd", "paper")
    assert cfg.container.radius_m == 0.13 and cfg.mixture.count == 14662
    assert cfg.mixture.radii_m == (0.011, 0.0065, 0.0035)
    assert cfg.mixture.volume_fractions == (0.15, 0.46, 0.39) and cfg.mixture.polydispersity == 0.1
    assert (cfg.contact.friction_particle, cfg.contact.friction_wall, cfg.contact.damping_alpha) == (0.4, 0.3, 0.07)
    assert (cfg.compact.lid_mass_kg, cfg.compact.lid_lift_m, cfg.compact.impact_time_s, cfg.compact.impacts) == (15, 0.02, 0.5, 4)
    assert cfg.compact.settle_time_s == 0.5
    assert (cfg.plate.radius_m, cfg.plate.mass_kg) == (0.1, 15)
    assert (cfg.load.peak_force_n, cfg.load.rise_time_s, cfg.load.fall_time_s) == (6280, 0.02, 0.02)
    assert (cfg.load.impact_time_s, cfg.load.impacts) == (0.5, 6)
    assert cfg.plate_stress_pa == pytest.approx(0.2e6, rel=1e-3)


def test_the_plate_stage_warns_when_a_particle_can_wedge_between_rim_and_wall():
    """A particle wider than the rim-to-wall gap can carry the plate against the wall (it did on
    the former demo scene). The paper's scene and the demo leave a gap wider than the largest
    particle; a scene that does not is refused unless accepted as a test scene, and then warned
    about before it runs."""
    import warnings
    from granlab.chain.lwd import wedge_warning
    for preset in ("paper", "demo"):
        cfg, _ = load_config("lwd", preset)
        assert cfg.container.radius_m - cfg.plate.radius_m > 2 * cfg.mixture.max_radius_m
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            wedge_warning(cfg)
    narrow, _ = load_config("lwd", "demo", sets=("container.radius_m=0.045", "numerics.accept_small_scene=true"))
    with pytest.warns(UserWarning, match=r"gap .* \(7.5 mm.* narrower than the largest particle \(11.0 mm"):
        wedge_warning(narrow)


def test_demo_preset_keeps_the_plate_stress():
    cfg, _ = load_config("lwd", "demo")
    assert cfg.plate_stress_pa == pytest.approx(0.2e6, rel=1e-3)


@pytest.mark.parametrize("assignment,message", [
    ("plate.colour=3", "plate.colour: unknown key"),
    ("plate.mass_kg=heavy", "plate.mass_kg: expected a number"),
    ("plate.mass_kg=-1", "plate.mass_kg = -1 is out of range; allowed (0, 10000] kg"),
    ("mixture.count=2.5", "mixture.count: expected an integer"),
    ("numerics.timestep_s=-1e-6", "numerics.timestep_s = -1e-06 is out of range"),
    ("mixture.volume_fractions=[0.5, 0.4, 0.3]", "must sum to 1"),
    ("mixture.radii_m=[0.01,0.01,0.01,0.01,0.01,0.01]", "allowed 1 to 5"),
    ("plate.radius_m=0.2", "plate.radius_m = 0.2 must be smaller than container.radius_m"),
    ("mixture.count=9000000", "the suspended column would be"),
    ("settle.fixed_durations=1", "expected true or false"),
])
def test_bad_values_are_refused_with_the_key_and_allowed_range(assignment, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        load_config("lwd", "paper", sets=(assignment,))


def test_set_parses_toml_values():
    assert parse_set("load.impacts=8") == {"load": {"impacts": 8}}
    assert parse_set("mixture.radii_m=[0.01, 0.02]") == {"mixture": {"radii_m": [0.01, 0.02]}}


def test_user_file_overrides_the_stage_file(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text("[plate]\nmass_kg = 10.0\n")
    cfg, _ = load_config("lwd", "paper", files=(f,))
    assert cfg.plate.mass_kg == 10.0


def test_malformed_user_file_is_refused(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("[plate\nmass_kg = ")
    with pytest.raises(ConfigError, match="malformed TOML"):
        load_config("lwd", "paper", files=(f,))


def test_cli_refuses_bad_input_with_exit_code_2_before_running(tmp_path):
    run = tmp_path / "run with 'quotes' and spaces"
    proc = granlab_cli("run", "lwd", "--run", str(run), "--set", "plate.mass_kg=0")
    assert proc.returncode == 2
    assert "plate.mass_kg = 0 is out of range" in proc.stderr
    assert not (run / "lwd-drop").exists()


def test_every_key_has_units_documented():
    rows = describe(LwdConfig)
    assert all(r["units"] for r in rows if not isinstance(r["default"], bool)), rows


def test_dcp_paper_preset_holds_every_default_of_appendix_c4():
    cfg, _ = load_config("dcp", "paper")
    assert cfg.container.radius_m == 0.075 and cfg.mixture.count == 17476
    assert cfg.mixture.radii_m == (0.011, 0.0065, 0.0035)
    s = cfg.surcharge
    assert (s.mass_kg, s.lift_m, s.impact_time_s, s.impacts, s.settle_time_s, s.material) == (
        16.86, 0.02, 0.25, 6, 0.5, "particle")
    # 600 mm of granite at solid fraction 0.6 over the cylinder (report 4.3.2)
    assert s.mass_kg == pytest.approx(0.6 * 0.6 * 2650 * math.pi * 0.075**2, rel=1e-3)
    c = cfg.cone
    assert (c.rod_radius_m, c.apex_angle_deg, c.tip_radius_m, c.mass_kg, c.max_time_s) == (0.01, 60, 0.001, 13, 1.8)
    b = cfg.blows
    assert (b.model, b.peak_force_n, b.rise_time_s, b.fall_time_s, b.blow_time_s, b.blows) == (
        "triangle", 105e3, 5e-5, 5e-5, 1.5, 5)
    assert (b.hammer_mass_kg, b.hammer_drop_m) == (8.0, 0.575)


@pytest.mark.parametrize("assignment,message", [
    ("cone.tip_radius_m=0.02", "cone.tip_radius_m = 0.02 must be smaller than cone.rod_radius_m"),
    ("cone.rod_radius_m=0.08", "must lie inside container.radius_m"),
    ("cone.axis_x_m=0.07", "must lie inside container.radius_m"),
    ("blows.model='spring'", "blows.model: expected one of 'triangle', 'hammer'"),
    ("blows.blow_time_s=5e-5", "blows.blow_time_s = 5e-05 s must cover the pulse"),
    ("surcharge.material='wood'", "surcharge.material: expected one of 'particle', 'wall'"),
    ("blows.blows=0", "blows.blows = 0 is out of range"),
    ("compact.lid_mass_kg=15", "compact: unknown key"),
])
def test_bad_dcp_values_are_refused_with_the_key_and_allowed_range(assignment, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        load_config("dcp", "paper", sets=(assignment,))


@pytest.mark.parametrize("test", ["lwd", "dcp"])
def test_the_paper_time_step_is_at_most_the_macros_1_us(test):
    # report Appendix C: 'set dt max 1e-6'; the paper LWD scene's own choice (20 % of the
    # Rayleigh time of its smallest particle) is 1.007 us. The demo keeps its 30 % (no cap).
    from granlab.chain.model import chain_timestep
    paper, _ = load_config(test, "paper")
    assert paper.numerics.max_timestep_s == 1e-6
    assert chain_timestep(paper).dt_s <= 1e-6
    if test == "lwd":
        assert chain_timestep(paper).dt_s == 1e-6
    demo, _ = load_config(test, "demo")
    assert demo.numerics.max_timestep_s == 0.0 and chain_timestep(demo).dt_s > 2e-6


@pytest.mark.parametrize("test,preset", [("lwd", "paper"), ("lwd", "demo"), ("dcp", "paper"), ("dcp", "demo")])
def test_the_presets_carry_their_plate_or_cone(test, preset):
    cfg, _ = load_config(test, preset)
    assert cfg.bed_depth_m() >= 3 * 2 * cfg.mixture.max_radius_m


def test_the_bed_depth_estimate_is_the_reports_fill_height():
    # report Table 13: the paper LWD bed after compaction, 176 mm (DEMP-3D) and 190 mm (PFC3D)
    cfg, _ = load_config("lwd", "paper")
    assert 0.17 < cfg.bed_depth_m() < 0.19


@pytest.mark.parametrize("count", [60, 120])
def test_a_bed_too_shallow_for_the_plate_is_refused_with_the_count_that_would_do(count):
    with pytest.raises(ConfigError, match=rf"mixture.count = {count}: .* at least 3 under it: raise mixture.count "
                                          r"to at least 295, or set numerics.accept_small_scene = true"):
        load_config("lwd", "demo", (), (f"mixture.count={count}",))


def test_a_plate_whose_rim_leaves_no_room_for_a_particle_is_refused():
    with pytest.raises(ConfigError, match=r"plate.radius_m = 0.045: the plate's rim would be 0.005 m from the wall"):
        load_config("lwd", "demo", (), ("plate.radius_m=0.045",))
    with pytest.raises(ConfigError, match=r"cone.rod_radius_m = 0.03: the cone's rim"):
        load_config("dcp", "demo", (), ("cone.rod_radius_m=0.03",))


def test_a_small_scene_runs_when_the_user_accepts_it():
    cfg, _ = load_config("lwd", "demo", (), ("mixture.count=120", "numerics.accept_small_scene=true"))
    assert cfg.mixture.count == 120


def test_params_shows_a_presets_values_with_units_and_ranges():
    out = granlab_cli("params", "lwd", "--preset", "demo").stdout.splitlines()
    assert out[0] == "LWD keys, values of preset 'demo'" and out[1].split()[:4] == ["key", "value", "units", "allowed"]
    count = next(line for line in out if line.startswith("mixture.count "))
    assert count.split()[1] == "450" and "[1, 1e+07]" in count          # the demo's, not the paper's 14662
    radius = next(line for line in out if line.startswith("plate.radius_m "))
    assert radius.split()[1:3] == ["0.0375", "m"]
