"""Cross-checks of the two-body scenes (DESIGN 6): kernel against analytic Hertz and the damping
law, LAMMPS against the kernel, at dt = 0.25 us."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granlab.studies.crosscheck import runners as cc_run, scenes as cc_scenes, tables as cc_tables
from granlab.config.chain import load_config

DT = 2.5e-7


@pytest.fixture(scope="module")
def rows(tmp_path_factory):
    cfg, _ = load_config("lwd", "paper")
    scenes = (cc_scenes.Impact("pair", 1.0, alpha=0.0), cc_scenes.Impact("wall", 1.0, alpha=0.0), cc_scenes.Impact("pair", 1.0),
              cc_scenes.Impact("wall", 1.0, 20.0), cc_scenes.Impact("wall", 1.0, 70.0))
    return cc_run.crosscheck(cfg, tmp_path_factory.mktemp("cc"), scenes=scenes, timesteps=(DT,), moist_scenes=())


def test_kernel_matches_hertz_maximum_overlap_and_contact_time(rows):
    hertz = [r for r in rows if r.observable in ("max overlap (m)", "contact time (s)") and r.analytic == r.analytic]
    assert len(hertz) == 4
    assert all(abs(r.kernel_vs_analytic) < 0.005 for r in hertz), cc_tables.table(hertz)


def test_kernel_restitution_is_that_of_the_damping_law(rows):
    e = [r for r in rows if r.observable == "restitution" and r.scene.startswith("pair 1 m/s, damped")]
    assert e and abs(e[0].kernel_vs_analytic) < 0.005 and e[0].kernel == pytest.approx(0.906, abs=1e-3)


def test_lammps_agrees_with_the_kernel_on_every_two_body_observable(rows):
    # within 1 % with LAMMPS's own sliding rule and lever arms in the kernel; with the memo's,
    # the normal observables still agree to rounding and the tangential ones within 2 %
    assert all(abs(r.lammps_vs_kernel_lammps_rules) < 0.01 for r in rows), cc_tables.table(rows)
    assert all(abs(r.lammps_vs_kernel) < 1e-9 for r in rows if r.observable in ("max overlap (m)", "restitution"))
    assert all(abs(r.lammps_vs_kernel) < 0.02 for r in rows), cc_tables.table(rows)


def test_crosscheck_writes_its_table(tmp_path, rows):
    cc_tables.write_csv(rows, tmp_path / "c.csv")
    assert len((tmp_path / "c.csv").read_text().splitlines()) == len(rows) + 1
    assert cc_tables.plot(rows, tmp_path / "c.png") and (tmp_path / "c.png").stat().st_size > 1000


def test_the_kernel_reads_the_same_bed_and_moves_it_as_lammps(tmp_path):
    # the first 10 ms of the tiny bed's drop (6600 steps, first contacts): the kernel builds its
    # bed from the same data file; measured 4e-7 in mean height, 3e-4 in the fastest particle
    from conftest import TINY
    cfg, _ = load_config("lwd", "demo", files=(TINY,))
    beds = cc_run.settle_bed(cfg, tmp_path, 0.01, engines=("lammps", "kernel"))
    a, k = beds["lammps"], beds["kernel"]
    assert k.mean_z_m == pytest.approx(a.mean_z_m, rel=1e-5)
    assert k.fill_height_m == pytest.approx(a.fill_height_m, rel=1e-5)
    assert k.max_speed_m_s == pytest.approx(a.max_speed_m_s, rel=1e-2)


def test_the_plate_loaded_on_a_small_bed_deflects_alike_on_lammps_and_the_kernel(tmp_path):
    """The cross-check of DESIGN 6: granlab's plate (fix granlab/body) and the kernel's disc, from the same seated
    state under the same pulse: the peak deflection within 1 % under the same tangential rules."""
    from conftest import tiny_plates
    plates, load = tiny_plates(tmp_path, ("lammps", "kernel-lammps-rules"))
    a, b = plates["lammps"], plates["kernel-lammps-rules"]
    assert a.peak_sink_um > 5.0
    assert b.peak_sink_um == pytest.approx(a.peak_sink_um, rel=0.01)
    assert "kernel-lammps-rules / LAMMPS - 1" in cc_tables.loaded_table(plates, load)


def test_a_moist_pair_released_inside_rupture_meets_alike_on_both_engines(tmp_path):
    # pair granlab/hill (exponential form inside the law) against the kernel's moisture, the
    # report's 8 % example (Fmax 0.225 N, Scr 1.06 mm): measured 1e-14 in overlap and gap
    cfg, _ = load_config("lwd", "paper")
    rows = {r.observable: r for r in cc_run.moist_rows(cfg, cc_scenes.MoistRelease(0.75), 1e-6, tmp_path)}
    assert rows["time to contact (s)"].lammps == rows["time to contact (s)"].kernel > 0.0
    assert rows["max overlap (m)"].lammps == pytest.approx(rows["max overlap (m)"].kernel, rel=1e-9)
    assert rows["max overlap (m)"].kernel > 1e-6
    assert rows["final gap (m)"].lammps == pytest.approx(rows["final gap (m)"].kernel, rel=1e-9)


def test_a_moist_pair_released_beyond_rupture_stays_apart_on_both_engines(tmp_path):
    cfg, _ = load_config("lwd", "paper")
    scene = cc_scenes.MoistRelease(1.05)
    rows = {r.observable: r for r in cc_run.moist_rows(cfg, scene, 2e-6, tmp_path)}
    assert rows["final gap (m)"].lammps == pytest.approx(scene.gap, rel=1e-12)
    assert rows["final gap (m)"].kernel == pytest.approx(scene.gap, rel=1e-12)
    assert rows["max overlap (m)"].lammps == rows["max overlap (m)"].kernel == 0.0


def test_the_kernel_cone_rod_has_granlab_bodys_profile():
    """Report 4.3.3 profile (apex 60 deg, tip 1 mm, rod 10 mm, tip's lowest point at z = 0):
    1 mm overlaps below the tip sphere, on the cone face and beside the rod, worked by hand."""
    from granlab.kernel.dem import ConeRod
    cone = ConeRod(0.01, 60.0, 0.001, 13.0, 0.0)
    s3 = math.sqrt(3.0)
    # face point at z = 5 mm: rho = (z - z_apex) tan 30 deg, z_apex = 1 mm - 1 mm / sin 30 deg = -1 mm
    face = np.array([0.006 / s3, 0.0, 0.005]) + 0.004 * np.array([s3 / 2.0, 0.0, -0.5])
    x = np.array([[0.0, 0.0, -0.004], face, [0.02, 0.0, 0.1]])
    delta, n, rbody = cone.contact(0.0, x, np.array([0.005, 0.005, 0.011]))
    np.testing.assert_allclose(delta, [0.001, 0.001, 0.001], atol=1e-15)
    np.testing.assert_allclose(n, [[0, 0, -1], [s3 / 2.0, 0, -0.5], [1, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(rbody, [0.001, 0.0, 0.0])


def test_one_cone_blow_on_a_small_bed_sinks_alike_on_lammps_and_the_kernel(tmp_path):
    """The cross-check of DESIGN 6: granlab's cone-rod (fix granlab/body cone) and the kernel's, one triangular blow
    (105 kN, 50 + 50 us) from the same seated state on the tiny DCP bed: the sink within 2 %
    under the same tangential rules (measured -0.87 % with a 1.2 s settle, 0.3 s seat)."""
    import dataclasses
    from conftest import TINY_DCP
    cfg, _ = load_config("dcp", "demo", files=(TINY_DCP,))
    from granlab.engines import liggghts
    cone = cc_scenes.LoadedBody.cone(cfg, after_s=0.005)
    with_liggghts = ("liggghts",) if liggghts.available() else ()
    states = cc_run.loaded_bed(cfg, tmp_path, 1.2, 0.3, cone, engines=("lammps", "kernel-lammps-rules") + with_liggghts)
    a, b = states["lammps"], states["kernel-lammps-rules"]
    assert a.peak_sink_um > 500.0
    assert b.peak_sink_um == pytest.approx(a.peak_sink_um, rel=0.02)
    if with_liggghts:   # the cone-rod as a LIGGGHTS mesh body: +0.31 % here, +269 % on the demo bed
        assert states["liggghts"].peak_sink_um == pytest.approx(a.peak_sink_um, rel=0.02)
    assert "cone-rod, one blow" in cc_tables.loaded_table(states, cone)
    assert dataclasses.replace(cone, after_s=0.0).seconds == pytest.approx(1e-4)
