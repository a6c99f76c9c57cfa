"""The tangential and moisture history survives run boundaries (DESIGN 2: xi is kept while a
contact lasts, a bridge while it holds): a run cut into `pre no` runs, `run 0` setups, restart
files and ranks gives the forces of the continuous run.

Scenes: two 10 mm granite spheres in contact (overlap 10 um), one moved sideways at 1 mm/s by
`fix move` (velocities prescribed, so a full setup recomputes exactly the force of the step
before); the same pair pulled apart while bridged ('bridges contact': held beyond the dry list);
a particle dragged under a fixed disc (fix granlab/body); a block of 512 moving spheres (the
decks' settling checks are `run N pre no`)."""

from __future__ import annotations

import numpy as np
import pytest

from granlab.physics.contact import Material, effective_modulus, effective_shear_modulus
from granlab.engines.decks import preamble
from conftest import moving_block, run_lmp

GRANITE = Material(29e9, 0.15, 2650.0)
EEFF, GEFF = effective_modulus(GRANITE, GRANITE), effective_shear_modulus(GRANITE, GRANITE)
R = 0.005
OVERLAP = 1e-5
FORMS = {"dry": "none", "exponential": "exponential 0.8 0.005 0.001", "suction": "suction 80500.0",
         "bridge": f"bridge {(2 * 1.06e-3) ** 3!r} 0.0 7.56",
         "exponential-on-contact": "exponential 0.8 0.005 0.001 bridges contact"}
# a one-type list carries the moisture reach in its skin (exponential 2 Scr, suction R0, bridge
# its rupture gap); 'on contact' lists dry
SKIN = {"dry": 1e-3, "exponential": 3e-3, "suction": 6e-3, "bridge": 3.2e-3, "exponential-on-contact": 1e-3}
# the cuts of a 2000-step run; 'rebuilds' lists every 100 steps (check no), else only on motion
SPLITS = {
    "continuous": "run 2000",
    "pre no": "run 1000\nrun 500 pre no post no\nrun 500 pre no post no\nrun 0 post no",
    "pre no, rebuilds": "run 1000\nrun 300 pre no post no\nrun 700 pre no post no\nrun 0 post no",
    "setups": "run 500\nrun 0\nrun 500\nrun 0 post no\nrun 1000 pre no\nrun 0",
    "restart": "run 1000\nrun 500 pre no post no\nwrite_restart half.restart\nrun 500 pre no post no",
}
PRINT = "fix out all print 100 \"$(step) $(fx[1]:%.17g) $(fy[1]:%.17g) $(fz[1]:%.17g) " \
        "$(fx[2]:%.17g) $(fy[2]:%.17g) $(fz[2]:%.17g)\" file forces.txt screen no\n"


def pair_scene(plugin: str, form: str, vx: float = 0.0, vy: float = 1e-3, skin: float | None = None) -> str:
    """Sphere 1 at rest, sphere 2 moved at (vx, vy, 0); the pair straddles x = 0 (one per rank)."""
    return preamble(plugin) + f"""
region box block -0.05 0.05 -0.05 0.05 -0.05 0.05
create_box 1 box
create_atoms 1 single {-R!r} 0 0
create_atoms 1 single {R - OVERLAP!r} 0 0
set group all diameter {2 * R!r}
set group all density 2650
""" + motion(form, vx, vy, skin)


def motion(form: str, vx: float, vy: float, skin: float | None, fresh: bool = True) -> str:
    """Contact law and prescribed motion (fix move from the atoms' present positions)."""
    return f"""
neighbor {skin or SKIN[form]!r} bin
neigh_modify delay 0 every 1 check yes
pair_style granlab/hill moisture {FORMS[form]}
pair_coeff * * {EEFF} {GEFF} 0.07 0.4
group one id 1
group two id 2
fix still one move linear 0 0 0
fix drag two move linear {vx!r} {vy!r} 0
timestep 1e-6
""" + (PRINT if fresh else PRINT.replace("file forces.txt", "append forces.txt"))


