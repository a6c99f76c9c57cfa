"""Viewer output: the particle dump read by an independent reader (ASE), the bodies'
meshes (meshio reads the legacy VTK that ParaView and OVITO open) where the bodies are."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

from conftest import granlab_cli
from granlab.outputs import viewing
from granlab.outputs.tables import parse_history

ase_io = pytest.importorskip("ase.io")
meshio = pytest.importorskip("meshio")


@pytest.fixture(scope="module")
def compacted_with_dumps(tiny_run, tmp_path_factory):
    rundir, _ = tiny_run
    run = tmp_path_factory.mktemp("viewing") / "run"
    shutil.copytree(rundir / "lwd-drop", run / "lwd-drop")
    shutil.copy(rundir / "config.json", run / "config.json")
    proc = granlab_cli("stage", "lwd-compact", "--run", str(run), "--set", "output.dump_interval_s=0.008")
    assert proc.returncode == 0, proc.stderr
    return run / "lwd-compact"


def test_the_dump_opens_in_an_independent_reader_with_every_particle(compacted_with_dumps):
    stage = compacted_with_dumps
    frames = ase_io.read(stage / "particles.dump", index=":", format="lammps-dump-text")
    assert len(frames) == len(viewing.dump_frames(stage / "particles.dump")) >= 5
    text = (stage / "particles.dump").read_text()
    last = np.loadtxt(text.rsplit("ITEM: ATOMS", 1)[1].splitlines()[1:])   # id type radius x y z v f
    assert len(frames[-1]) == len(last) == 120
    assert frames[-1].get_positions() == pytest.approx(last[:, 3:6], abs=1e-9)
    assert list(frames[-1].arrays["type"]) == list(last[:, 1].astype(int))


def test_a_body_mesh_per_frame_with_the_lid_where_the_history_puts_it(compacted_with_dumps):
    stage = compacted_with_dumps
    history = parse_history(stage, "lwd")
    frames = viewing.dump_frames(stage / "particles.dump")
    lids = 0
    for step, t, _ in frames:
        mesh = meshio.read(stage / "bodies" / f"bodies.{step}.vtk")
        body = mesh.cell_data["body"][0].ravel()
        assert set(body) <= {0, 1} and 0 in body                 # the container is always there
        if 1 in body:                                           # the lid, while it drops
            lids += 1
            z = mesh.points[np.unique(mesh.cells[0].data[body == 1])][:, 2]
            assert z.min() == pytest.approx(np.interp(t, history["time_s"], history["body_z_m"]), abs=1e-8)
    assert 0 < lids < len(frames)                              # lifted off for the final settling


def test_cone_mesh_has_the_tip_sphere_tangent_to_the_cone():
    rod, apex, tip, z = 0.01, 60.0, 0.001, 0.05
    prof = viewing.cone_profile(rod, apex, tip, z)
    assert prof[0] == (0.0, z)                                    # the lowest point of the tip
    rho_t, z_t = prof[7]                                          # the tangent point
    assert math.hypot(rho_t, z_t - (z + tip)) == pytest.approx(tip)
    slope = (prof[8][0] - rho_t) / (prof[8][1] - z_t)             # d rho / dz along the cone
    assert slope == pytest.approx(math.tan(math.radians(apex / 2)))
    normal_angle = math.atan2(z + tip - z_t, rho_t)               # sphere normal at the tangent point
    assert normal_angle == pytest.approx(math.radians(apex / 2))  # perpendicular to the cone line
    assert prof[8][0] == rod


def test_disc_mesh_spans_its_radius_and_thickness():
    pts, tris = viewing.revolve(viewing.disc_profile(0.1, 0.02, 0.3))
    assert np.hypot(pts[:, 0], pts[:, 1]).max() == pytest.approx(0.1)
    assert (pts[:, 2].min(), pts[:, 2].max()) == pytest.approx((0.3, 0.32))
    assert tris.max() < len(pts)


def test_a_dump_is_read_from_its_header(tmp_path):
    """granlab.dumps: columns by the ATOMS line's names, the box and time of each frame."""
    from granlab.engines import formats
    text = ("ITEM: TIMESTEP\n10\nITEM: TIME\n0.5\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff fm\n"
            "-1 1\n-2 2\n0 3.5\nITEM: ATOMS id radius x y z\n2 0.1 0 0 1\n1 0.2 0 0 2\n")
    path = tmp_path / "a.dump"
    path.write_text(text + text.replace("TIMESTEP\n10", "TIMESTEP\n20"))
    found = formats.frames(path)
    assert [f.timestep for f in found] == [10, 20] and found[0].time == 0.5 and found[0].box[2] == (0.0, 3.5)
    last = formats.last_frame(path)
    assert last.column("radius").tolist() == [0.1, 0.2] and last.columns_of("x", "z").tolist() == [[0, 1], [0, 2]]
