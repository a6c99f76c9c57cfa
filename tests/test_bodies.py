"""The lid and plate as rigid bodies with mass (fix granlab/body, DESIGN 3)."""

from __future__ import annotations

import numpy as np
import pytest

from granlab.physics.contact import Material, effective_modulus, effective_shear_modulus, lammps_coeffs
from conftest import run_lammps, run_lmp

GRANITE = Material(29e9, 0.15, 2650.0)
STEEL = Material(210e9, 0.3, 7850.0)
EEFF, GEFF = effective_modulus(GRANITE, STEEL), effective_shear_modulus(GRANITE, STEEL)
# a box of 0.12 x 0.12 x 0.11 m for a few spheres and one body
BOX = """
units si
atom_style sphere
boundary f f f
newton off
comm_modify vel yes
region box block -0.06 0.06 -0.06 0.06 -0.01 0.1
create_box 1 box
"""


def scene(plugin: str, particle_gravity: bool, floor: bool, plate_mass: float, plate_z: float,
          extra: str = "") -> str:
    pp = lammps_coeffs(GRANITE, GRANITE, 0.07, 0.4).pair_args()
    pw = lammps_coeffs(GRANITE, STEEL, 0.07, 0.3).pair_args()
    return BOX + f"""lattice sc 0.0101 origin 0.5 0.5 0.5
region layer block -0.03 0.03 -0.03 0.03 0.0 0.0101 units box
create_atoms 1 region layer
set type 1 diameter 0.01
set type 1 density 2650
pair_style granular
pair_coeff 1 1 {pp}
fix integrate all nve/sphere
{"fix gravity all gravity 9.81 vector 0 0 -1" if particle_gravity else ""}
{f"fix floor all wall/gran granular {pw} zplane 0.0 NULL" if floor else ""}
plugin load {plugin}
fix plate all granlab/body disc 0.04 0.01 mass {plate_mass} z {plate_z} hertz {EEFF} {GEFF} 0.07 0.3 gravity 9.81 {extra}
compute fz all reduce sum fz
timestep 1e-6
thermo_style custom step f_plate[1] f_plate[3] c_fz
"""


def test_body_reaction_equals_summed_contact_force(tmp_path, plugin):
    # particles feel only the plate: the sum of their forces is minus the plate's reaction
    deck = scene(plugin, particle_gravity=False, floor=False, plate_mass=2.0, plate_z=0.0100)
    lmp = run_lammps(deck + "run 0\n", tmp_path)
    ok = []
    for _ in range(40):
        lmp.command("run 1")
        fz, reaction = lmp.extract_compute("fz", 0, 0), lmp.extract_fix("plate", 0, 1, 2)
        ok.append((fz, reaction))
    lmp.close()
    pairs = np.array(ok)
    assert np.abs(pairs[:, 1]).max() > 1.0  # the plate did press on the particles
    np.testing.assert_allclose(pairs[:, 0], -pairs[:, 1], rtol=1e-10, atol=1e-9)


def test_plate_resting_on_bed_is_in_static_balance(tmp_path, plugin):
    mass = 1.5
    deck = scene(plugin, particle_gravity=True, floor=True, plate_mass=mass, plate_z=0.0102,
                 extra="")
    deck += "fix avg all ave/time 1 50000 50000 f_plate[3] f_plate[2]\n"
    lmp = run_lammps(deck + "run 250000\nrun 50000\n", tmp_path)
    force = lmp.extract_fix("avg", 0, 1, 0)
    speed = abs(lmp.extract_fix("plate", 0, 1, 1))
    lmp.close()
    assert force == pytest.approx(mass * 9.81, rel=0.01)
    assert speed < 1e-3


