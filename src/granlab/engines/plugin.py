"""Build and locate granlab's C++ plugin (fix granlab/body).

Compiled against the LAMMPS wheel's headers with the MPICH wheel's mpicxx on
first use, cached under ``$GRANLAB_CACHE`` (default ~/.cache/granlab) in a
directory named by the hash of the sources, compiler flags and LAMMPS
version, so an edited source or another LAMMPS gets a fresh build.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from importlib import resources
from pathlib import Path

from granlab.engines import lammps
from granlab.errors import EngineMissing

FLAGS = ["-O3", "-fno-math-errno", "-fno-trapping-math", "-fPIC", "-shared", "-std=c++17", "-DLAMMPS_SMALLBIG"]


def sources() -> list[Path]:
    root = Path(str(resources.files("granlab.engines").joinpath("cpp")))
    return sorted(p for p in root.iterdir() if p.suffix in (".cpp", ".h"))


def cache_root() -> Path:
    return Path(os.environ.get("GRANLAB_CACHE", Path.home() / ".cache" / "granlab"))


def build_key() -> str:
    h = hashlib.sha256()
    for p in sources():
        h.update(p.name.encode())
        h.update(p.read_bytes())
    h.update(" ".join(FLAGS).encode())
    b = lammps.build()      # one build per LAMMPS (version, executable, headers, compiler)
    h.update(lammps.lammps_version().encode())
    if b.system:
        h.update(f"{b.lmp}|{lammps.include_dir()}|{compiler_wrapper()}".encode())
    return h.hexdigest()[:16]


def plugin_path(build: bool = True) -> Path:
    """Path of granlab.so, building it first when it is missing or stale."""
    target = cache_root() / "plugin" / build_key() / "granlab.so"
    if target.exists() or not build:
        return target
    _compile(target)
    return target


def compiler_wrapper() -> Path:
    """The MPI C++ wrapper the plugin is built with: the MPICH wheel's, or for a site's LAMMPS
    GRANLAB_MPICXX (default: mpicxx on the PATH, its MPI's)."""
    if not lammps.build().system:
        return lammps.mpich_bin("mpicxx")
    given = os.environ.get(lammps.MPICXX_ENV, "mpicxx")
    found = shutil.which(given)
    if found is None:
        raise EngineMissing(f"{lammps.MPICXX_ENV}: no MPI C++ compiler '{given}' to build granlab's plugin for "
                            f"{lammps.build().lmp}; set {lammps.MPICXX_ENV} to the wrapper of that build's MPI")
    return Path(found)


def _compile(target: Path) -> None:
    cxx = compiler_wrapper()
    compiler = os.environ.get("CXX", "c++")
    if shutil.which(compiler) is None:
        raise EngineMissing(f"no C++ compiler '{compiler}' found to build granlab's LAMMPS plugin; "
                            "install one (Debian: apt-get install g++) or set CXX")
    target.parent.mkdir(parents=True, exist_ok=True)
    cpp = [str(p) for p in sources() if p.suffix == ".cpp"]
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        out = Path(tmp) / "granlab.so"
        version = lammps.plugin_version_string()
        cmd = [str(cxx), *FLAGS, f'-DGRANLAB_LAMMPS_VERSION="{version}"', f"-I{lammps.include_dir()}",
               *cpp, "-o", str(out)]
        env = dict(os.environ) if lammps.build().system else dict(os.environ, MPICH_CXX=compiler)
        proc = subprocess.run(cmd, capture_output=True, text=True, env=env, check=False)
        if proc.returncode != 0:
            raise EngineMissing(f"building the granlab plugin failed:\n{proc.stderr.strip()[-2000:]}")
        os.replace(out, target)  # atomic: a half-written library is never cached
