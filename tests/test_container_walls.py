"""The container's walls under the report's ball-wall law (container.walls = "hill": fix
granlab/body plane and cylinder): a wall is flat in the contact law (memo eq. 17, R_eff the
particle's radius), where LAMMPS's zcylinder counts the cylinder's curvature."""

from __future__ import annotations

import math

import numpy as np
import pytest

from granlab.physics.contact import Material, effective_modulus, effective_shear_modulus, lammps_coeffs, sphere_mass
from granlab.engines.decks import preamble
from granlab.kernel.dem import Bed, Kernel, Law
from conftest import run_lammps

GRANITE, STEEL = Material(29e9, 0.15, 2650.0), Material(210e9, 0.3, 7850.0)
EPP, GPP = effective_modulus(GRANITE, GRANITE), effective_shear_modulus(GRANITE, GRANITE)
EPW, GPW = effective_modulus(GRANITE, STEEL), effective_shear_modulus(GRANITE, STEEL)
R, RC = 0.005, 0.05         # particle and container radius (m)
DT = 1e-7


def walls_deck(plugin: str, x: list, v: list, w: list, walls: str = "hill") -> str:
    """Particles of radius R in the container (a cylinder of radius RC on a base at z = 0)."""
    atoms = "".join(f"create_atoms 1 single {p[0]!r} {p[1]!r} {p[2]!r}\n" for p in x)
    motion = "".join(f"set atom {k + 1} vx {a[0]!r} vy {a[1]!r} vz {a[2]!r} omega {b[0]!r} {b[1]!r} {b[2]!r}\n"
                     for k, (a, b) in enumerate(zip(v, w)))
    law = f"hertz {EPW!r} {GPW!r} 0.07 0.3 guard 0.25 tangential memo"
    if walls == "hill":
        fixes = (f"fix container all granlab/body cylinder {RC!r} z 0.0 {law}\n"
                 f"fix base all granlab/body plane z 0.0 {law}\n")
    else:
        pw = lammps_coeffs(GRANITE, STEEL, 0.07, 0.3).pair_args()
        fixes = (f"fix container all wall/gran granular {pw} zcylinder {RC!r}\n"
                 f"fix base all wall/gran granular {pw} zplane 0.0 NULL\n")
    return preamble(plugin) + f"""region box block -0.06 0.06 -0.06 0.06 -0.01 0.1
create_box 1 box
{atoms}set type 1 diameter {2 * R!r}
set type 1 density 2650
{motion}pair_style granlab/hill
pair_coeff * * {EPP!r} {GPP!r} 0.07 0.4
neighbor 0.001 bin
{fixes}fix integrate all nve/sphere
fix gravity all gravity 9.81 vector 0 0 -1
timestep {DT!r}
"""


def state(lmp, n: int) -> np.ndarray:
    """Rows x v omega in atom-ID order."""
    order = np.argsort(lmp.numpy.extract_atom("id")[:n])
    return np.hstack([lmp.numpy.extract_atom(name)[:n][order] for name in ("x", "v", "omega")])


# on the base, sliding; against the cylinder, sticking then sliding; in the corner, both
X = [[0.0, 0.0, R - 2e-6], [RC - R + 2e-6, 0.0, 0.03], [0.0, -(RC - R + 1e-6), R - 1e-6]]
V = [[0.8, 0.1, -0.2], [0.3, 0.05, -0.01], [0.02, -0.3, -0.4]]
W = [[0.0, 5.0, 0.0], [0.0, 0.0, 30.0], [10.0, 0.0, -3.0]]


def test_the_container_walls_give_the_reference_kernels_motion(tmp_path, plugin):
    steps = 400
    lmp = run_lammps(walls_deck(plugin, X, V, W) + f"run {steps}\n", tmp_path)
    got = state(lmp, len(X))
    lmp.close()
    bed = Bed(np.array(X), np.array(V), np.array(W), np.full(3, R), np.full(3, sphere_mass(R, 2650.0)))
    Kernel(bed, Law(EPP, GPP, 0.07, 0.4), Law(EPW, GPW, 0.07, 0.3), dt=DT, rc=RC).run(steps * DT)
    ref = np.hstack([bed.x, bed.v, bed.w])
    assert np.abs(ref[:, 3:6] - np.array(V)).max() > 0.01      # the walls acted
    # to round-off (measured: 4e-13 m/s, 3e-11 rad/s)
    np.testing.assert_allclose(got[:, :3], ref[:, :3], rtol=0, atol=1e-14)
    np.testing.assert_allclose(got[:, 3:6], ref[:, 3:6], rtol=0, atol=1e-11)
    np.testing.assert_allclose(got[:, 6:], ref[:, 6:], rtol=0, atol=1e-9)


def wall_force(tmp_path, plugin, walls: str, delta: float) -> float:
    """The force of a resting particle overlapping the cylinder by delta."""
    deck = walls_deck(plugin, [[RC - R + delta, 0.0, 0.03]], [[0.0, 0.0, 0.0]], [[0.0, 0.0, 0.0]], walls)
    lmp = run_lammps(deck.replace("fix gravity all gravity 9.81 vector 0 0 -1\n", "")
                     + "compute fx all reduce sum fx\nthermo_style custom step c_fx\nrun 0\n", tmp_path / walls)
    fx = -lmp.extract_compute("fx", 0, 0)
    lmp.close()
    return fx


def test_a_flat_wall_gives_the_memos_force_where_lammps_counts_the_curvature(tmp_path, plugin):
    delta = 1e-5
    for walls in ("hill", "granular"):
        (tmp_path / walls).mkdir()
    # memo eqs. 9, 14, 17: kn = 4/3 E_eff sqrt(R_eff), R_eff = r for a wall
    memo = 4.0 / 3.0 * EPW * math.sqrt(R) * delta ** 1.5
    assert wall_force(tmp_path, plugin, "hill", delta) == pytest.approx(memo, rel=1e-12)
    # fix wall/gran zcylinder: the concave wall's curvature raises R_eff (80.41 N against 78.38 N)
    assert wall_force(tmp_path, plugin, "granular", delta) > 1.02 * memo