def test_applied_load_moves_the_plate_down(tmp_path, plugin):
    # a constant load on a plate resting on a bed: the contact force carries weight + load
    mass, load = 1.5, 200.0
    deck = scene(plugin, particle_gravity=True, floor=True, plate_mass=mass, plate_z=0.0102,
                 extra="load v_push")
    deck = deck.replace("plugin load", f"variable push equal {load}\nplugin load")
    deck += "fix avg all ave/time 1 50000 50000 f_plate[3] f_plate[6]\n"
    lmp = run_lammps(deck + "run 250000\nrun 50000\n", tmp_path)
    force, applied = lmp.extract_fix("avg", 0, 1, 0), lmp.extract_fix("avg", 0, 1, 1)
    lmp.close()
    assert applied == pytest.approx(load)
    assert force == pytest.approx(mass * 9.81 + load, rel=0.01)


def test_a_particle_resting_on_a_lifted_compaction_disc_rises_with_it(tmp_path, plugin):
    """Report 4.3.2: the surcharge is lifted before each drop. A splash that came to rest on its
    top face rides up with it and is let go at the disc's speed (the riders macro of the chained
    decks: the disc is let go falling); lifted through it, the disc would enclose it and the
    overlap guard stops the run (the paper DCP bed, impact 5)."""
    from granlab.engines.decks import environment
    riders = environment().get_template("macros.lmp.j2").module.riders
    lift = 0.015    # less than the disc's thickness: lifted through it, the disc encloses the rider
    # the layer under a 0.04 m disc at rest on it (top face at 0.0201), one more particle on top
    deck = scene(plugin, particle_gravity=True, floor=True, plate_mass=2.0, plate_z=0.0101,
                 extra="guard 0.1").replace("create_atoms 1 region layer",
                                            "create_atoms 1 region layer\ncreate_atoms 1 single 0.0 0.0 0.0251 units box")
    vz = -0.3      # m/s: let go falling, as a compaction disc is near the bed
    respec = (f"fix plate all granlab/body disc 0.04 0.01 mass 2.0 z $(f_plate[1]+{lift}) vz {vz} hertz "
              f"{EEFF} {GEFF} 0.07 0.3 gravity 9.81 guard 0.1\n")
    for sub in ("through", "riding"):
        (tmp_path / sub).mkdir()
    with pytest.raises(Exception, match="unstable"):
        run_lammps(deck + "run 200\n" + respec + "run 10\n", tmp_path / "through")
    lmp = run_lammps(deck + "run 200\n" + riders({"top": "f_plate[1]+0.01", "lift": lift, "vz": vz}) + "\n" + respec
                     + "run 10\n", tmp_path / "riding")
    z = np.array(lmp.numpy.extract_atom("x"), dtype=float)[: lmp.get_natoms(), 2]
    rider_vz = np.array(lmp.numpy.extract_atom("v"), dtype=float)[int(z.argmax()), 2]
    plate_z, plate_vz = lmp.extract_fix("plate", 0, 1, 0), lmp.extract_fix("plate", 0, 1, 1)
    lmp.close()
    assert z.max() == pytest.approx(0.0251 + lift, abs=2e-4)    # the rider, still on the face
    assert z.max() - 0.005 >= plate_z + 0.01 - 1e-4
    assert rider_vz == pytest.approx(plate_vz, abs=1e-3) and plate_vz < vz    # falling together


def test_a_particle_resting_on_the_removed_lid_leaves_the_bed_with_it(tmp_path, plugin):
    """Report 4.2.3: the lid is removed before the plate is placed. What rests on its top face
    goes with it (the riders macro without a lift); left on the bed, a stone on the surface
    would seat the plate on itself (the 2-rank demo outlier). The others keep their IDs."""
    from granlab.engines.decks import environment
    riders = environment().get_template("macros.lmp.j2").module.riders
    deck = scene(plugin, particle_gravity=True, floor=True, plate_mass=2.0, plate_z=0.0101).replace(
        "create_atoms 1 region layer", "create_atoms 1 region layer\ncreate_atoms 1 single 0.0 0.0 0.0251 units box")
    removal = riders({"top": "f_plate[1]+0.01", "lift": None}) + "\nthermo_style custom step atoms\nunfix plate\n"
    lmp = run_lammps(deck + "run 200\n" + removal + "run 10\n", tmp_path)
    ids = np.array(lmp.numpy.extract_atom("id"), dtype=int)[: lmp.get_natoms()]
    z = np.array(lmp.numpy.extract_atom("x"), dtype=float)[: lmp.get_natoms(), 2]
    lmp.close()
    layer = 36    # the 6 x 6 layer under the disc (0.0101 m lattice over 0.06 m)
    assert len(ids) == layer and sorted(ids) == list(range(1, layer + 1))    # the rider (ID 37) is gone
    assert z.max() < 0.0101


