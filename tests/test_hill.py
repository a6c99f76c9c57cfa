"""pair granlab/hill: the report's contact law with moisture inside it (DESIGN 2, memo eqs. 9-12)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granlab.physics import moisture
from granlab.physics.contact import Material, effective_modulus, effective_shear_modulus, lammps_coeffs
from granlab.engines.decks import preamble
from conftest import run_lammps, run_lmp

GRANITE = Material(29e9, 0.15, 2650.0)
EEFF, GEFF = effective_modulus(GRANITE, GRANITE), effective_shear_modulus(GRANITE, GRANITE)
RI, RJ = 5e-3, 3e-3          # unequal radii
FMAX, RM, SCR = 0.8, 6e-3, 1.0e-3
TAU = 80.5e3
VOLUME, THETA, GAMMA = (2 * 1.06e-3) ** 3, 0.1, 7.56
FORMS = {
    "exponential": (f"exponential {FMAX} {RM} {SCR}", lambda s: moisture.exponential_force(s, FMAX, RM, SCR)),
    "suction": (f"suction {TAU}", lambda s: moisture.suction_force(s, RI, RJ, TAU)),
    "bridge": (f"bridge {VOLUME} {THETA} {GAMMA}",
               lambda s: moisture.bridge_force(s, RI, RJ, VOLUME, THETA, GAMMA)),
}


def header(plugin: str, skin: float = 8e-3) -> str:
    return preamble(plugin) + f"""
region box block -0.05 0.05 -0.5 3.0 -0.05 0.05
create_box 1 box
neighbor {skin} bin
neigh_modify delay 0 every 1 check yes
timestep 1e-7
"""


def pair_row(gaps: np.ndarray, ri: float = RI, rj: float = RJ) -> str:
    """Isolated pairs, one per gap, 0.1 m apart along y: sphere i at x = 0, j at x = ri + rj + gap."""
    lines = []
    for k, gap in enumerate(float(g) for g in gaps):
        y = 0.1 * k
        lines += [f"create_atoms 1 single 0 {y} 0", f"create_atoms 1 single {ri + rj + gap!r} {y} 0"]
    lines += ["variable odd atom id%2", "group iside variable odd", "group jside subtract all iside",
              f"set group iside diameter {2 * ri}", f"set group jside diameter {2 * rj}",
              f"set group all density {GRANITE.density_kg_m3}"]
    return "\n".join(lines) + "\n"


def forces_on_i(lmp, n: int) -> np.ndarray:
    f = np.array(lmp.numpy.extract_atom("f")[: 2 * n], dtype=float)
    ids = np.array(lmp.numpy.extract_atom("id")[: 2 * n])
    return f[np.argsort(ids)][0::2]


GAPS = np.array([-4e-5, -1e-5, 0.0, 1e-5, 2e-4, 5e-4, 9e-4, 1.5e-3, 1.9e-3, 2.05e-3, 2.5e-3, 3.5e-3, 4.5e-3])


def hertz(gap: float) -> float:
    delta = max(0.0, -gap)
    return 4.0 / 3.0 * math.sqrt(RI * RJ / (RI + RJ)) * EEFF * delta**1.5


@pytest.mark.parametrize("form", sorted(FORMS) + ["suction-scalar"])
def test_force_separation_curve_equals_the_analytic_form(tmp_path, plugin, form, monkeypatch):
    # 'suction-scalar': the scalar loop that runs where the processor lacks AVX2 (the pairs apart
    # are otherwise attracted four at a time)
    scalar = form == "suction-scalar"
    if scalar:
        monkeypatch.setenv("GRANLAB_SCALAR", "1")
        form = "suction"
    args, analytic = FORMS[form]
    lmp = run_lammps(header(plugin) + pair_row(GAPS) + f"""
