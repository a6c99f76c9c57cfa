"""What code made a stage: granlab's commit, the plugin build and a hash of the stage's deck, kept
in stage.json so that a result names the code behind it and a stage interrupted under one deck is
not continued under another (the restarts of a long run hold the old deck's state)."""

from __future__ import annotations

import functools
import hashlib
import json
import subprocess
from pathlib import Path

from granlab.engines import plugin

SOURCE_ROOT = Path(__file__).resolve().parents[3]   # src/granlab/run/ -> the checkout
CODE_DIRS = ("src", "templates", "stages")                   # what renders and runs a deck


def _git(*args: str) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(SOURCE_ROOT), *args], capture_output=True, text=True,
                             timeout=20, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()


@functools.lru_cache(maxsize=1)
def source_commit() -> str | None:
    """The git commit granlab runs from, '+changes' when its tracked code differs from it; None
    for an installed copy outside a git checkout."""
    if not (SOURCE_ROOT / "src" / "granlab" / "run" / "provenance.py").is_file():
        return None   # installed into site-packages: no checkout of its own
    head = _git("rev-parse", "HEAD")
    if not head:
        return None
    changed = _git("status", "--porcelain", "--untracked-files=no", "--", *CODE_DIRS)
    return head + ("+changes" if changed else "")


def plugin_build(engine: str) -> str | None:
    """The plugin's build key and the hash of its library (LAMMPS only: LIGGGHTS runs without it)."""
    if engine != "lammps":
        return None
    so = plugin.plugin_path()
    return f"{so.parent.name} sha256:{hashlib.sha256(so.read_bytes()).hexdigest()[:16]}"


def deck_sha256(files: dict[str, str]) -> str:
    """A stage's fresh deck and its files (chain.deck.prepare), free of this machine's plugin path:
    the same code and inputs give the same hash on every machine."""
    where = str(plugin.plugin_path())
    text = json.dumps({name: body.replace(where, "PLUGIN_PATH") for name, body in sorted(files.items())})
    return hashlib.sha256(text.encode()).hexdigest()


def made_by(engine: str, files: dict[str, str]) -> dict:
    """stage.json's record of the code: commit, plugin_build, deck_sha256."""
    return {"commit": source_commit(), "plugin_build": plugin_build(engine), "deck_sha256": deck_sha256(files)}
