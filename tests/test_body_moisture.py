"""Moisture on the bodies' contacts (fix granlab/body 'moisture pair'): the report's PFC3D macros
give the moisture parameters to every contact, ball-wall included (report Appendix C, memo
Table 1), so the plate, lid, surcharge and cone take the particles' moisture term by default."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granlab.physics import moisture
from granlab.physics.contact import Material, effective_modulus, effective_shear_modulus
from granlab.kernel.dem import Bed, Disc, Kernel, Law, Moisture
from conftest import run_lammps

GRANITE = Material(29e9, 0.15, 2650.0)
STEEL = Material(210e9, 0.3, 7850.0)
EEFF, GEFF = effective_modulus(GRANITE, STEEL), effective_shear_modulus(GRANITE, STEEL)
R = 0.005                      # particle radius (m)
PLATE_Z = 0.02                 # the plate's underside (m)
FMAX, RM, SCR = 0.225, R, 1.06e-3     # report Appendix C's 8 % example (Scr, Fmax); Rm the radius
TAU = 250e3                           # Model III's high suction (Pa)
VOLUME, THETA, GAMMA = 2.0e-9, 0.0, 7.56
FORMS = {
    "exponential": (f"exponential {FMAX} {RM} {SCR}", Moisture("exponential", fmax=FMAX, rm=RM, scr=SCR),
                    lambda s: moisture.exponential_force(s, FMAX, RM, SCR)),
    # a face has no radius of its own: R0 is the particle's (report 7.2, R0 the mean of the radii)
    "suction": (f"suction {TAU}", Moisture("suction", tau=TAU), lambda s: moisture.suction_force(s, R, R, TAU)),
    # a sphere against a plane: the Derjaguin radius 2 r
    "bridge": (f"bridge {VOLUME} {THETA} {GAMMA}", Moisture("bridge", volume=VOLUME, theta=THETA, gamma=GAMMA),
               lambda s: moisture.bridge_force(s, R, math.inf, VOLUME, THETA, GAMMA)),
}


def deck(plugin: str, form: str, gap: float, body_moisture: str = "pair", bridges: str = "reach",
         pair: str = "") -> str:
    """One particle under a fixed steel plate, the surface gap ``gap`` (< 0: overlapping)."""
    pair = pair or f"granlab/hill moisture {FORMS[form][0]} bridges {bridges}"
    return f"""
