"""The bed's monitors (report 4.2.1, DESIGN 3 and 5) as one pass of compute granlab/bed: the
same numbers, to the last bit, as the atom-style variables and compute reduce they replace."""

from __future__ import annotations

import pytest

from granlab.physics.contact import Material, effective_modulus, effective_shear_modulus
from conftest import moving_block, run_lmp

GRANITE = Material(29e9, 0.15, 2650.0)
EEFF, GEFF = effective_modulus(GRANITE, GRANITE), effective_shear_modulus(GRANITE, GRANITE)
# the moving block (z from -0.0232 to 0.0232 m) in a cylinder of 0.025 m, the disc's footprint
# 0.015 m, splashes above 0.014 m, and one small stone in flight above the bed's highest resting
# top (0.0116 m), within the band: every monitor has particles on both sides of its tests
ZCAP, WALL, DISC, BAND = 0.014, 0.025, 0.015, 0.004
FLYER = """
create_atoms 1 single 0.0 0.0 0.0133 units box
group flyer id 513
set group flyer diameter 0.0016
set group flyer density 2650
"""

# the monitors as atom-style variables (the deck's before compute granlab/bed)
VARIABLES = f"""
variable inbed atom "z < {ZCAP}"
variable zin atom "z*v_inbed"
variable vzin atom "vz*v_inbed"
variable vol atom "4.0/3.0*PI*radius^3"
compute nbed all reduce sum v_inbed
compute sumz all reduce sum v_zin
compute sumvz all reduce sum v_vzin
compute zmax all reduce max z
variable resting atom "(f_guard+(sqrt(x*x+y*y)+radius>={WALL})+(z<=radius))>0"
variable dzrest atom "(z-f_settle_prev[1])*v_inbed*v_resting"
variable dvzrest atom "(vz-f_settle_prev[2])*v_inbed*v_resting"
variable volflying atom "v_vol*(1-v_resting)"
compute nrest all reduce sum v_resting
compute volflying all reduce sum v_volflying
compute volall all reduce sum v_vol
compute sumdzrest all reduce sum v_dzrest
compute sumdvzrest all reduce sum v_dvzrest
variable mz atom "mass*z"
compute summz all reduce sum v_mz
variable rim atom "(sqrt(x*x+y*y)>{DISC})*(sqrt(x*x+y*y)-{DISC})"
variable toprest atom "(z+sqrt(radius^2-v_rim^2*(v_rim<radius)))*v_inbed*(v_rim<radius)*v_resting"
compute surface_rest all reduce max v_toprest
variable surface_rest equal c_surface_rest
""" + "".join(f"""variable near{k} atom "(z-radius)<({below}+{BAND})"
variable top{k} atom "(z+sqrt(radius^2-v_rim^2*(v_rim<radius)))*v_inbed*(v_rim<radius)*((v_resting+v_near{k})>0)"
compute pass{k} all reduce max v_top{k}
variable pass{k} equal c_pass{k}
""" for k, below in ((1, "v_surface_rest"), (2, "v_pass1"), (3, "v_pass2"))) + """
variable zref equal v_surface_rest
variable below atom "v_vol*(z<v_zref)"
compute volbelow all reduce sum v_below
"""
REDUCED = ["c_nbed", "c_sumz", "c_sumvz", "c_zmax", "c_nrest", "c_volflying", "c_volall", "c_sumdzrest",
           "c_sumdvzrest", "c_summz", "c_surface_rest", "c_pass1", "c_pass2", "c_pass3"]


def deck(plugin: str) -> str:
    both = " ".join(f"$({a}:%.17g) $(c_bed[{k}]:%.17g)" for k, a in enumerate(REDUCED, start=1))
    return f"""
units si
atom_style sphere
boundary f f f
newton off
comm_modify vel yes
{moving_block()}
{FLYER}
plugin load {plugin}
pair_style granlab/hill
pair_coeff 1 1 {EEFF} {GEFF} 0.07 0.4
fix integrate all nve/sphere
fix gravity all gravity 9.81 vector 0 0 -1
fix guard all granlab/guard 10 0.5 airborne 50
fix settle_prev all store/state 0 z vz
{VARIABLES}
compute bed all granlab/bed monitors zcap {ZCAP} wall {WALL} surface {DISC} band {BAND} passes 3 contacts guard prev settle_prev
compute bedbelow all granlab/bed below zref
timestep 2e-6
run 150
fix settle_prev all store/state 0 z vz
run 150
fix monitors all print 50 "{both} $(c_volbelow:%.17g) $(c_bedbelow:%.17g) $(c_pass3:%.17g) $(c_bed:%.17g)" file monitors.txt screen no
run 300
"""


@pytest.mark.parametrize("ranks", [1, 2])
def test_the_monitors_in_one_pass_are_the_atom_style_variables_to_the_last_bit(tmp_path, plugin, ranks):
    run_lmp(tmp_path, deck(plugin), ranks=ranks)
    rows = [line.split() for line in (tmp_path / "monitors.txt").read_text().splitlines() if not line.startswith("#")]
    assert len(rows) == 7
    for row in rows:
        pairs = list(zip(row[0::2], row[1::2]))
        assert all(a == b for a, b in pairs), [(n, a, b) for n, (a, b) in zip(REDUCED + ["volbelow", "surface"], pairs)
                                               if a != b]
    # the tests cut the block: particles on both sides of each
    first = [float(v) for v in rows[0][0::2]]
    nbed, nrest = first[0], first[4]
    assert 0 < nbed < 513 and 0 < nrest < 513
    # the stone in flight within the band: the passes put the surface on its top
    assert first[10] < 0.0117
    assert 0.0140 < first[13] < 0.0142


def test_a_monitor_given_a_missing_fix_says_which(tmp_path, plugin):
    bad = deck(plugin).replace("contacts guard", "contacts nosuchfix")
    with pytest.raises(AssertionError, match="fix 'nosuchfix' must exist"):
        run_lmp(tmp_path, bad)
