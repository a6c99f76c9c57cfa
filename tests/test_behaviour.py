"""Behaviour guard: a hash of every file each stage renders and of every stage's inputs, for
{lwd, dcp} x {paper, demo, tiny} x each moisture model x each engine x fresh and continued decks.

A change of layout must leave every hash as it is; a change that is meant to alter a deck rewrites
tests/golden/behaviour.json with ``python tests/test_behaviour.py --write`` and says why in its
commit. Rendering only: nothing runs, so the whole matrix takes seconds.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

from granlab.chain.registry import CHAINS, STAGES
from granlab.config.chain import MOISTURE_MODELS, as_dict, load_config
from granlab.errors import GranlabError
from granlab.engines.plugin import plugin_path
from granlab.chain import deck as chain_deck
from granlab.chain.model import Scene
from granlab.chain.deck import prepare
from granlab.run.manifest import stage_inputs

SUSPENDED_PARTICLES = chain_deck.suspended_particles

HERE = Path(__file__).parent
HASHES = HERE / "golden" / "behaviour.json"
TINY = {"lwd": HERE / "data" / "tiny.toml", "dcp": HERE / "data" / "tiny-dcp.toml"}

# each moisture model with the inputs it needs (report Ch. 5-7; Table 13's 8 % PFC values)
MOISTURE = {
    "none": (),
    "exponential": ("moisture.fmax_n=0.225", "moisture.scr_m=1.06e-3"),
    "liquid_bridge": ("moisture.moisture_gravimetric=0.08",),
    "suction": ("moisture.tau_kpa=250",),
    "hybrid": ("moisture.tau_kpa=250", "moisture.friction_fines=0.3"),
}
assert set(MOISTURE) == set(MOISTURE_MODELS)
VARIANTS = {"": (), "hammer": ("blows.model=hammer",)}

# the state a stage starts from, as its parent's (or its own) stage.json states it
PARENT = {"results": {"surface_m": 0.05, "plate_z_m": 0.051, "surcharge_z_m": 0.052, "cone_tip_z_m": 0.04,
                      "tip_release_z_m": 0.041, "atom_types": 3},
          "events": [{"phase": 2, "tag": "impact2", "t_start_s": 1.0, "t_end_s": 1.2, "body_z_start_m": 0.05}]}
CHECKPOINT = {"phase": 1, "tag": "", "t_s": 0.05, "checks": 3, "t_start_s": 0.0, "body_z_start_m": 0.05,
              "step": 50000, "window": {"height_1": 0.04, "w_count": 3}, "restart": "checkpoint_50000.restart"}
# the decks of a stage: fresh, continued after its first phase, from a checkpoint (inside the
# first phase that writes them), the compaction's closing phases after 2 drops, an extension of the finished stage
DECKS = {"fresh": {}, "resume1": {"resume": 1}, "checkpoint": {"checkpoint": CHECKPOINT},
         "closing": {"resume": 2, "closing_after": 2, "upto": 4}, "extend": {"extend_s": 0.1, "own": PARENT}}
ONLY = {"closing": "-compact", "extend": "-load"}


def lattice_bed(radius: float, n: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """(radii, positions) of n^3 touching equal spheres on a cubic lattice: a dropped bed for
    Model I's bridge count without running LAMMPS."""
    g = np.arange(n) * 2.0 * radius
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    return np.full(len(pos), radius), pos


def config(test: str, preset: str, moisture: str, engine: str, variant: str = ""):
    base = "demo" if preset == "tiny" else preset
    files = (TINY[test],) if preset == "tiny" else ()
    sets = ((f"moisture.model={moisture}",) + MOISTURE[moisture]) if moisture != "none" else ()
    sets += VARIANTS[variant]
    cfg, _ = load_config(test, base, files=files, sets=sets)
    if engine != "lammps":
        cfg = dataclasses.replace(cfg, numerics=dataclasses.replace(cfg.numerics, engine=engine))
        cfg.check()
    return cfg


_SUSPENDED: dict[str, tuple[str, float]] = {}