pair_style granlab/hill moisture {args}
pair_coeff 1 1 {EEFF} {GEFF} 0.07 0.4
run 0
""", tmp_path)
    f = forces_on_i(lmp, len(GAPS))
    lmp.close()
    # the force on i points towards j (+x) when attractive; Hertz pushes it away
    expected = np.array([analytic(0.5 * g) - hertz(g) for g in GAPS])
    assert np.count_nonzero(expected) >= 6  # the curve is sampled inside and beyond its reach
    np.testing.assert_allclose(f[:, 0], expected, rtol=1e-9, atol=1e-12)
    assert np.all(f[:, 1:] == 0.0)
    log = (tmp_path / "log.lammps").read_text()
    assert f"granlab/hill: moisture {form}" in log
    if scalar:
        assert "suction of pairs apart scalar" in log


LEPTON = {
    # potential energies whose -dE/dr is the attraction (0 beyond the reach)
    "exponential": f"-2*{RM}*{FMAX}*(exp(-(r-radi-radj)/(2*{RM}))-exp(-{SCR}/{RM}))*step({2 * SCR}-(r-radi-radj))",
    "suction": (f"-{TAU}*pi*((radi+radj)/2)^2*(radi+radj)*(exp(-(r-radi-radj)/(radi+radj))-exp(-0.5))"
                "*step((radi+radj)/2-(r-radi-radj))"),
}


@pytest.mark.parametrize("form", sorted(LEPTON))
def test_pair_lepton_sphere_gives_the_same_curve(tmp_path, plugin, form):
    gaps = GAPS[GAPS > 0.0]
    lmp = run_lammps(header(plugin) + pair_row(gaps) + f"""
pair_style lepton/sphere 0.02
pair_coeff 1 1 "{LEPTON[form].replace('pi', str(math.pi))}"
run 0
""", tmp_path)
    lepton = forces_on_i(lmp, len(gaps))[:, 0]
    lmp.close()
    expected = np.array([FORMS[form][1](0.5 * g) for g in gaps])
    np.testing.assert_allclose(lepton, expected, rtol=1e-9, atol=1e-12)


def sheared_pair(tmp_path, plugin, fm: float, steps: int = 3000, options: str = "") -> tuple[np.ndarray, float]:
    """Two spheres held at a fixed overlap, i sliding tangentially at 5 cm/s (no integrator):
    the tangential overlap builds up until the pair slides."""
    delta = 2e-5
    lmp = run_lammps(header(plugin) + pair_row(np.array([-delta])) + f"""
set atom 1 vy 0.05
pair_style granlab/hill moisture exponential {fm} {RM} {SCR} {options}
pair_coeff 1 1 {EEFF} {GEFF} 0.07 0.4
run {steps}
""", tmp_path)
    f = forces_on_i(lmp, 1)[0]
    lmp.close()
    return f, hertz(-delta)


def test_coulomb_limit_is_mu_times_the_net_normal_force(tmp_path, plugin):
    f, elastic = sheared_pair(tmp_path, plugin, fm=0.3 * hertz(-2e-5))
    net = elastic - 0.3 * elastic
    assert f[0] == pytest.approx(-net, rel=1e-12)          # normal: Hertz minus moisture
    assert -f[1] == pytest.approx(0.4 * net, rel=1e-9)     # sliding at mu (Fe - Fm), not mu Fe


def test_with_friction_on_the_elastic_force_the_pair_slides_at_mu_times_the_contact_force(tmp_path, plugin):
    # moisture.friction_force = "elastic": the bridge's pull is carried by the solid contact
    f, elastic = sheared_pair(tmp_path, plugin, fm=0.3 * hertz(-2e-5), options="coulomb elastic")
    assert f[0] == pytest.approx(-0.7 * elastic, rel=1e-12)   # the normal force is still net
    assert -f[1] == pytest.approx(0.4 * elastic, rel=1e-9)


def test_no_friction_when_moisture_outweighs_the_elastic_force(tmp_path, plugin):
    f, elastic = sheared_pair(tmp_path, plugin, fm=2.0 * hertz(-2e-5))
    assert f[0] == pytest.approx(elastic, rel=1e-12)       # net tension: the pair is pulled together
    assert f[1] == 0.0


def test_deleting_particles_between_runs_keeps_the_others_contact_history(tmp_path, plugin):
    # two pairs sheared at different rates; the first is deleted between runs (the lid's riders;
    # delete_atoms moves the last atoms into the freed places): the second pair's tangential
    # force goes on as if nothing had happened (the history is per particle between runs)
    deck = header(plugin) + pair_row(np.array([-2e-5, -2e-5])) + f"""
