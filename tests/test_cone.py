"""The DCP cone-rod, blow load and hammer as bodies (fix granlab/body, report 4.3.3-4.3.4, App. B)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granlab.physics.contact import Material, effective_modulus, effective_shear_modulus
from granlab.physics.numerics import hertz_contact_time, hertz_max_overlap
from conftest import run_lammps

GRANITE = Material(29e9, 0.15, 2650.0)
STEEL = Material(210e9, 0.3, 7850.0)
EEFF, GEFF = effective_modulus(GRANITE, STEEL), effective_shear_modulus(GRANITE, STEEL)
ROD, APEX, TIP = 0.01, 60.0, 0.001
THETA = math.radians(APEX / 2)
R = 0.004  # particle radius


def one_particle(plugin: str, pos, cone_z: float, extra_fix: str = "", body: str | None = None,
                 alpha: float = 0.07) -> str:
    cone = body or (f"fix cone all granlab/body cone {ROD} {APEX} {TIP} mass 13 z {cone_z} "
                    f"hertz {EEFF} {GEFF} {alpha} 0.3 gravity 0 fixed yes")
    return f"""
units si
atom_style sphere
atom_modify map array
boundary f f f
comm_modify vel yes
region box block -0.05 0.05 -0.05 0.05 -0.05 0.1
create_box 1 box
create_atoms 1 single {pos[0]} {pos[1]} {pos[2]} units box
set type 1 diameter {2 * R}
set type 1 density 2650
pair_style zero 0.01
pair_coeff * *
fix integrate all nve/sphere
plugin load {plugin}
{cone}
{extra_fix}
timestep 1e-7
run 0
"""


def force_on_particle(tmp_path, plugin, pos, cone_z=0.0):
    lmp = run_lammps(one_particle(plugin, pos, cone_z), tmp_path)
    f = np.array(lmp.numpy.extract_atom("f")[0], dtype=float)
    lmp.close()
    return f


def test_sphere_on_the_cone_face_is_pushed_along_the_face_normal(tmp_path, plugin):
    # cone apex at z = zt - rtip (tip sphere tangent, half-angle 30 deg); a point on the face at
    # distance t along the generatrix, the particle centre R - delta out along the normal
    za = -TIP / math.sin(THETA) + TIP
    t, delta = 0.012, 2e-5
    face = np.array([t * math.sin(THETA), 0.0, za + t * math.cos(THETA)])
    nout = np.array([math.cos(THETA), 0.0, -math.sin(THETA)])
    f = force_on_particle(tmp_path, plugin, face + (R - delta) * nout)
    np.testing.assert_allclose(f / np.linalg.norm(f), nout, atol=1e-9)
    kn = 4.0 / 3.0 * math.sqrt(R) * EEFF  # a face: R_eff = particle radius (DESIGN 2)
    assert np.linalg.norm(f) == pytest.approx(kn * delta**1.5, rel=1e-9)


def test_sphere_on_the_tip_is_pushed_along_the_line_of_centres(tmp_path, plugin):
    centre = np.array([0.0, 0.0, TIP])
    direction = np.array([0.3, 0.2, -1.0])
    direction /= np.linalg.norm(direction)
    delta = 1e-5
    f = force_on_particle(tmp_path, plugin, centre + (TIP + R - delta) * direction)
    np.testing.assert_allclose(f / np.linalg.norm(f), direction, atol=1e-9)
    kn = 4.0 / 3.0 * math.sqrt(R * TIP / (R + TIP)) * EEFF  # tip sphere: R_eff = r rt / (r + rt)
    assert np.linalg.norm(f) == pytest.approx(kn * delta**1.5, rel=1e-9)


def test_sphere_beside_the_rod_is_pushed_horizontally(tmp_path, plugin):
    delta = 3e-5
    f = force_on_particle(tmp_path, plugin, (0.0, -(ROD + R - delta), 0.05))
    np.testing.assert_allclose(f / np.linalg.norm(f), [0.0, -1.0, 0.0], atol=1e-9)
    assert np.linalg.norm(f) == pytest.approx(4.0 / 3.0 * math.sqrt(R) * EEFF * delta**1.5, rel=1e-9)


def test_sphere_clear_of_the_cone_feels_nothing(tmp_path, plugin):
    f = force_on_particle(tmp_path, plugin, (0.0, ROD + R + 1e-4, 0.05))
    assert np.all(f == 0.0)


def free_body(plugin: str, body: str, steps: int, dt: float, extra: str = "") -> str:
    """A body in an empty box: one far-away particle so LAMMPS has atoms."""
    return f"""