def forces(path) -> dict[int, list[np.ndarray]]:
    """The printed rows by step (a step printed at a run boundary appears more than once)."""
    rows: dict[int, list[np.ndarray]] = {}
    for line in path.read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        step, *values = line.split()
        rows.setdefault(int(step), []).append(np.array(values, dtype=float))
    return rows


def run_split(tmp_path, plugin, form: str, split: str, ranks: int = 1, **scene) -> dict[int, list[np.ndarray]]:
    work = tmp_path / f"{split}-{ranks}".replace(" ", "_").replace(",", "")
    work.mkdir()
    deck = pair_scene(plugin, form, **scene) + SPLITS[split] + "\n"
    if split == "rebuilds" or "rebuilds" in split:
        deck = deck.replace("neigh_modify delay 0 every 1 check yes", "neigh_modify delay 0 every 100 check no")
    run_lmp(work, deck, ranks)
    if split == "restart":    # the rest in a fresh process from the restart file
        rest = work / "resumed"
        rest.mkdir()
        (rest / "forces.txt").write_text((work / "forces.txt").read_text())
        run_lmp(rest, preamble(plugin) + "read_restart ../half.restart\n"
                + motion(form, scene.get("vx", 0.0), scene.get("vy", 1e-3), scene.get("skin"), fresh=False)
                + "run 500\n", ranks)
        work = rest
    return forces(work / "forces.txt")


def assert_same_forces(split: dict, continuous: dict, steps: int = 2000) -> None:
    for step in range(100, steps + 1, 100):
        want = continuous[step][0]
        scale = np.abs(want).max()
        for got in split[step]:
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale, err_msg=f"step {step}")


@pytest.mark.parametrize("split", [s for s in SPLITS if s != "continuous"])
@pytest.mark.parametrize("form", sorted(FORMS))
def test_a_sliding_contact_cut_into_runs_keeps_the_tangential_force_of_the_continuous_run(
        tmp_path, plugin, form, split):
    continuous = run_split(tmp_path, plugin, form, "continuous")
    ft = [abs(continuous[s][0][1]) for s in (1000, 2000)]
    assert 1.0 < ft[0] <= ft[1]    # the spring loads (dry: 7.6 N at step 1000, then the Coulomb limit)
    assert_same_forces(run_split(tmp_path, plugin, form, split), continuous)


@pytest.mark.parametrize("form", ["dry", "suction", "exponential-on-contact"])
def test_a_contact_cut_into_runs_on_two_ranks_keeps_the_forces_of_the_continuous_run(tmp_path, plugin, form):
    continuous = run_split(tmp_path, plugin, form, "continuous")
    for split in ("pre no, rebuilds", "restart"):
        assert_same_forces(run_split(tmp_path, plugin, form, split, ranks=2), continuous)


def test_a_bridge_held_beyond_the_dry_list_survives_pre_no_runs(tmp_path, plugin):
    # the pair opens at step 1000 and leaves the 2 um-skin dry list soon after; its bridge (PFC3D:
    # formed on contact, report 9.5.1) is held to rupture (at a 2 mm gap): its pull must not
    # vanish in the 'pre no' runs
    scene = {"vx": 1e-2, "vy": 1e-3, "skin": 2e-6}
    continuous = run_split(tmp_path, plugin, "exponential-on-contact", "continuous", **scene)
    pull = continuous[2000][0][0]
    assert 0.5 < pull < 0.8    # sphere 1 pulled towards +x by Fmax exp(-s/Rm), s ~ 5 um
    for split in ("pre no", "pre no, rebuilds", "setups", "restart"):
        assert_same_forces(run_split(tmp_path, plugin, "exponential-on-contact", split, **scene), continuous)


