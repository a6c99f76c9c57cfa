"""What a run directory made by an earlier granlab means today: the one place that knows the
project's history, so that older runs stay readable and their complete stages are kept.

config.json formats:
  1  'contact.pair_style = auto' meant pair granular for dry stages
  2  'auto' means granlab/hill for every particle pair (current)

Keys added after runs existed (ADDED_KEYS) take, in a record made before them, the value the run
was made with, not today's default; a stage's inputs leave such a key out when it has that value,
so a stage made before the key existed matches a configuration that states it. The values:
max_timestep_s 0 (no cap: the demo's; the paper's 1 us cap changes its dt, so older paper stages
are rerun); settle.window_s the default (stages settled by the single-check test before it are
kept, later ones settle over the window); container.walls LAMMPS's walls; contact.pair_style pair
granular when dry; moisture.bridge_count each near pair once; blows.after_pulse_timestep the
pulse's dt for the whole blow; load.rest_window_s and blows.rest_window_s 0 (the rests over
settle.window_s); load.seated_set_fraction 0 (the peaks' steadiness alone); the others their only behaviour
before the key.

Stage records (stage.json) made before a field existed, read through manifest_as_made: a drop's
results without atom_types had one atom type (DROP_ATOM_TYPES); results without at_rest are
unknown (None), without ended_by_cap none was named ([]); a record without commit, plugin_build and
deck_sha256 was made by code unknown (None), and an interrupted stage without deck_sha256 resumes
under today's deck (run.runner.refuse_another_deck). A running stage without its pid is
judged by its log's age (run.status). A drop without bed.dump gets one written from its final
restart, once, when a later stage needs the bed (run.manifest.dropped_bed).
"""

from __future__ import annotations

CONFIG_FORMAT = 2
DROP_ATOM_TYPES = 1   # a drop recorded before its results named its atom types

ADDED_KEYS = {"blows": {"after_pulse_timestep": "pulse", "rest_window_s": 0.0}, "load": {"rest_window_s": 0.0, "seated_set_fraction": 0.0}, "contact": {"pair_style": "granular", "tangential_rule": "memo"}, "container": {"walls": "granular"},
              "moisture": {"bridges": "reach", "added": "after_drop", "friction_force": "net",
                           "bridge_count": "pairs"},
              "numerics": {"engine": "lammps", "max_timestep_s": 0.0}, "settle": {"window_s": 0.1}}


def config_as_made(data: dict, fmt: int = CONFIG_FORMAT) -> dict:
    """A recorded configuration (config.json's data) in today's terms: keys added since at the
    value it was made with, values whose meaning changed since read as they were meant."""
    made = {section: {**ADDED_KEYS.get(section, {}), **keys} if section in ADDED_KEYS else keys
            for section, keys in data.items()}
    if fmt < 2 and made.get("contact", {}).get("pair_style") == "auto":
        made["contact"] = dict(made["contact"], pair_style="granular")
    return made


def without_added_keys(inputs: dict) -> dict:
    """Stage inputs with every added key left out where it has the value older runs had."""
    return {k: {key: v for key, v in section.items() if ADDED_KEYS.get(k, {}).get(key, object()) != v}
            for k, section in inputs.items()}


def manifest_as_made(man: dict) -> dict:
    """A complete stage's record (stage.json) in today's terms: the results fields added since,
    at what a record without them meant, and the code that made it unknown (None) where a record
    predates commit, plugin_build and deck_sha256."""
    if man.get("status") != "complete":
        return man
    man = {"commit": None, "plugin_build": None, "deck_sha256": None, **man}
    results = {"at_rest": None, "ended_by_cap": [], **man.get("results", {})}
    if man.get("stage", "").endswith("-drop"):
        results.setdefault("atom_types", DROP_ATOM_TYPES)
    return dict(man, results=results)
