"""Render LAMMPS decks from the Jinja2 templates (one environment, set up once).

Templates hold LAMMPS syntax only; every number and choice is computed in
Python (chain/model.py) and handed in. Rendering is pure: a deck is text in
memory before anything touches disk (dry runs, golden tests, hashes).
"""

from __future__ import annotations

import functools
import math
import shlex
from importlib import resources

import jinja2

from granlab.errors import ConfigError


def lammps_number(value: float) -> str:
    """A number as its shortest exact decimal (Python's repr round-trips floats)."""
    if isinstance(value, bool):
        raise ConfigError(f"boolean {value!r} where a number was expected in a deck")
    if isinstance(value, int):
        return str(value)
    if not math.isfinite(value):
        raise ConfigError(f"non-finite number {value!r} in a deck")
    return repr(float(value))


def lammps_quote(text: str) -> str:
    """Quote a path for a LAMMPS command line (handles spaces; refuses what LAMMPS cannot quote)."""
    s = str(text)
    if '"""' in s or "\n" in s:
        raise ConfigError(f"path {s!r} cannot be written in a LAMMPS deck")
    if "'" not in s and '"' not in s and " " not in s:
        return s
    if '"' not in s:
        return f'"{s}"'
    if "'" not in s:
        return f"'{s}'"
    return f'"""{s}"""'


@functools.cache
def environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(resources.files("granlab.templates"))),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["num"] = lammps_number
    env.filters["q"] = lammps_quote
    env.filters["shq"] = shlex.quote
    return env


def render(template: str, context: dict) -> str:
    return environment().get_template(template).render(**context)


# MPI decomposition: the stages split the cylinder across (x-y: every rank has
# particles at every height). A settled bed split along its height at equal particle counts
# (fix balance shift z: its cut is one cross-section, a fifth of the ghost particles of an x-y
# cut through the paper beds) runs bare LAMMPS faster (benchmarks/rank_speedup.py --split bed)
# but gave the 2-rank demo chains wrong plate deflections: only the benchmark uses it
COLUMN_SPLIT = "* * 1"
BED_SPLIT = "1 1 *"


def preamble(plugin_path: str | None = None, processors: str = COLUMN_SPLIT) -> str:
    """The first lines of every granlab deck (SI units, spheres, newton off for the contact
    histories, the decomposition), optionally loading the plugin: for benchmarks and tests."""
    return render("preamble.lmp.j2", {"plugin_path": plugin_path, "processors": processors})