set atom 1 vy 0.02
set atom 3 vy 0.05
pair_style granlab/hill moisture exponential 0.1 {RM} {SCR}
pair_coeff 1 1 {EEFF} {GEFF} 0.07 0.4
run 20
"""
    forces = []
    for sub, between in (("kept", ""), ("deleted", "group first id 1 2\ndelete_atoms group first compress no\n")):
        (tmp_path / sub).mkdir()
        lmp = run_lammps(deck + between + "run 1\n", tmp_path / sub)
        f = np.array(lmp.numpy.extract_atom("f")[: lmp.get_natoms()], dtype=float)
        ids = np.array(lmp.numpy.extract_atom("id")[: lmp.get_natoms()])
        forces.append(f[list(ids).index(3)])
        lmp.close()
    kept, deleted = forces
    assert abs(kept[1]) > 1e-3      # a tangential force built up over the first run
    np.testing.assert_allclose(deleted, kept, rtol=1e-12)


def released_pair(tmp_path, plugin, gap: float, steps: int) -> np.ndarray:
    lmp = run_lammps(header(plugin) + pair_row(np.array([gap])) + f"""
pair_style granlab/hill moisture exponential {FMAX} {RM} {SCR}
pair_coeff 1 1 {EEFF} {GEFF} 0.07 0.4
fix integrate all nve/sphere
timestep 1e-6
run {steps}
""", tmp_path)
    x = np.array(lmp.numpy.extract_atom("x")[:2], dtype=float)
    lmp.close()
    return x


def test_moist_spheres_released_inside_rupture_come_together(tmp_path, plugin):
    gap = 1.5 * SCR
    x = released_pair(tmp_path, plugin, gap, steps=20000)
    assert np.linalg.norm(x[1] - x[0]) < RI + RJ + 0.05 * gap  # they met (and bounce on each other)


def test_moist_spheres_released_beyond_rupture_stay_put(tmp_path, plugin):
    gap = 2.05 * SCR
    x = released_pair(tmp_path, plugin, gap, steps=2000)
    assert x[1][0] - x[0][0] == RI + RJ + gap and x[0][0] == 0.0


def gap_and_force(lmp) -> tuple[float, float]:
    x = np.array(lmp.numpy.extract_atom("x")[:2], dtype=float)
    return x[1][0] - x[0][0] - RI - RJ, forces_on_i(lmp, 1)[0][0]


def every_100_steps(lmp, count: int) -> list[tuple[float, float]]:
    """(gap, force on i) after each of ``count`` runs of 100 steps."""
    samples = []
    for _ in range(count):
        lmp.command("run 100")
        samples.append(gap_and_force(lmp))
    return samples


def pulled_apart(tmp_path, plugin, start_gap: float, options: str = "", back_steps: int = 0, skin: float = 8e-3):
    """j moves away from i at 1 m/s for 3 mm; no integrator for i: its force is the attraction.
    Sampled every 0.1 mm: (gaps, forces); then, if asked, j comes back ``back_steps`` um and
    gives (gap, force) there."""
    lmp = run_lammps(header(plugin, skin) + pair_row(np.array([start_gap])) + f"""
pair_style granlab/hill moisture exponential {FMAX} {RM} {SCR} {options}
pair_coeff 1 1 {EEFF} {GEFF} 0.07 0.4
fix pull jside move linear 1.0 0 0
timestep 1e-6
run 0
""", tmp_path)
    samples = every_100_steps(lmp, 30)
    back = None
    if back_steps:
        lmp.command("unfix pull")
        lmp.command("fix back jside move linear -1.0 0 0")
        lmp.command(f"run {back_steps}")
        back = gap_and_force(lmp)
    lmp.close()
    gap, force = np.array(samples).T
    return gap, force, back


def exponential_form(gap: np.ndarray) -> list[float]:
    return [FMAX * math.exp(-0.5 * g / RM) for g in gap]


def test_a_pulled_apart_pair_loses_its_attraction_at_the_rupture_distance(tmp_path, plugin):
    gap, force, _ = pulled_apart(tmp_path, plugin, 0.0)
    assert np.all(force[gap < 2 * SCR - 1e-9] > 0.0) and np.all(force[gap >= 2 * SCR] == 0.0)
    np.testing.assert_allclose(force[gap < 2 * SCR], exponential_form(gap[gap < 2 * SCR]), rtol=1e-9)


def test_a_pair_coming_within_reach_is_attracted_with_per_type_cut_offs(tmp_path, plugin):
    # granlab's beds have one atom type per size class: the list's cut-off per pair of types
    # holds their largest radii (here a 10 mm particle far off), and each build drops the pairs
    # farther than their own reach plus the skin. j closes in on i at 1 m/s from 8 mm (reach
    # R0 = 4 mm), the skin 0.5 mm: a pair dropped too eagerly would miss its attraction.
    lmp = run_lammps(preamble(plugin) + f"""
