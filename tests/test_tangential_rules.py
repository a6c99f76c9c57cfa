"""The three tangential rules (docs/contact-law.md) on two-body scenes of any kind: each rule
the same on granlab/hill, fix granlab/body and the reference kernel; the memo's stick test
against LAMMPS's order on the oblique steel impact; the energy audit."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import numpy as np
import pytest

from granlab.studies import scenes
from granlab.config.chain import load_config
from granlab.errors import ConfigError
from granlab.studies.scenes import SceneSphere, SceneWall, TwoBodyScene

STEEL = dict(density_kg_m3=7850.0, youngs_modulus_pa=208e9, poisson_ratio=0.3)
R, MU, VN = 1e-5, 0.3, 5.0


def steel_pair(psi: float, **kw) -> TwoBodyScene:
    """Two 10 um steel spheres, normal approach 5 m/s, tangential psi mu v_n, no spin, elastic."""
    vt = psi * MU * VN
    return TwoBodyScene(f"steel pair psi {psi:g}",
                        (SceneSphere(R, position_m=(0.0, 0.0, 0.0), velocity_m_s=(0.5 * VN, 0.5 * vt, 0.0), **STEEL),
                         SceneSphere(R, position_m=(2 * R + 1e-8, 0.0, 0.0), velocity_m_s=(-0.5 * VN, -0.5 * vt, 0.0),
                                     **STEEL)), friction=MU, **kw)


def granite_on_steel(psi: float, **kw) -> TwoBodyScene:
    """A 2 mm granite sphere onto a steel wall, damped (alpha 0.07)."""
    return TwoBodyScene(f"granite on steel psi {psi:g}",
                        (SceneSphere(2e-3, 2650.0, 29e9, 0.15, (0.0, 0.0, 2e-3 + 1e-7), (psi * 0.3, 0.0, -1.0)),),
                        wall=SceneWall(210e9, 0.3), friction=0.3, damping_alpha=0.07, **kw)


@pytest.fixture(scope="module")
def psi4(tmp_path_factory):
    """The steel pair at psi 4 on every engine but LIGGGHTS: observables per engine."""
    return scenes.compare(steel_pair(4.0), tmp_path_factory.mktemp("psi4"))


@pytest.mark.parametrize("rule", scenes.RULES)
@pytest.mark.parametrize("make", [steel_pair, granite_on_steel], ids=["sphere-sphere", "sphere-wall"])
def test_the_kernel_equals_granlab_hill_and_granlab_body_for_each_rule(tmp_path, rule, make):
    scene = make(4.0)
    hill, kern = scenes.run(scene, f"hill-{rule}", tmp_path), scenes.run(scene, f"kernel-{rule}", tmp_path)
    for name in ("x", "v", "w", "f"):
        a, b = getattr(hill, name), getattr(kern, name)
        scale = np.abs(b).max()
        assert np.abs(a - b).max() <= 1e-9 * scale, name


def test_memo_and_lammps_order_part_at_psi_4_as_measured(psi4):
    # contact-point tangential velocity after over mu v_n: the memo's stick test gives -2.929,
    # LAMMPS's order (incremental on granlab/hill, pair granular) -1.43 / -1.41
    ratio = {k: r["v_t'/(mu v_n)"] for k, r in psi4.items()}
    assert ratio["hill-memo"] == pytest.approx(-2.929, abs=2e-3)
    assert ratio["hill-incremental"] == pytest.approx(-1.425, abs=2e-3)
    assert ratio["granular"] == pytest.approx(ratio["hill-incremental"], rel=0.015)


@pytest.mark.parametrize("make", [steel_pair, granite_on_steel], ids=["sphere-sphere", "sphere-wall"])
def test_the_incremental_rule_with_pair_granulars_conventions_is_pair_granular(tmp_path, make):
    # friction limit mu |Fn| and LAMMPS's contact geometry (velocity at the radii, the overlap
    # only projected): every observable to 1e-8
    res = scenes.compare(make(4.0), tmp_path, ["granular", "hill-as-granular"])
    g, h = res["granular"], res["hill-as-granular"]
    for k in g:
        if k != "wall time (s)" and "/ E0" not in k:
            assert h[k] == pytest.approx(g[k], rel=1e-8), k


def test_demp_on_a_contact_whose_plane_turns_little_is_incremental(psi4):
    a, b = psi4["hill-demp"], psi4["hill-incremental"]
    assert all(a[k] == pytest.approx(b[k], rel=1e-4, abs=1e-9) for k in a if k != "wall time (s)")


@pytest.mark.parametrize("psi", [1.0, 8.0])
def test_far_from_the_transition_the_rules_agree(tmp_path, psi):
    # psi 1: sticking most of the contact, psi 8: sliding throughout (report's 0.02)
    res = scenes.compare(steel_pair(psi), tmp_path, ["hill-memo", "hill-incremental", "granular"])
    ratios = [r["v_t'/(mu v_n)"] for r in res.values()]
    assert max(ratios) - min(ratios) < 0.05


def test_the_normal_observables_are_hertz_for_every_engine(psi4):
    from granlab.physics.numerics import hertz_contact_time, hertz_max_overlap
    scene = steel_pair(4.0)
    dmax = hertz_max_overlap(scene.meff, scene.reff, scene.eeff, VN)
    tc = hertz_contact_time(scene.meff, scene.reff, scene.eeff, VN)
    for r in psi4.values():
        assert r["max overlap (m)"] == pytest.approx(dmax, rel=5e-3)
        assert r["contact time (s)"] == pytest.approx(tc, rel=5e-3)


def test_the_energy_audit_closes_as_dt_squared(tmp_path):
    # a damped impact (an elastic one's residual changes sign with dt: no clean order to fit)
    base = granite_on_steel(2.0)
    residual = []
    for steps in (200, 400, 800):
        scene = dataclasses.replace(base, steps_per_contact=steps)
        residual.append(abs(scenes.audit(scene, scenes.run(scene, "hill-incremental", tmp_path)).residual))
    order = [math.log2(residual[k] / residual[k + 1]) for k in range(2)]
    assert all(1.8 < p < 2.5 for p in order), residual
    assert residual[-1] < 1e-6


def test_the_memo_stick_test_makes_energy_at_a_sliding_step_where_incremental_takes_it(psi4):
    # per step, the energy the tangential force took less what its spring stored (scenes.audit)
    assert psi4["hill-memo"]["min sliding dissipation / E0 per s"] < -1e6
    assert psi4["hill-incremental"]["min sliding dissipation / E0 per s"] > 0.0


def test_an_elastic_sliding_impact_loses_only_what_friction_takes(psi4):
    for r in psi4.values():
        assert abs(r["normal damping / E0"]) < 1e-12
        assert r["audit residual / E0"] == pytest.approx(0.0, abs=1e-6)
        assert r["tangential work / E0"] == pytest.approx(r["energy lost / E0"], abs=1e-6)


def test_a_scene_file_gives_the_same_scene_as_python(tmp_path):
    scene = scenes.load_scene("steel-pair-psi4")
    assert scene.approach_speed == pytest.approx(5.0) and scene.friction == 0.3
    assert scene.contact_time == pytest.approx(steel_pair(4.0).contact_time, rel=1e-6)


@pytest.mark.parametrize("text,message", [
    ("[scene]\nfriction = 0.3\n[[sphere]]\nradius_m = 1.0\n", "missing key(s) density_kg_m3"),
    ("[[sphere]]\nradius_m = 0.01\ndensity_kg_m3 = 2650\nyoungs_modulus_pa = 29e9\npoisson_ratio = 0.15\n"
     "position_m = [0, 0, 0.02]\nvelocity_m_s = [0, 0, -1]\ncolour = 1\n[wall]\nyoungs_modulus_pa = 2e11\n"
     "poisson_ratio = 0.3\n", "unknown key(s) colour"),
    ("[[sphere]]\nradius_m = 0.01\ndensity_kg_m3 = 2650\nyoungs_modulus_pa = 29e9\npoisson_ratio = 0.15\n"
     "position_m = [0, 0, 0.005]\nvelocity_m_s = [0, 0, -1]\n[wall]\nyoungs_modulus_pa = 2e11\n"
     "poisson_ratio = 0.3\n", "overlap at the start"),
    ("[[sphere]]\nradius_m = 0.01\ndensity_kg_m3 = 2650\nyoungs_modulus_pa = 29e9\npoisson_ratio = 0.15\n"
     "position_m = [0, 0, 0.02]\nvelocity_m_s = [0, 0, 1]\n[wall]\nyoungs_modulus_pa = 2e11\n"
     "poisson_ratio = 0.3\n", "do not approach"),
    ("[[sphere]]\nradius_m = -0.01\ndensity_kg_m3 = 2650\nyoungs_modulus_pa = 29e9\npoisson_ratio = 0.15\n"
     "position_m = [0, 0, 0.02]\n[wall]\nyoungs_modulus_pa = 2e11\npoisson_ratio = 0.3\n", "radius_m must be"),
    ("[[sphere]]\nradius_m = 0.01\ndensity_kg_m3 = 2650\nyoungs_modulus_pa = 29e9\npoisson_ratio = 0.15\n"
     "position_m = [0, 0.02]\n[wall]\nyoungs_modulus_pa = 2e11\npoisson_ratio = 0.3\n", "three finite numbers"),
])
def test_a_bad_scene_file_is_refused_saying_what_is_wrong(tmp_path, text, message):
    path = tmp_path / "bad.scene.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        scenes.load_scene(path)


def test_a_large_sphere_fits_its_box(tmp_path):
    # 0.1 m radius: the box is sized from the scene (a fixed +-0.05 m box created no atoms)
    big = TwoBodyScene("big", (SceneSphere(0.1, 2650.0, 29e9, 0.15, (0.0, 0.0, 0.1001), (0.2, 0.0, -1.0)),),
                       wall=SceneWall(210e9, 0.3), friction=0.3, damping_alpha=0.07, steps_per_contact=100)
    res = scenes.compare(big, tmp_path, ["granular", "hill-memo"])
    assert res["granular"]["normal restitution"] == pytest.approx(res["hill-memo"]["normal restitution"], rel=1e-6)


def test_the_tangential_rule_is_a_contact_setting_of_the_chain():
    cfg, _ = load_config("lwd", "demo", sets=("contact.tangential_rule=incremental", "contact.pair_style=hill"))
    from granlab.chain.model import Scene
    style, _ = Scene(cfg).contact_law()
    assert style.endswith("tangential incremental")
    with pytest.raises(ConfigError, match="tangential_rule"):
        load_config("lwd", "demo", sets=("contact.tangential_rule=rotated",))
    with pytest.raises(ConfigError, match="LIGGGHTS uses its own"):
        load_config("lwd", "demo", sets=("contact.tangential_rule=demp", "numerics.engine=liggghts"))


def test_crosscheck_runs_a_scene_file_on_every_engine_in_one_table(tmp_path):
    out = subprocess.run([sys.executable, "-m", "granlab", "crosscheck", "--scene", "granite-on-steel",
                          "--out", str(tmp_path)], capture_output=True, text=True, check=True).stdout
    for name in scenes.engines():
        assert name in out.splitlines()[1]
    assert "rebound angle (deg)" in out and (tmp_path / "kernel-demp-forces.csv").exists()
    assert len((tmp_path / "scene.csv").read_text().splitlines()) > 10


# ---- ten oblique scenes across the stick-slip transition (slow: about 2 minutes) ----

AUDIT_STEPS = (200, 400, 800)


@pytest.fixture(scope="module")
def audited(tmp_path_factory):
    """Each audit scene at three time steps on every engine: observables[scene][engine][k]."""
    from granlab.engines.liggghts import available
    names = scenes.engines(available())
    out = {}
    for scene in scenes.audit_scenes():
        work = tmp_path_factory.mktemp("audit")
        out[scene.name] = {n: [] for n in names}
        for steps in AUDIT_STEPS:
            s = dataclasses.replace(scene, steps_per_contact=steps)
            for n in names:
                out[scene.name][n].append(scenes.observables(s, scenes.run(s, n, work)))
    return out


@pytest.mark.slow
def test_the_audit_residual_falls_as_dt_squared_below_1e6_for_every_engine_and_rule(audited):
    for scene, per in audited.items():
        for name, runs in per.items():
            r = [abs(o["audit residual / E0"]) for o in runs]
            assert r[-1] < 1e-6, (scene, name, r)
            assert all(math.log2(r[k] / r[k + 1]) > 1.5 for k in range(2)), (scene, name, r)


@pytest.mark.slow
def test_on_every_audit_scene_the_kernel_is_granlab_hill_and_as_granular_is_pair_granular(audited):
    for scene, per in audited.items():
        for k, g in per["granular"][-1].items():
            if k == "wall time (s)" or "/ E0" in k:
                continue
            assert per["hill-as-granular"][-1][k] == pytest.approx(g, rel=1e-8), (scene, k)
            for rule in scenes.RULES:
                assert per[f"kernel-{rule}"][-1][k] == pytest.approx(per[f"hill-{rule}"][-1][k], rel=1e-9), (scene, k)


@pytest.mark.slow
def test_only_the_memo_rule_makes_energy_at_sliding_steps_of_the_elastic_audit_scenes(audited):
    elastic = [s.name for s in scenes.audit_scenes() if s.damping_alpha == 0.0]
    made = {name: min(per["hill-memo"][-1]["min sliding dissipation / E0 per s"], 0.0) for name, per in audited.items()
            if name in elastic}
    assert all(v < 0.0 for v in made.values()), made           # the memo's rule, in every elastic scene
    for name in elastic:
        for engine in ("granular", "hill-incremental", "hill-demp", "hill-as-granular"):
            assert audited[name][engine][-1]["min sliding dissipation / E0 per s"] > 0.0, (name, engine)


@pytest.mark.parametrize("material", sorted(scenes.MATERIALS))
def test_hertz_and_the_gross_sliding_limit_for_each_material_on_every_engine(tmp_path, material):
    # elastic, psi 12: sliding throughout, so the tangential impulse is mu times the normal one
    # and the contact point loses 7/2 mu (1 + e) v_n, the spin gains 5/2 mu (1 + e) v_n / R with
    # the lever arm R; the memo's arm R - d/2 (memo eq. 1) moves both by up to d_max / R (4 % for
    # the rubber, 0.2 % for steel and granite)
    from granlab.physics.numerics import hertz_contact_time, hertz_max_overlap
    radius, speed, mu = 0.004, 1.0, 0.3
    scene = scenes.oblique(f"{material} psi 12", material, radius, speed, 12.0, mu, 0.0, "steel")
    d_max = hertz_max_overlap(scene.meff, radius, scene.eeff, speed)
    for name, r in scenes.compare(scene, tmp_path).items():
        assert r["max overlap (m)"] == pytest.approx(d_max, rel=5e-3)
        assert r["contact time (s)"] == pytest.approx(hertz_contact_time(scene.meff, radius, scene.eeff, speed),
                                                      rel=5e-3)
        e = r["normal restitution"]
        arm = 5e-3 if name in ("granular", "hill-as-granular", "kernel-as-granular") else 5e-3 + d_max / radius
        assert r["v_t'/(mu v_n)"] == pytest.approx(12.0 - 3.5 * (1.0 + e), rel=arm), name
        assert abs(r["spin after (rad/s)"]) == pytest.approx(2.5 * mu * (1.0 + e) * speed / radius, rel=arm), name
