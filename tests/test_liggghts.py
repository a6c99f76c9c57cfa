"""LIGGGHTS-PUBLIC as the third voice of the cross-checks: the damping mapping derived
from its Hertz law, and the two-body scenes against the kernel."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from conftest import granlab_cli
from granlab.studies.crosscheck import runners as cc_run, scenes as cc_scenes, tables as cc_tables
from granlab.engines import liggghts
from granlab.config.chain import load_config

needs_liggghts = pytest.mark.skipif(
    not liggghts.available() and not os.environ.get("GRANLAB_REQUIRE_LIGGGHTS"),
    reason="LIGGGHTS is not installed (apt-get install liggghts)")


def test_the_restitution_that_gives_alpha_0_07_is_0_90629():
    # alpha = sqrt(5) |beta| (engines/liggghts.py docstring); DESIGN 2: integrating the law gives 0.906
    assert liggghts.restitution_for_alpha(0.07) == pytest.approx(0.906290, abs=2e-6)
    assert liggghts.alpha_for_restitution(liggghts.restitution_for_alpha(0.07)) == pytest.approx(0.07, rel=1e-12)
    assert liggghts.tangential_damping_ratio() == pytest.approx(math.sqrt(2.0 / 3.0))


@needs_liggghts
def test_a_two_sphere_impact_with_e_0_9_rebounds_at_0_900(tmp_path):
    cfg, _ = load_config("lwd", "paper", sets=(f"contact.damping_alpha={liggghts.alpha_for_restitution(0.9)!r}",))
    scene = cc_scenes.Impact("pair", 1.0)
    out = cc_scenes.observables(cfg, scene, cc_run.run_liggghts(cfg, scene, 2.5e-7, tmp_path), 2.5e-7)
    assert out["restitution"] == pytest.approx(0.900, abs=5e-4)


@pytest.fixture(scope="module")
def three_way(tmp_path_factory):
    if not liggghts.available():
        pytest.skip("LIGGGHTS is not installed")
    cfg, _ = load_config("lwd", "paper")
    scenes = (cc_scenes.Impact("pair", 1.0, alpha=0.0), cc_scenes.Impact("pair", 1.0), cc_scenes.Impact("wall", 1.0),
              cc_scenes.Impact("wall", 1.0, 45.0))
    return cc_run.crosscheck(cfg, tmp_path_factory.mktemp("cc3"), scenes=scenes, timesteps=(2.5e-7,), with_liggghts=True,
                           moist_scenes=())


@needs_liggghts
def test_liggghts_normal_impacts_match_the_kernel_to_1e_5(three_way):
    for r in three_way:
        if r.observable in ("max overlap (m)", "contact time (s)", "restitution"):
            assert abs(r.liggghts_vs_kernel) < 1e-5, (r.scene, r.observable, r.liggghts_vs_kernel)


@needs_liggghts
def test_liggghts_oblique_impact_differs_only_in_the_tangential_law(three_way):
    # its tangential damping is sqrt(2/3) of the report's and its sliding rule is its own:
    # measured 0.07 % (rebound) and 0.1 % (spin) at 45 degrees
    for r in three_way:
        if r.observable in ("tangential rebound", "spin"):
            assert 0.0 < abs(r.liggghts_vs_kernel) < 0.02


def test_a_missing_liggghts_is_a_clear_error_before_anything_runs(tmp_path, monkeypatch):
    monkeypatch.setenv("GRANLAB_LIGGGHTS", str(tmp_path / "no-such-liggghts"))
    proc = granlab_cli("crosscheck", "--out", str(tmp_path / "cc"), "--engines", "lammps,kernel,liggghts")
    assert proc.returncode == 3 and "apt-get install liggghts" in proc.stderr
    assert not (tmp_path / "cc").exists()


@needs_liggghts
def test_a_small_bed_settles_alike_on_lammps_and_liggghts(tmp_path):
    from conftest import TINY
    cfg, _ = load_config("lwd", "demo", files=(TINY,))
    beds = cc_run.settle_bed(cfg, tmp_path, 0.3)
    a, g = beds["lammps"], beds["liggghts"]
    # 120 particles of 7-22 mm in a 70 mm cylinder: measured mean z -0.05 %, fill height and
    # solid fraction about 3 % (the top particle); the demo bed (450, 0.5 s): -2.4 %, +0.4 %, -0.4 %
    assert g.mean_z_m == pytest.approx(a.mean_z_m, rel=0.02)
    assert g.fill_height_m == pytest.approx(a.fill_height_m, rel=0.06)
    assert g.solid_fraction == pytest.approx(a.solid_fraction, rel=0.06)
    assert 0.2 < a.solid_fraction < 0.7


@needs_liggghts
def test_liggghts_capillary_bridge_breaks_at_lians_gap_and_stays_near_model_one(tmp_path):
    # easo/capillary/viscous (Soulie's fit) against granlab's toroidal Model I, same volume,
    # angle and surface tension; measured: rupture 2.118 against 2.120 mm (sampling 8 um), force
    # +23 % at contact, within 5 % from 0.6 to 1.5 mm, -10 % near rupture
    cfg, _ = load_config("lwd", "paper")
    c = cc_run.compare_capillary(cfg, tmp_path)
    assert c.rupture_liggghts_m == pytest.approx(c.rupture_model_one_m, rel=0.01)
    inside = (c.gap_m > 0.3 * c.rupture_model_one_m) & (c.gap_m < 0.7 * c.rupture_model_one_m)
    assert inside.sum() > 50
    np.testing.assert_allclose(c.liggghts_n[inside], c.model_one_n[inside], rtol=0.06)
    assert 1.1 < c.liggghts_n[0] / c.model_one_n[0] < 1.4
    assert "rupture gap" in cc_tables.capillary_table(c)


@needs_liggghts
def test_a_liggghts_body_falls_under_gravity_and_its_load_like_the_equation_of_motion(tmp_path):
    """The LIGGGHTS body (mesh disc moved by its tracker atom) released above the bed, before
    it touches: z(t) = z0 + vz0 t - g t^2/2 - F t^3 / (6 M t_rise) while the pulse rises."""
    import dataclasses
    from conftest import TINY
    from granlab.chain.registry import STAGES
    from granlab.run.manifest import stage_scene
    cfg, _ = load_config("lwd", "demo", files=(TINY,))
    scene = stage_scene(STAGES["lwd-load"], cfg)
    load = dataclasses.replace(cc_scenes.LoadedBody.plate(cfg), rise_s=0.004, fall_s=0.004, after_s=0.002)
    data = cc_run.settled_bed_data(cfg, tmp_path / "bed", stage_scene(STAGES["lwd-drop"], cfg), 0.02)
    z0, vz0 = cc_scenes.rest_z(cc_run.bed_from_data(data), load.footprint_m) + 0.05, -0.1
    (tmp_path / "plate").mkdir()
    cc_run.loaded_liggghts(cfg, tmp_path / "plate", data, scene, load, z0, vz0)
    t, z, vz = np.loadtxt(tmp_path / "plate" / "body.txt", ndmin=2).T
    g, rising = scene.common.gravity, t < load.rise_s
    assert rising.sum() > 100
    expected = z0 + vz0 * t - 0.5 * g * t**2 - load.peak_n * t**3 / (6.0 * load.mass_kg * load.rise_s)
    # velocity Verlet is exact to O(dt^2) here (the load is cubic in t); measured 1e-11 m
    np.testing.assert_allclose(z[rising], expected[rising], rtol=0, atol=1e-9)
    assert z[-1] > z0 - 0.01   # it has not reached the bed


@needs_liggghts
def test_the_plate_loaded_on_a_small_bed_deflects_alike_on_lammps_and_liggghts(tmp_path):
    """The second engine: the LWD plate as a LIGGGHTS body, from the same seated state under the same
    pulse as granlab's fix granlab/body on LAMMPS: measured +0.57 % peak deflection on the tiny
    bed (the demo bed: -15 %, half of it LIGGGHTS's incremental tangential spring, README)."""
    from conftest import tiny_plates
    plates, load = tiny_plates(tmp_path, ("lammps", "liggghts"))
    a, b = plates["lammps"], plates["liggghts"]
    assert a.peak_sink_um > 5.0
    assert b.peak_sink_um == pytest.approx(a.peak_sink_um, rel=0.02)
    assert "liggghts / LAMMPS - 1" in cc_tables.loaded_table(plates, load)


@needs_liggghts
def test_the_lwd_chain_runs_on_liggghts_from_the_same_stage_files(tmp_path):
    """The second engine: `granlab run lwd --engine liggghts` on the tiny scene: every stage complete with
    the engine recorded, the same engine-neutral outputs (histories, summary, Delta and E_LWD)."""
    import json
    from conftest import TINY
    run = tmp_path / "lig run"
    proc = granlab_cli("run", "lwd", "--run", str(run), "--config", str(TINY), "--engine", "liggghts")
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((run / "summary.json").read_text())
    assert summary["engine"] == "LIGGGHTS-PUBLIC 3.8.0"
    # the tiny bed's pulses end by their caps: a pulse can start with the plate still rising and
    # peak below its start (its peak during loading negative, the phase's largest deflection too)
    assert len(summary["peak_deflections_um"]) == 3 and math.isfinite(summary["delta_um"])
    assert max(summary["max_deflections_um"]) > 0.0 and math.isfinite(summary["e_lwd_mpa"])
    for name in ("lwd-drop", "lwd-compact", "lwd-plate", "lwd-load"):
        man = json.loads((run / name / "stage.json").read_text())
        assert man["status"] == "complete" and man["engine"].startswith("LIGGGHTS")
        assert (run / name / "history.csv").exists() and (run / name / "bed.dump").exists()
    # the bed dump holds the particles only, not the bodies' tracker atom
    assert len((run / "lwd-load" / "bed.dump").read_text().splitlines()) == 9 + 120
    status = granlab_cli("status", "--run", str(run))
    assert status.returncode == 0 and "lwd-load" in status.stdout


@pytest.mark.parametrize("args, key", [
    (("run", "dcp", "--engine", "liggghts"), "numerics.engine = 'liggghts' runs the LWD chain only"),
    (("run", "lwd", "--engine", "liggghts", "--set", "moisture.model=exponential", "--set", "moisture.fmax_n=0.2",
      "--set", "moisture.scr_m=0.001"), "needs granlab's pair granlab/hill"),
    (("run", "lwd", "--engine", "liggghts", "--set", "contact.pair_style=hill"), "contact.pair_style"),
    (("run", "lwd", "--engine", "liggghts", "--np", "2"), "--np 2"),
])
def test_what_liggghts_cannot_do_is_refused_before_anything_runs(tmp_path, args, key):
    proc = granlab_cli(*args[:2], "--run", str(tmp_path / "r"), *args[2:])
    assert proc.returncode == 2, proc.stderr
    assert key in proc.stderr
    assert not any((tmp_path / "r").glob("*-drop"))


@needs_liggghts
def test_a_liggghts_chain_killed_inside_compaction_and_a_load_pulse_resumes_to_completion(tmp_path):
    """Resume on LIGGGHTS: killed into the second lid impact and into the second load pulse, the
    same command resumes from the last impact's restart (the lid's mesh placed again, the plate's
    restored from the restart) and completes with every phase once."""
    import json
    import sys
    from conftest import TINY
    from test_resume import kill_after
    run = tmp_path / "run"
    cmd = [sys.executable, "-m", "granlab", "run", "lwd", "--run", str(run), "--config", str(TINY),
           "--engine", "liggghts"]
    kill_after(cmd, f"{run}/.lwd-compact.*/impact_1.restart", 0.3)
    kill_after(cmd, f"{run}/.lwd-load.*/impact_1.restart", 0.3)
    proc = granlab_cli(*cmd[3:])
    assert proc.returncode == 0, proc.stderr
    for name, phases in (("lwd-compact", [1, 2, 3, 4]), ("lwd-load", [1, 2, 3])):  # compaction: 2 drops, lid off, settle
        man = json.loads((run / name / "stage.json").read_text())
        assert man["resumed_after_phases"] >= 1
        assert [e["phase"] for e in man["events"]] == phases
    summary = json.loads((run / "summary.json").read_text())
    assert math.isfinite(summary["delta_um"]) and max(summary["max_deflections_um"]) > 0.0