region box block -0.05 0.05 -0.5 3.0 -0.05 0.05
create_box 2 box
neighbor 5e-4 bin
neigh_modify delay 0 every 1 check yes
""" + pair_row(np.array([8e-3])) + f"""
create_atoms 2 single 0 2.5 0
set atom 2 type 2
set atom 3 diameter 0.02
pair_style granlab/hill moisture suction {TAU}
pair_coeff * * {EEFF} {GEFF} 0.07 0.4
fix close jside move linear -1.0 0 0
timestep 1e-6
run 0
""", tmp_path)
    gap, force = np.array(every_100_steps(lmp, 70)).T
    lmp.close()
    expected = [moisture.suction_force(0.5 * g, RI, RJ, TAU) for g in gap]
    assert np.count_nonzero(expected) >= 30 and np.count_nonzero(force) == np.count_nonzero(expected)
    np.testing.assert_allclose(force, expected, rtol=1e-9, atol=1e-12)
    assert "per-type cut-off neighbour list" in (tmp_path / "log.lammps").read_text()


def test_with_bridges_on_contact_a_pair_apart_that_never_touched_is_not_attracted(tmp_path, plugin):
    # 'bridges contact' (PFC3D, report 9.5.1): moisture switched on over an open gap does nothing
    gap = 1.5 * SCR
    lmp = run_lammps(header(plugin) + pair_row(np.array([gap])) + f"""
pair_style granlab/hill moisture exponential {FMAX} {RM} {SCR} bridges contact
pair_coeff 1 1 {EEFF} {GEFF} 0.07 0.4
fix integrate all nve/sphere
timestep 1e-6
run 2000
""", tmp_path)
    x = np.array(lmp.numpy.extract_atom("x")[:2], dtype=float)
    lmp.close()
    assert x[1][0] - x[0][0] == RI + RJ + gap
    assert "bridges formed on contact" in (tmp_path / "log.lammps").read_text()


def test_bridges_on_contact_refuse_per_type_ghost_cut_offs(tmp_path, plugin):
    # held bridges find their partner among the ghosts out to the moisture reach; comm mode multi
    # sends each type's ghosts only to its own touching distance
    deck = header(plugin).replace("create_box 1 box", "create_box 2 box").replace(
        "neighbor 0.008 bin", "neighbor 0.008 multi\ncomm_modify mode multi") + pair_row(np.array([1e-4])) + f"""
set atom 2 type 2
pair_style granlab/hill moisture exponential {FMAX} {RM} {SCR} bridges contact
pair_coeff * * {EEFF} {GEFF} 0.07 0.4
run 0
"""
    with pytest.raises(Exception, match="bridges contact' needs 'comm_modify mode single'"):
        run_lammps(deck, tmp_path)


@pytest.mark.parametrize("skin", [8e-3, 2e-4], ids=["listed", "held beyond the list"])
def test_with_bridges_on_contact_a_touched_pair_pulled_apart_holds_its_bridge_to_rupture(tmp_path, plugin, skin):
    # touching for its first steps (the bridge forms), then pulled apart: the exponential form's
    # attraction until the gap passes 2 Scr, none beyond, none when j comes back to 1.5 mm. With
    # a 0.2 mm skin the pair leaves the (dry) list at 0.2 mm and its bridge is held from there.
    gap, force, back = pulled_apart(tmp_path, plugin, -5e-6, "bridges contact", back_steps=1500, skin=skin)
    inside = (gap > 0.0) & (gap < 2 * SCR - 1e-9)
    np.testing.assert_allclose(force[inside], exponential_form(gap[inside]), rtol=1e-9)
    assert np.all(force[gap >= 2 * SCR] == 0.0)
    assert 0.0 < back[0] < 2 * SCR and back[1] == 0.0


def impact(tmp_path, plugin, pair: str, vx: float, vy: float) -> tuple[np.ndarray, np.ndarray, float]:
    """Sphere i hits sphere j (both free) at (vx, vy); velocities and spin of i after, peak force."""
    lmp = run_lammps(header(plugin) + pair_row(np.array([1e-6])) + f"""