def body_scene(plugin: str, split: str) -> str:
    """A particle pressed 10 um into a fixed steel disc's bottom face, dragged along y and
    spinning about the contact normal (its tangential overlap turns with it, memo eq. 2)."""
    steel = Material(210e9, 0.3, 7850.0)
    eeff, geff = effective_modulus(GRANITE, steel), effective_shear_modulus(GRANITE, steel)
    return preamble(plugin) + f"""
region box block -0.05 0.05 -0.05 0.05 -0.05 0.05
create_box 1 box
create_atoms 1 single 0 0 0
set group all diameter {2 * R!r}
set group all density 2650
set group all omega 0 0 50
pair_style zero {2 * R!r}
pair_coeff * *
neighbor 0.001 bin
fix drag all move linear 0 1e-3 0
fix disc all granlab/body disc 0.04 0.01 mass 1.0 z {R - OVERLAP!r} hertz {eeff} {geff} 0.07 0.3 fixed yes
timestep 1e-6
fix out all print 100 "$(step) $(f_disc[3]:%.17g) $(f_disc[4]:%.17g) $(f_disc[5]:%.17g)" file forces.txt screen no
""" + SPLITS[split] + "\n"


@pytest.mark.parametrize("split", ["pre no", "setups"])
def test_a_particle_dragged_under_a_body_keeps_its_tangential_force_across_runs(tmp_path, plugin, split):
    got = {}
    for name in ("continuous", split):
        work = tmp_path / name.replace(" ", "_")
        work.mkdir()
        run_lmp(work, body_scene(plugin, name))
        got[name] = forces(work / "forces.txt")
    assert abs(got["continuous"][1000][0][2]) > 1.0    # the disc drags back on the particle
    assert_same_forces(got[split], got["continuous"])


# ---- a moving bed: the decks' settling checks are 'run N pre no' --------------------------------

BED_FORMS = {"dry": ("none", 7.5e-3, 1), "suction": ("suction 80500.0", 7.5e-3, 1),
             "suction-two-types": ("suction 80500.0", 5e-4, 2),
             "suction-on-contact-held": ("suction 80500.0 bridges contact", 2e-6, 1)}
DUMP = "write_dump all custom {} id x y z vx vy vz fx fy fz tqx tqy tqz modify sort id format float %.17g\n"


def bed(plugin: str, form: str, every: int) -> str:
    """The moving block of 512 spheres (conftest.moving_block) under granlab/hill."""
    style, skin, types = BED_FORMS[form]
    return preamble(plugin) + moving_block(types) + f"""
neighbor {skin!r} bin
neigh_modify delay 0 every {every} check {"no" if every > 1 else "yes"}
pair_style granlab/hill moisture {style}
pair_coeff * * {EEFF} {GEFF} 0.07 0.4
fix integrate all nve/sphere
timestep 2e-7
"""


@pytest.mark.parametrize("ranks", [1, 2])
@pytest.mark.parametrize("every", [1, 7], ids=["rebuilds-rare", "rebuilds-every-7"])
@pytest.mark.parametrize("form", sorted(BED_FORMS))
def test_a_moving_bed_run_in_pre_no_pieces_ends_as_the_continuous_run(tmp_path, plugin, form, every, ranks):
    decks = {"continuous": "run 300\nrun 0 post no\n",
             "pieces": "run 100\nrun 100 pre no post no\nrun 100 pre no post no\nrun 0 post no\n"}
    out = {}
    for name, runs in decks.items():
        (tmp_path / name).mkdir()
        run_lmp(tmp_path / name, bed(plugin, form, every) + runs + DUMP.format("bed.dump"), ranks)
        out[name] = np.loadtxt(tmp_path / name / "bed.dump", skiprows=9)
    scale = np.abs(out["continuous"][:, 7:10]).max()
    assert scale > 1.0
    # the same steps in the same order: equal to the last bit (a lost history moves forces by
    # whole tangential increments)
    np.testing.assert_allclose(out["pieces"][:, 1:7], out["continuous"][:, 1:7], rtol=0, atol=1e-15)
    np.testing.assert_allclose(out["pieces"][:, 7:], out["continuous"][:, 7:], rtol=0, atol=1e-12 * scale)