def test_a_run_setup_does_not_advance_the_bodys_tangential_history(tmp_path, plugin):
    """Memo eq. 11 advances the tangential overlap once per step. A 'run' begins with a setup
    that computes the forces of the current state (the settling checks start one every few
    thousand steps): it must not add a step's slip, as pair granular and fix wall/gran do not.
    A layer sliding between the floor and a pressing plate, 100 steps in one run or in 50 runs
    of 2: the plate changes the result no more than a LAMMPS wall in its place does (its setups
    evaluate the dashpots at full-step velocities); with the slip added at each setup, 39 %."""
    deck = scene(plugin, particle_gravity=False, floor=True, plate_mass=2.0, plate_z=0.009998).replace(
        "create_atoms 1 region layer", "create_atoms 1 region layer\ndisplace_atoms all move 0 0 -0.000051 units box")
    wall = "\n".join(line for line in deck.splitlines() if not line.startswith(("plugin", "fix plate", "thermo_style")))
    wall += f"\nfix top all wall/gran granular {lammps_coeffs(GRANITE, STEEL, 0.07, 0.3).pair_args()} zplane NULL 0.009998\n"
    change = {}
    for label, start in (("plate", deck), ("wall", wall)):
        tangential = []
        for name, runs in (("one", "run 100\n"), ("many", "run 2\n" * 50)):
            (tmp_path / label / name).mkdir(parents=True)
            lmp = run_lammps(start + "velocity all set 0.01 0.0 0.0\n" + runs, tmp_path / label / name)
            tangential.append(float(np.sum(lmp.numpy.extract_atom("f")[: lmp.get_natoms(), 0])))
            lmp.close()
        assert abs(tangential[0]) > 1e-2    # friction acts on the sliding layer
        change[label] = abs(tangential[1] / tangential[0] - 1.0)
    assert change["plate"] < 1.5 * change["wall"] + 1e-9


def touching_after(tmp_path, plugin, guard_args: str, steps: int) -> list[float]:
    """f_guard of three stones after ``steps`` of 0.1 us: one on a disc's top face, one leaving it
    upwards at 0.5 m/s, one in the air."""
    pp = lammps_coeffs(GRANITE, GRANITE, 0.07, 0.4).pair_args()
    deck = BOX + f"""create_atoms 1 single 0.0 0.0 0.01499 units box
create_atoms 1 single 0.02 0.0 0.014999 units box
create_atoms 1 single 0.02 0.0 0.08 units box
set type 1 diameter 0.01
set type 1 density 2650
velocity all set 0 0 0
set atom 2 vz 0.5
pair_style granular
pair_coeff 1 1 {pp}
fix integrate all nve/sphere
plugin load {plugin}
fix plate all granlab/body disc 0.04 0.01 mass 1.0 z 0.0 hertz {EEFF} {GEFF} 0.07 0.3 gravity 9.81 fixed yes
fix guard all granlab/guard 1 0.5 {guard_args}
timestep 1e-7
run {steps}
write_dump all custom touching.dump id z f_guard modify sort id
"""
    run_lammps(deck, tmp_path).close()
    rows = np.loadtxt(tmp_path / "touching.dump", skiprows=9)
    assert rows[1, 1] - 0.005 > 0.01    # the second stone has left the disc
    return rows[:, 2].tolist()