units si
atom_style sphere
boundary f f f
region box block -0.5 0.5 -0.5 0.5 -2 2
create_box 1 box
create_atoms 1 single 0.4 0.4 1.9 units box
set type 1 diameter 0.01
set type 1 density 2650
pair_style zero 0.02
pair_coeff * *
plugin load {plugin}
{extra}
fix cone all granlab/body {body}
timestep {dt}
thermo_style custom step time f_cone[1] f_cone[2] f_cone[6]
run {steps}
"""


def test_blow_impulse_equals_the_integral_of_the_applied_force(tmp_path, plugin):
    # report 4.3.4: 0 -> 105 kN in 0.05 ms -> 0 in 0.05 ms; a free 13 kg cone-rod (no gravity)
    # gains momentum equal to the pulse's integral, 0.5 * 105e3 * 1e-4 = 5.25 N s
    mass, dt = 13.0, 5e-7
    load = ("variable load equal \"105000*((time<5e-5)*time/5e-5+(time>=5e-5)*(time<1e-4)*(1e-4-time)/5e-5)\"")
    body = f"cone {ROD} {APEX} {TIP} mass {mass} z 0 hertz {EEFF} {GEFF} 0.07 0.3 gravity 0 load v_load"
    lmp = run_lammps(free_body(plugin, body, 400, dt, load), tmp_path)
    vz = lmp.extract_fix("cone", 0, 1, 1)
    work = lmp.extract_fix("cone", 0, 1, 9)
    lmp.close()
    assert -mass * vz == pytest.approx(5.25, rel=1e-3)
    # the load's work (its mean over each step times the step's displacement) is the body's energy
    assert work == pytest.approx(0.5 * mass * vz**2, rel=1e-6)


def test_hammer_blow_matches_the_hertz_impact_of_two_masses(tmp_path, plugin):
    # report Appendix B: 8 kg dropped 575 mm on the anvil of a free 13 kg cone-rod. Without
    # damping and gravity the hit is a Hertz impact of two masses: contact time and peak force
    # from the Hertz solution with the reduced mass, and elastic momentum exchange.
    m_h, m_c, rface, dt = 8.0, 13.0, 0.01, 2e-8
    v0 = math.sqrt(2 * 9.81 * 0.575)
    e_ss = effective_modulus(STEEL, STEEL)
    meff = m_h * m_c / (m_h + m_c)
    tc = hertz_contact_time(meff, rface, e_ss, v0)
    body = f"cone {ROD} {APEX} {TIP} mass {m_c} z 0 hertz {EEFF} {GEFF} 0.07 0.3 gravity 0"
    arm = f"fix_modify cone hammer {m_h} {rface} {e_ss} 0.0 {v0}\n"
    lmp = run_lammps(free_body(plugin, body, 0, dt).replace("run 0\n", arm), tmp_path)
    forces, times = [], []
    for i in range(int(2.0 * tc / dt / 200)):
        lmp.command("run 200 pre no post no")
        forces.append(lmp.extract_fix("cone", 0, 1, 5))
        times.append((i + 1) * 200 * dt)
    v_cone = lmp.extract_fix("cone", 0, 1, 1)
    v_hammer = lmp.extract_fix("cone", 0, 1, 11)
    lmp.close()
    forces = np.array(forces)
    on = np.array(times)[forces > 0]
    assert on[-1] - on[0] == pytest.approx(tc, rel=0.02)
    kn = 4.0 / 3.0 * math.sqrt(rface) * e_ss
    assert forces.max() == pytest.approx(kn * hertz_max_overlap(meff, rface, e_ss, v0) ** 1.5, rel=0.01)
    assert v_cone == pytest.approx(-2 * m_h / (m_h + m_c) * v0, rel=1e-4)
    assert v_hammer == pytest.approx(-(m_h - m_c) / (m_h + m_c) * v0, rel=1e-4)


def test_cone_passes_through_the_surcharge_without_contact(tmp_path, plugin):
    # report 4.3.3: no cone-surcharge interaction; bodies only meet particles, so a cone-rod
    # whose rod runs through a fixed surcharge disc falls freely: z = z0 - g t^2 / 2
    disc = f"fix surcharge all granlab/body disc 0.075 0.02 mass 16.86 z 0.0 hertz {EEFF} {GEFF} 0.07 0.3 gravity 9.81 fixed yes"
    body = f"cone {ROD} {APEX} {TIP} mass 13 z -0.01 hertz {EEFF} {GEFF} 0.07 0.3 gravity 9.81"
    lmp = run_lammps(free_body(plugin, body, 10000, 1e-6, disc), tmp_path)
    z = lmp.extract_fix("cone", 0, 1, 0)
    lmp.close()
    assert z == pytest.approx(-0.01 - 0.5 * 9.81 * 0.01**2, abs=1e-9)


def test_cone_reaching_the_container_base_stops_the_run(tmp_path, plugin):
    body = f"cone {ROD} {APEX} {TIP} mass 13 z 0.001 hertz {EEFF} {GEFF} 0.07 0.3 gravity 9.81 floor 0.0"
    with pytest.raises(Exception, match="reached the container base"):
        run_lammps(free_body(plugin, body, 100000, 1e-6), tmp_path)


def test_a_particle_touching_cone_and_surcharge_feels_each_without_coupling_them(tmp_path, plugin):
    # report 4.3.3: the cone-rod meets only particles. A particle pressed against both the cone
    # face and the surcharge's base gets the sum of the two contact forces, and the cone's
    # reaction is the same with or without the surcharge there.
    za = -TIP / math.sin(THETA) + TIP
    t, delta = 0.012, 2e-5
    face = np.array([t * math.sin(THETA), 0.0, za + t * math.cos(THETA)])
    nout = np.array([math.cos(THETA), 0.0, -math.sin(THETA)])
    pos = face + (R - delta) * nout
    disc = (f"fix surcharge all granlab/body disc 0.075 0.02 mass 16.86 z {pos[2] + R - 1e-5} "
            f"hertz {EEFF} {GEFF} 0.07 0.3 gravity 0 fixed yes")
    forces = {}
    for label, extra in (("cone", ""), ("both", disc)):
        lmp = run_lammps(one_particle(plugin, pos, 0.0, extra_fix=extra), tmp_path)
        forces[label] = (np.array(lmp.numpy.extract_atom("f")[0], dtype=float),
                         np.array([lmp.extract_fix("cone", 0, 1, k) for k in (3, 4, 2)]))
        if label == "both":
            disc_reaction = np.array([lmp.extract_fix("surcharge", 0, 1, k) for k in (3, 4, 2)])
        lmp.close()
    np.testing.assert_allclose(forces["both"][1], forces["cone"][1], rtol=1e-12)   # cone unchanged
    assert disc_reaction[2] > 0  # the particle does press on the surcharge
    np.testing.assert_allclose(forces["both"][0], -(forces["both"][1] + disc_reaction), rtol=1e-9)
