"""pair granlab/hill on a small moist bed: 1 and 2 MPI ranks agree; a restart continues it."""

from __future__ import annotations

import numpy as np
import pytest

from granlab.physics.contact import Material, effective_modulus, effective_shear_modulus
from granlab.engines.decks import preamble
from conftest import moving_block, run_lmp

GRANITE = Material(29e9, 0.15, 2650.0)
EEFF, GEFF = effective_modulus(GRANITE, GRANITE), effective_shear_modulus(GRANITE, GRANITE)
MOIST = {"exponential": "exponential 0.2 0.004 0.0008", "suction": "suction 80500.0",
         "suction-on-contact": "suction 80500.0 bridges contact",
         "suction-on-contact-held": "suction 80500.0 bridges contact", "suction-two-types": "suction 80500.0"}
# the skin; 'held': 2 um, so that bridged pairs leave the dry list within the run and are held;
# 'two types' (as granlab's beds, one type per size class): per-type cut-offs, the list trimmed
# to each pair's own reach plus a 0.5 mm skin
SKIN = {"suction-on-contact-held": 2e-6, "suction-two-types": 5e-4}
TYPES = {"suction-two-types": 2}
STEPS = 100


def setup(plugin: str, form: str) -> str:
    """The moving block of 512 spheres (conftest.moving_block), moisture on."""
    return preamble(plugin) + moving_block(TYPES.get(form, 1)) + pair(form)


def pair(form: str) -> str:
    return f"""
neighbor {SKIN.get(form, 0.0075)} bin
neigh_modify delay 0 every 1 check yes
pair_style granlab/hill moisture {MOIST[form]}
pair_coeff * * {EEFF} {GEFF} 0.07 0.4
fix integrate all nve/sphere
timestep 2e-7
"""


DUMP = "write_dump all custom {} id x y z fx fy fz tqx tqy tqz modify sort id format float %.17g\n"


def dump(path) -> np.ndarray:
    """Rows id x y z f t, in lattice-site order (the particles moved far less than a spacing)."""
    rows = np.loadtxt(path, skiprows=9)
    site = np.round((rows[:, 1:4] + 0.0203) / 0.0058) @ np.array([64.0, 8.0, 1.0])
    return rows[np.argsort(site)]


@pytest.mark.parametrize("form", sorted(MOIST))
def test_one_and_two_ranks_give_the_same_forces(tmp_path, plugin, form):
    deck = setup(plugin, form) + f"run {STEPS}\n" + DUMP.format("forces.dump")
    for n in (1, 2):
        (tmp_path / str(n)).mkdir()
        run_lmp(tmp_path / str(n), deck, n)
    one, two = dump(tmp_path / "1" / "forces.dump"), dump(tmp_path / "2" / "forces.dump")
    assert len(one) == 512
    # same physics, different summation order: agreement to rounding grown over the run
    scale = np.abs(one[:, 4:7]).max()
    assert scale > 1.0
    np.testing.assert_allclose(two[:, 1:4], one[:, 1:4], rtol=0, atol=1e-12)
    np.testing.assert_allclose(two[:, 4:7], one[:, 4:7], rtol=0, atol=1e-8 * scale)
    assert "granlab/hill: moisture" in (tmp_path / "2" / "log.lammps").read_text()


@pytest.mark.parametrize("form", ["suction", "suction-on-contact", "suction-on-contact-held", "suction-two-types"])
def test_a_restart_continues_with_the_same_moisture_and_contact_history(tmp_path, plugin, form):
    # on contact: the bridges of pairs apart are in the history too
    (tmp_path / "a").mkdir(), (tmp_path / "b").mkdir()
    run_lmp(tmp_path / "a", setup(plugin, form) + f"run {STEPS}\nwrite_restart ../half.restart\n"
        f"run {STEPS}\n" + DUMP.format("forces.dump"))
    run_lmp(tmp_path / "b", preamble(plugin) + "read_restart ../half.restart\n" + pair(form) + f"run {STEPS}\n"
        + DUMP.format("forces.dump"))
    a, b = dump(tmp_path / "a" / "forces.dump"), dump(tmp_path / "b" / "forces.dump")
    scale = np.abs(a[:, 4:7]).max()
    np.testing.assert_allclose(b[:, 4:7], a[:, 4:7], rtol=0, atol=1e-8 * scale)
    # without the restored tangential history the forces would differ far more
    log = (tmp_path / "b" / "log.lammps").read_text()
    assert "granlab/hill: moisture suction" in log and "tau 80500 Pa" in log