def test_a_particle_resting_on_a_body_alone_is_not_in_flight(tmp_path, plugin):
    """The settling test leaves out particles in flight (DESIGN 5): f_guard marks the ones at rest
    on something, a body included. A stone on the plate's top face (the paper LWD bed heaves
    over the sinking plate) touches no other particle and rests all the same; one in the air
    does not; one that left the plate a moment ago is in flight without 'airborne'."""
    assert touching_after(tmp_path, plugin, "", 200) == [1.0, 0.0, 0.0]


def test_a_stone_skipping_on_the_plate_is_at_rest_within_the_airborne_steps(tmp_path, plugin):
    """'airborne M' (the decks: one settling check): a stone that touched a body or a particle
    within the last M steps is not in flight (stones skip on the sinking plate's steel top
    between its pulses and held the paper LWD pulses to their caps); one that never touched is."""
    assert touching_after(tmp_path, plugin, "airborne 1000", 200) == [1.0, 1.0, 0.0]
    assert touching_after(tmp_path, plugin, "airborne 50", 200) == [1.0, 0.0, 0.0]


def test_the_body_fix_vector_is_named_once_as_the_cpp_returns_it():
    """The decks read fix granlab/body's vector by name (granlab.bodies); the C++ names each
    case of compute_vector in a comment: the two lists are the same, in the same order."""
    import re
    from pathlib import Path
    from granlab.engines.bodies import BODY_VECTOR, index
    cpp = (Path(__file__).parents[1] / "src/granlab/engines/cpp/fix_granlab_body.cpp").read_text()
    body = cpp[cpp.index("double FixGranlabBody::compute_vector(int n)"):]
    cases = re.findall(r"case (\d+): return [^;]*;\s*// (\w+)", body[:body.index("\n}\n")])
    assert [int(n) for n, _ in cases] == list(range(len(BODY_VECTOR)))
    assert tuple(name for _, name in cases) == BODY_VECTOR
    assert index("z") == 1 and index("potential_energy") == 14


def test_a_body_looking_at_the_particles_near_it_moves_them_as_one_looking_at_every_particle(tmp_path, plugin):
    """fix granlab/body looks each step at the particles found within its reach plus two
    neighbour skins at the last list build ('near yes', the default), not at every particle
    ('near no'): a plate dropped at 1 m/s on a layer in a cylinder on a base, 2 ranks, 3000 steps
    with list builds and particles crossing between the ranks, ends the same to the last bit."""
    law = f"hertz {EEFF!r} {GEFF!r} 0.07 0.3"
    dumps = {}
    for near in ("yes", "no"):
        work = tmp_path / near
        work.mkdir()
        deck = (scene(plugin, True, False, 2.0, 0.0103, extra=f"vz -1.0 near {near}")
                .replace("boundary f f f", "boundary f f f\nprocessors 2 1 1")
                + f"fix base all granlab/body plane z 0.0 {law} near {near}\n"
                + f"fix side all granlab/body cylinder 0.036 z 0.0 {law} near {near}\n"
                + "neighbor 0.0005 bin\nthermo 3000\nthermo_style custom step f_plate[1] nbuild\nrun 3000\n"
                + "write_dump all custom final.dump id x y z vx vy vz omegax omegay omegaz modify sort id format float %.17g\n")
        run_lmp(work, deck, ranks=2)
        dumps[near] = (work / "final.dump").read_text()
        log = (work / "log.lammps").read_text()
    builds = int(log.split("Neighbor list builds =")[1].split()[0])
    assert builds > 10
    rows = np.array([line.split() for line in dumps["yes"].splitlines()[9:]], dtype=float)
    assert np.abs(rows[:, 4:7]).max() > 0.1          # the plate's blow set the layer moving
    assert dumps["yes"] == dumps["no"]