set atom 1 vx {vx} vy {vy}
{pair}
fix integrate all nve/sphere
timestep 2e-8
compute fpair all pair/local force
variable fx equal fx[1]
run 0
""", tmp_path)
    peak = 0.0
    for _ in range(150):
        lmp.command("run 20")
        peak = max(peak, abs(lmp.extract_variable("fx")))
    v = np.array(lmp.numpy.extract_atom("v")[0], dtype=float)
    w = np.array(lmp.numpy.extract_atom("omega")[0], dtype=float)
    lmp.close()
    return v, w, peak


def dry_pairs() -> tuple[str, str]:
    granular = f"pair_style granular\npair_coeff 1 1 {lammps_coeffs(GRANITE, GRANITE, 0.07, 0.4).pair_args()}"
    hill = f"pair_style granlab/hill\npair_coeff 1 1 {EEFF} {GEFF} 0.07 0.4"
    return granular, hill


def test_dry_head_on_impact_equals_pair_granular(tmp_path, plugin):
    granular, hill = dry_pairs()
    (vg, _, fg), (vh, _, fh) = (impact(tmp_path, plugin, p, 0.5, 0.0) for p in (granular, hill))
    assert vg[0] < 0.4  # the impact happened (i gave momentum to j)
    assert vh[0] == pytest.approx(vg[0], rel=1e-6) and fh == pytest.approx(fg, rel=1e-6)


def test_dry_oblique_impact_close_to_pair_granular(tmp_path, plugin):
    # same normal law; the tangential part differs on purpose (memo sliding rule, lever arms
    # R - delta/2): rebound and spin agree to a few per cent
    granular, hill = dry_pairs()
    (vg, wg, _), (vh, wh, _) = (impact(tmp_path, plugin, p, 0.5, 0.3) for p in (granular, hill))
    assert vh[0] == pytest.approx(vg[0], rel=1e-3)
    assert vh[1] == pytest.approx(vg[1], rel=0.03) and wh[2] == pytest.approx(wg[2], rel=0.03)


VIRIAL_SCENES = {  # moisture, x-speed of sphere 2, skin, steps: the pair ends touching / apart / held
    "sliding contact": ("none", 0.0, 1e-3, 500),
    "suction apart": (f"suction {TAU}", 1e-1, 6e-3, 500),
    "bridge held beyond the list": (f"exponential {FMAX} {RM} {SCR} bridges contact", 1e-2, 2e-6, 3000),
}


@pytest.mark.parametrize("scene", sorted(VIRIAL_SCENES))
def test_the_pair_virial_is_r_times_f_in_pressure_and_stress_per_atom(tmp_path, plugin, scene):
    # compute pressure and stress/atom read the contacts' virial W_ab = sum r_ij,a F_ij,b (the
    # stress under the plate is what a user looks at); two spheres, the second dragged along y
    form, vx, skin, steps = VIRIAL_SCENES[scene]
    run_lmp(tmp_path, preamble(plugin) + f"""
region box block -0.05 0.05 -0.05 0.05 -0.05 0.05
create_box 1 box
create_atoms 1 single {-RI!r} 0 0
create_atoms 1 single {RJ - 1e-5!r} 0 0
set atom 1 diameter {2 * RI!r}
set atom 2 diameter {2 * RJ!r}
set group all density 2650
neighbor {skin!r} bin
pair_style granlab/hill moisture {form}
pair_coeff * * {EEFF} {GEFF} 0.07 0.4
group one id 1
group two id 2
fix still one move linear 0 0 0
fix drag two move linear {vx!r} 1e-3 0
timestep 1e-6
compute p all pressure NULL virial
compute s all stress/atom NULL virial
compute w all reduce sum c_s[1] c_s[4]
run {steps}
print "$(x[1]-x[2]:%.17g) $(fx[1]:%.17g) $(fy[1]:%.17g) $(c_p[1]*vol:%.17g) $(c_p[4]*vol:%.17g) $(c_w[1]:%.17g) $(c_w[2]:%.17g)" file virial.txt screen no
""")
    dx, fx, fy, wxx, wxy, sxx, sxy = np.loadtxt(tmp_path / "virial.txt")
    assert abs(fx) > 1e-3    # the pair still pulls or pushes
    assert wxx == pytest.approx(dx * fx, rel=1e-9) and wxy == pytest.approx(dx * fy, rel=1e-9, abs=1e-15)
    assert sxx == pytest.approx(-dx * fx, rel=1e-9) and sxy == pytest.approx(-dx * fy, rel=1e-9, abs=1e-15)