units si
atom_style sphere
atom_modify map array
comm_modify mode single vel yes cutoff 0.03
boundary f f f
newton off
region box block -0.05 0.05 -0.05 0.05 -0.05 0.05
create_box 1 box
create_atoms 1 single 0 0 {PLATE_Z - R - gap!r}
set type 1 diameter {2 * R}
set type 1 density 2650
plugin load {plugin}
pair_style {pair}
pair_coeff * * 1.0e10 4.0e9 0.07 0.4
neighbor 0.006 bin
fix integrate all nve/sphere
fix plate all granlab/body disc 0.04 0.01 mass 1.0 z {PLATE_Z} fixed yes hertz {EEFF!r} {GEFF!r} 0.07 0.3 gravity 0.0 moisture {body_moisture}
compute fz all reduce sum fz
timestep 1e-7
thermo_style custom step c_fz f_plate[3]
"""


def forces(lmp) -> tuple[float, float]:
    """(the particle's vertical force, the plate's contact force)."""
    return lmp.extract_compute("fz", 0, 0), lmp.extract_fix("plate", 0, 1, 2)


@pytest.mark.parametrize("form", sorted(FORMS))
def test_a_moist_plate_pulls_a_particle_within_reach_with_the_pairs_force(tmp_path, plugin, form):
    gap = 2e-4
    lmp = run_lammps(deck(plugin, form, gap) + "run 0\n", tmp_path)
    fz, fplate = forces(lmp)
    lmp.close()
    expected = float(FORMS[form][2](0.5 * gap))
    assert expected > 0.0
    assert fz == pytest.approx(expected, rel=1e-10)      # upwards, towards the plate
    assert fplate == pytest.approx(-expected, rel=1e-10)  # the plate pulled down


def test_a_touching_plate_contact_carries_hertz_minus_the_moisture(tmp_path, plugin):
    delta = 1e-6
    lmp = run_lammps(deck(plugin, "exponential", -delta) + "run 0\n", tmp_path)
    fz, _ = forces(lmp)
    lmp.close()
    hertz = 4.0 / 3.0 * math.sqrt(R) * EEFF * delta ** 1.5    # memo eqs. 9, 14 with R_eff = r
    assert fz == pytest.approx(-(hertz - FMAX), rel=1e-10)


def test_body_moisture_none_keeps_the_plate_dry(tmp_path, plugin):
    lmp = run_lammps(deck(plugin, "exponential", 2e-4, body_moisture="none") + "run 0\n", tmp_path)
    fz, fplate = forces(lmp)
    lmp.close()
    assert fz == 0.0 and fplate == 0.0


def test_beyond_the_reach_the_plate_does_not_attract(tmp_path, plugin):
    lmp = run_lammps(deck(plugin, "exponential", 2.2 * SCR) + "run 0\n", tmp_path)
    fz, _ = forces(lmp)
    lmp.close()
    assert fz == 0.0


def test_with_bridges_on_contact_the_plate_attracts_only_once_touched(tmp_path, plugin):
    gap = 2e-4
    lmp = run_lammps(deck(plugin, "exponential", gap, bridges="contact") + "run 0\n", tmp_path)
    before = forces(lmp)[0]
    lmp.command(f"set atom 1 z {PLATE_Z - R + 1e-7!r}")     # touch the plate for a step
    lmp.command("run 1")
    lmp.command(f"set atom 1 z {PLATE_Z - R - gap!r} vx 0 vy 0 vz 0")    # back, within reach
    lmp.command("run 1")
    after = forces(lmp)[0]
    lmp.close()
    assert before == 0.0
    assert after == pytest.approx(float(FORMS["exponential"][2](0.5 * gap)), rel=1e-6)


def test_moisture_pair_needs_the_pair_style_with_the_moisture_term(tmp_path, plugin):
    with pytest.raises(Exception):
        run_lammps(deck(plugin, "exponential", 2e-4, pair="granular") .replace(
            "pair_coeff * * 1.0e10 4.0e9 0.07 0.4",
            "pair_coeff * * hertz/material 29e9 0.07 0.15 tangential mindlin NULL 1.0 0.4 damping tsuji")
            + "run 0\n", tmp_path)
    assert "'moisture pair' needs pair_style granlab/hill" in (tmp_path / "log.lammps").read_text()


@pytest.mark.parametrize("form", sorted(FORMS))
def test_the_kernels_moist_plate_gives_the_plugins_force(form):
    gap = 2e-4
    bed = Bed(x=np.array([[0.0, 0.0, PLATE_Z - R - gap]]), v=np.zeros((1, 3)), w=np.zeros((1, 3)),
              r=np.array([R]), m=np.array([2650.0 * 4.0 / 3.0 * math.pi * R**3]))
    law = Law(EEFF, GEFF, 0.07, 0.3)
    k = Kernel(bed, law, law, dt=1e-7, base=False, gravity=0.0, discs=[Disc(0.04, 1.0, PLATE_Z)],
               moisture=FORMS[form][1], body_moisture=True)
    assert k.f[0, 2] == pytest.approx(float(FORMS[form][2](0.5 * gap)), rel=1e-10)
    assert k.disc_f[0] == pytest.approx(-k.f[0, 2], rel=1e-12)


@pytest.mark.parametrize("body_contacts, keyword", [("moist", True), ("dry", False)])
def test_a_moist_chains_bodies_take_the_moisture_unless_asked_dry(body_contacts, keyword):
    from granlab.chain.registry import STAGES
    from granlab.config.chain import load_config
    from granlab.chain.model import Scene
    from granlab.chain.deck import prepare
    from conftest import TINY
    sets = ("moisture.model=exponential", "moisture.fmax_n=0.225", "moisture.scr_m=1.06e-3",
            f"moisture.body_contacts={body_contacts}")
    cfg, _ = load_config("lwd", "demo", files=(TINY,), sets=sets)
    deck = prepare(STAGES["lwd-plate"], Scene(cfg, moist=True), {"results": {"surface_m": 0.05}})["deck.lmp"]
    body = [line for line in deck.splitlines() if "granlab/body" in line and line.startswith("fix")]
    assert body and all(("moisture pair" in line) == keyword for line in body)
