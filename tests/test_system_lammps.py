"""A LAMMPS that is not the wheel's (engines/lammps.py, GRANLAB_LMP / --lmp): Debian's build is
refused with the reason, and a build named by path runs a stage under its own MPI launcher, with
granlab's plugin built against its headers and cached apart."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import TINY
from granlab.engines import lammps
from granlab.errors import ConfigError, EngineMissing

# Debian's lammps package (29 Sep 2021 - Update 2, OpenMPI); GRANLAB_DEBIAN_LMP: elsewhere (CI hides it)
DEBIAN_LMP = Path(os.environ.get("GRANLAB_DEBIAN_LMP", "/usr/bin/lmp"))


def drop(run: Path, *more: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "granlab", "stage", "lwd-drop", "--run", str(run), "--config",
                           str(TINY), "--set", "drop.max_time_s=0.05", *more], capture_output=True, text=True,
                          env=env, check=False)


@pytest.mark.skipif(not DEBIAN_LMP.exists() and os.environ.get("GRANLAB_REQUIRE_DEBIAN_LAMMPS") != "1",
                    reason="Debian's lammps is not installed (apt-get install lammps)")
def test_debians_lammps_is_refused_for_want_of_the_plugin_package(tmp_path):
    proc = drop(tmp_path / "run", "--lmp", str(DEBIAN_LMP))
    assert proc.returncode == EngineMissing.exit_code, proc.stderr
    assert "LAMMPS 29 Sep 2021" in proc.stderr and "without the PLUGIN package" in proc.stderr
    assert "-D PKG_PLUGIN=on" in proc.stderr
    assert not (tmp_path / "run" / "lwd-drop").exists()


def test_a_missing_lammps_executable_is_refused_with_what_to_do(tmp_path):
    proc = drop(tmp_path / "run", "--lmp", str(tmp_path / "no-lmp"))
    assert proc.returncode == EngineMissing.exit_code
    assert "no such LAMMPS executable" in proc.stderr and "GRANLAB_LMP" in proc.stderr


def test_a_lammps_named_by_path_runs_a_stage_as_the_wheels_does(tmp_path):
    """The wheel's lmp named as a site's build would be (its MPI set up by the user, as a module
    would): launched by GRANLAB_MPIEXEC even on one rank, the plugin compiled against the headers
    given, cached under its own key; the drop ends where the in-process one ends."""
    cache = tmp_path / "cache"
    site = dict(os.environ, GRANLAB_CACHE=str(cache), GRANLAB_LMP=str(lammps.lammps_dir() / "lmp"),
                GRANLAB_MPIEXEC=str(lammps.mpich_bin("mpiexec")), GRANLAB_MPICXX=str(lammps.mpich_bin("mpicxx")),
                GRANLAB_LMP_INCLUDE=str(lammps.lammps_dir() / "include" / "lammps"), MPICH_CXX="c++",
                LD_LIBRARY_PATH=str(lammps.mpich_lib_dir()))
    wheel = dict(os.environ, GRANLAB_CACHE=str(cache))
    wheel.pop("GRANLAB_LMP", None)
    ours, theirs = drop(tmp_path / "site", env=site), drop(tmp_path / "wheel", env=wheel)
    assert ours.returncode == 0 and theirs.returncode == 0, ours.stderr + theirs.stderr
    site_man, wheel_man = (json.loads((tmp_path / d / "lwd-drop" / "stage.json").read_text()) for d in ("site", "wheel"))
    assert site_man["launch"].startswith(f"{site['GRANLAB_MPIEXEC']} -n 1 ") and site_man["launch"].endswith(
        f"(LAMMPS {wheel_man['lammps_version']})")
    assert wheel_man["launch"] == "in-process lammps module"
    assert len(list((cache / "plugin").iterdir())) == 2        # one build per LAMMPS
    for key in ("solid_fraction", "surface_m"):
        assert site_man["results"][key] == pytest.approx(wheel_man["results"][key], rel=1e-9)


def test_an_accelerator_suffix_is_refused_since_granlabs_styles_have_none(tmp_path):
    site = dict(os.environ, GRANLAB_LMP=str(lammps.lammps_dir() / "lmp"),
                GRANLAB_MPIEXEC=f"{lammps.mpich_bin('mpiexec')} -sf kk", LD_LIBRARY_PATH=str(lammps.mpich_lib_dir()))
    proc = drop(tmp_path / "run", env=site)
    assert proc.returncode == ConfigError.exit_code
    assert "-sf is a LAMMPS switch for accelerated styles" in proc.stderr and "run on the host" in proc.stderr


def test_a_lammps_that_cannot_start_is_refused_as_such_not_as_lacking_packages(tmp_path):
    site = dict(os.environ, GRANLAB_LMP=str(lammps.lammps_dir() / "lmp"), LD_LIBRARY_PATH="")   # no MPI library
    proc = drop(tmp_path / "run", env=site)
    assert proc.returncode == EngineMissing.exit_code
    assert "did not run as LAMMPS does" in proc.stderr and "LD_LIBRARY_PATH" in proc.stderr