def test_bridges_held_beyond_the_dry_list_give_the_forces_of_a_list_that_holds_them(tmp_path, plugin):
    # 'bridges contact' with a 2 um skin: bridged pairs that move apart leave the list and are held
    # (history fix); with a 7.5 mm skin the same pairs stay listed. Same forces to rounding.
    deck = {form: setup(plugin, form) + f"run {STEPS}\n" + DUMP.format("forces.dump")
            for form in ("suction-on-contact", "suction-on-contact-held")}
    for form, text in deck.items():
        (tmp_path / form).mkdir()
        run_lmp(tmp_path / form, text)
    listed, held = (dump(tmp_path / form / "forces.dump") for form in deck)
    scale = np.abs(listed[:, 4:7]).max()
    np.testing.assert_allclose(held[:, 1:4], listed[:, 1:4], rtol=0, atol=1e-12)
    np.testing.assert_allclose(held[:, 4:7], listed[:, 4:7], rtol=0, atol=1e-8 * scale)
    log = (tmp_path / "suction-on-contact-held" / "log.lammps").read_text()
    assert "bridged pairs beyond it held" in log
    builds = [int(line.split()[-1]) for line in log.splitlines() if line.startswith("Neighbor list builds")]
    assert builds[-1] >= 10    # the pairs did leave the list


def test_per_type_cut_offs_give_the_forces_of_a_size_based_list(tmp_path, plugin):
    # the same bed with one atom type (size-based list, the reach in a 7.5 mm skin) and with two
    # (per-type cut-offs, the list trimmed after each build to each pair's reach plus 0.5 mm)
    forces = []
    for form in ("suction", "suction-two-types"):
        (tmp_path / form).mkdir()
        run_lmp(tmp_path / form, setup(plugin, form) + f"run {STEPS}\n" + DUMP.format("forces.dump"))
        forces.append(dump(tmp_path / form / "forces.dump"))
    size_based, per_type = forces
    scale = np.abs(size_based[:, 4:7]).max()
    np.testing.assert_allclose(per_type[:, 1:4], size_based[:, 1:4], rtol=0, atol=1e-12)
    np.testing.assert_allclose(per_type[:, 4:7], size_based[:, 4:7], rtol=0, atol=1e-8 * scale)
    assert "per-type cut-off neighbour list" in (tmp_path / "suction-two-types" / "log.lammps").read_text()


@pytest.mark.parametrize("rule", ["memo", "incremental", "demp"])
def test_the_contact_batch_four_at_a_time_gives_the_one_at_a_time_numbers(tmp_path, plugin, rule):
    # granlab_contact_batch.h: the AVX2 build (four contacts per instruction, no FMA) and the
    # generic one (GRANLAB_SCALAR=1) round alike, so a run's forces are bit for bit the same
    import os
    deck = (preamble(plugin) + moving_block() + pair("exponential").replace(
        "moisture exponential 0.2 0.004 0.0008", f"tangential {rule}")
        + f"run {STEPS}\n" + DUMP.format("forces.dump"))
    runs = {}
    for scalar in ("0", "1"):
        work = tmp_path / scalar
        work.mkdir()
        os.environ["GRANLAB_SCALAR"] = scalar
        try:
            run_lmp(work, deck, 1)
        finally:
            del os.environ["GRANLAB_SCALAR"]
        runs[scalar] = dump(work / "forces.dump")
        told = "four at a time (AVX2)" if scalar == "0" else "two at a time (SSE2)"
        assert f"contacts {told}" in (work / "log.lammps").read_text()
    assert np.count_nonzero(runs["0"][:, 4:7]) > 100      # contacts carried force
    np.testing.assert_array_equal(runs["0"], runs["1"])