def suspended_once(cfg, half_width: float) -> tuple[str, float]:
    """chain.deck.suspended_particles, computed once per packing: it reads the mixture, container,
    drop, particle density and seed only (not the moisture or the engine), and the paper's takes
    15 s."""
    key = digest([as_dict(getattr(cfg, k)) for k in ("mixture", "container", "drop", "particle")]
                 + [cfg.numerics.seed, half_width])
    if key not in _SUSPENDED:
        _SUSPENDED[key] = SUSPENDED_PARTICLES(cfg, half_width)
    return _SUSPENDED[key]


def digest(obj) -> str:
    return hashlib.sha256(json.dumps(obj, sort_keys=True, default=repr).encode()).hexdigest()[:16]


def rendered(test: str, preset: str, moisture: str, engine: str, variant: str = "") -> dict[str, str]:
    """name -> hash of the rendered files and the inputs of every stage and deck of one scene
    (or of the kind of error that refuses it: a refusal is behaviour too, its wording is not)."""
    chain_deck.suspended_particles = suspended_once
    try:
        return _rendered(test, preset, moisture, engine, variant)
    finally:
        chain_deck.suspended_particles = SUSPENDED_PARTICLES


def _rendered(test: str, preset: str, moisture: str, engine: str, variant: str) -> dict[str, str]:
    try:
        cfg = config(test, preset, moisture, engine, variant)
    except GranlabError as e:
        return {"config": digest(f"refused: {type(e).__name__}")}
    out = {}
    for name in CHAINS[test]:
        stage = STAGES[name]
        out[f"{name}/inputs"] = digest(stage_inputs(cfg, stage))
        moist = stage.moist(cfg)
        scene_args = dict(moist=moist, atom_types=3 if stage.parent else 0,
                          bed=lambda: lattice_bed(cfg.mixture.max_radius_m))
        for deck, kw in DECKS.items():
            if deck in ONLY and not name.endswith(ONLY[deck]):
                continue
            scene = Scene(cfg, stage.timestep(cfg) if stage.timestep else None, **scene_args)
            out[f"{name}/{deck}"] = digest(deck_files(stage, scene, kw))
    return out


def deck_files(stage, scene, kw: dict) -> dict | str:
    """The files of one deck (a checkpoint: inside the first phase that writes them), or the
    error that refuses it."""
    search = "checkpoint" in kw
    # the compaction's settling phase comes in its closing deck
    tries = [dict(base, resume=k, checkpoint=dict(CHECKPOINT, phase=k + 1))
             for base in ({}, {"closing_after": 2, "upto": 4}) for k in range(40)] if search else [kw]
    for k in tries:
        try:
            files = prepare(stage, scene, PARENT, **k)
        except (TypeError, IndexError):      # this phase writes no checkpoints, or no such phase
            if search:
                continue
            raise
        except (GranlabError, KeyError, IndexError) as e:   # no such deck for this stage
            return f"refused: {type(e).__name__}"
        return {name: text.replace(str(plugin_path()), "PLUGIN_PATH") for name, text in files.items()}
    return "no phase writes checkpoints"


SCENES = [(t, p, m, e) for t in ("lwd", "dcp") for p in ("paper", "demo", "tiny") for m in MOISTURE
          for e in ("lammps", "liggghts")]
# other choices that change decks: the DCP's falling hammer (Appendix B)
SCENES += [("dcp", p, m, "lammps", "hammer") for p in ("paper", "demo", "tiny") for m in ("none", "hybrid")]


def all_hashes() -> dict[str, dict[str, str]]:
    return {"/".join(s): rendered(*s) for s in SCENES}


@pytest.fixture(scope="module")
def recorded() -> dict:
    return json.loads(HASHES.read_text())


@pytest.mark.parametrize("scene", SCENES, ids="/".join)
def test_every_deck_and_input_renders_as_recorded(scene, recorded):
    now, before = rendered(*scene), recorded["/".join(scene)]
    changed = sorted(k for k in now.keys() | before.keys() if now.get(k) != before.get(k))
    assert not changed, f"{'/'.join(scene)}: rendered differently: {', '.join(changed)}"


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/test_behaviour.py --write   (rewrites tests/golden/behaviour.json)")
    HASHES.write_text(json.dumps(all_hashes(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {HASHES}")
