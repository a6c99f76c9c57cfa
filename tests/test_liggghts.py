"""LIGGGHTS-PUBLIC as the third voice of the cross-checks (issue 8): the damping mapping derived
from its Hertz law, and the two-body scenes against the kernel."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from conftest import granlab_cli
from granlab import crosscheck as cc
from granlab import liggghts
from granlab.config import load_config

needs_liggghts = pytest.mark.skipif(
    not liggghts.available() and not os.environ.get("GRANLAB_REQUIRE_LIGGGHTS"),
    reason="LIGGGHTS is not installed (apt-get install liggghts)")


def test_the_restitution_that_gives_alpha_0_07_is_0_90629():
    # alpha = sqrt(5) |beta| (liggghts.py docstring); DESIGN 2: integrating the law gives 0.906
    assert liggghts.restitution_for_alpha(0.07) == pytest.approx(0.906290, abs=2e-6)
    assert liggghts.alpha_for_restitution(liggghts.restitution_for_alpha(0.07)) == pytest.approx(0.07, rel=1e-12)
    assert liggghts.tangential_damping_ratio() == pytest.approx(math.sqrt(2.0 / 3.0))


@needs_liggghts
def test_a_two_sphere_impact_with_e_0_9_rebounds_at_0_900(tmp_path):
    cfg, _ = load_config("lwd", "paper", sets=(f"contact.damping_alpha={liggghts.alpha_for_restitution(0.9)!r}",))
    scene = cc.Impact("pair", 1.0)
    out = cc.observables(cfg, scene, cc.run_liggghts(cfg, scene, 2.5e-7, tmp_path), 2.5e-7)
    assert out["restitution"] == pytest.approx(0.900, abs=5e-4)


@pytest.fixture(scope="module")
def three_way(tmp_path_factory):
    if not liggghts.available():
        pytest.skip("LIGGGHTS is not installed")
    cfg, _ = load_config("lwd", "paper")
    scenes = (cc.Impact("pair", 1.0, alpha=0.0), cc.Impact("pair", 1.0), cc.Impact("wall", 1.0),
              cc.Impact("wall", 1.0, 45.0))
    return cc.crosscheck(cfg, tmp_path_factory.mktemp("cc3"), scenes=scenes, timesteps=(2.5e-7,), with_liggghts=True,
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
    beds = cc.settle_bed(cfg, tmp_path, 0.3)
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
    c = cc.compare_capillary(cfg, tmp_path)
    assert c.rupture_liggghts_m == pytest.approx(c.rupture_model_one_m, rel=0.01)
    inside = (c.gap_m > 0.3 * c.rupture_model_one_m) & (c.gap_m < 0.7 * c.rupture_model_one_m)
    assert inside.sum() > 50
    np.testing.assert_allclose(c.liggghts_n[inside], c.model_one_n[inside], rtol=0.06)
    assert 1.1 < c.liggghts_n[0] / c.model_one_n[0] < 1.4
    assert "rupture gap" in cc.capillary_table(c)
