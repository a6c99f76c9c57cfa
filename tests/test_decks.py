"""Golden rendered decks: what each stage runs, as plain text (paths normalised)."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import pytest

from granlab.config.chain import load_config
from granlab.errors import OutputError
from granlab.outputs.tables import EVENT_KEYS, parse_events
from granlab.engines.plugin import plugin_path
from granlab.engines.engine import ENGINES
from granlab.engines.lammps import Launch
from granlab.chain.registry import STAGES
from granlab.chain.model import Scene
from granlab.chain.deck import prepare
from conftest import TINY

GOLDEN = Path(__file__).parent / "golden"
PARENT = {"results": {"surface_m": 0.05, "plate_z_m": 0.051}}


# the compaction's closing deck (lid lifted off, bed settles) after its 2 impacts
DECKS = {"lwd-drop": {}, "lwd-compact": {}, "lwd-compact-closing": {"resume": 2, "closing_after": 2, "upto": 4},
         "lwd-plate": {}, "lwd-load": {}}


@pytest.mark.parametrize("name", sorted(DECKS))
def test_rendered_deck_matches_golden(name):
    cfg, _ = load_config("lwd", "demo", files=(TINY,))
    deck = prepare(STAGES[name.removesuffix("-closing")], Scene(cfg), PARENT, **DECKS[name])["deck.lmp"]
    deck = deck.replace(str(plugin_path()), "PLUGIN_PATH")
    golden = GOLDEN / f"{name}.lmp"
    if os.environ.get("GRANLAB_UPDATE_GOLDEN"):
        golden.write_text(deck)
    assert deck == golden.read_text()


def liggghts_config():
    import dataclasses
    cfg, _ = load_config("lwd", "demo", files=(TINY,))
    return dataclasses.replace(cfg, numerics=dataclasses.replace(cfg.numerics, engine="liggghts"))


@pytest.mark.parametrize("name", ["lwd-drop", "lwd-compact", "lwd-plate", "lwd-load"])
def test_rendered_liggghts_deck_matches_golden(name):
    files = prepare(STAGES[name], Scene(liggghts_config()), PARENT)
    golden = GOLDEN / f"{name}.lig"
    if os.environ.get("GRANLAB_UPDATE_GOLDEN"):
        golden.write_text(files["deck.lmp"])
    assert files["deck.lmp"] == golden.read_text()


@pytest.mark.parametrize("name", ["lwd-drop", "lwd-compact", "lwd-plate", "lwd-load"])
def test_liggghts_decks_use_only_what_liggghts_3_8_reads(name):
    """No granlab plugin, no immediate-variable formats, no triple quotes, no 'radius' in
    atom-style variables, no 'run pre no' (liggghts.dialect, base.lig.j2)."""
    files = prepare(STAGES[name], Scene(liggghts_config()), PARENT)
    deck = "\n".join(ln for ln in files["deck.lmp"].splitlines() if not ln.startswith("#"))
    assert "granlab/" not in deck and "plugin" not in deck and '"""' not in deck
    assert not re.search(r"\$\([^)]*:%", deck) and ":%" not in deck    # also inside nested parentheses
    assert not re.search(r"^variable\s+\S+\s+atom\s.*(?<![_a-z])radius", deck, re.M)
    assert "pre no" not in deck
    assert all(" update_on_run_end yes" in ln for ln in deck.splitlines() if ln.startswith("compute "))
    for stl in re.findall(r"file (\S+\.stl)", deck):
        assert files[stl].startswith("solid disc")


def test_extension_deck_continues_from_the_stage_restart():
    cfg, _ = load_config("lwd", "demo", files=(TINY,))
    own = dict(PARENT, events=[{"phase": 3, "tag": "impact3", "t_start_s": 1.0, "body_z_start_m": 0.05}])
    deck = prepare(STAGES["lwd-load"], Scene(cfg), PARENT, extend_s=0.1, own=own)["deck.lmp"]
    assert "read_restart    final.restart" in deck
    assert "append history.txt" in deck
    assert "variable        t0 equal 1.0" in deck
    assert "fix             plate all granlab/body" in deck



@pytest.mark.parametrize("name, terms", [("lwd-drop", ("height", "velocity")), ("lwd-compact", ("height", "body")),
                                         ("lwd-plate", ("height", "body")), ("lwd-load", ("height", "body"))])
def test_each_phase_settles_by_the_reports_conditions_for_it(name, terms):
    # report 4.2.1: the drop by the mean height and velocity; 4.2.3: the plate by its position and
    # the mean height, no velocity condition; the lid's drops and the load's pauses as the plate
    cfg, _ = load_config("lwd", "demo")    # the demo's caps leave every phase its checks
    deck = prepare(STAGES[name], Scene(cfg), PARENT)["deck.lmp"]
    conditions = [ln for ln in deck.splitlines() if ln.startswith("variable        settled equal")]
    assert conditions
    for line in conditions[:1]:
        assert "v_w_height_rate" in line and "v_landed" in line
        assert ("v_w_velocity_rate" in line) == ("velocity" in terms)
        assert ("v_w_body_rate" in line) == ("body" in terms)


def test_the_liggghts_closing_deck_takes_off_the_lid_of_the_last_impact_run():
    # each lid placement is its own mesh on LIGGGHTS: after 2 impacts the lid lifted off is
    # impact 2's, not that of the last impact the stage could have run (compact.max_impacts)
    import dataclasses
    cfg = liggghts_config()
    cfg = dataclasses.replace(cfg, compact=dataclasses.replace(cfg.compact, max_impacts=5))
    files = prepare(STAGES["lwd-compact"], Scene(cfg), PARENT, **DECKS["lwd-compact-closing"])
    deck = files["deck.lmp"]    # (the LIGGGHTS dialect's deck, under the same name)
    unfixed = [line.split()[1] for line in deck.splitlines() if line.startswith("unfix")]
    assert any("impact2" in name for name in unfixed)
    assert not any(f"impact{cfg.compact.max_impacts}" in name for name in unfixed)


def test_the_phase_end_the_deck_prints_has_every_key_of_an_event():
    """macros.lmp.j2's phase_end line and outputs.tables.Event name the same keys (the deck's
    fixed and settled become the event's reason)."""
    import re
    cfg, _ = load_config("lwd", "demo", files=(TINY,))
    deck = prepare(STAGES["lwd-load"], Scene(cfg), PARENT)["deck.lmp"]
    line = next(ln for ln in deck.splitlines() if '"event": "phase_end"' in ln)
    printed = set(re.findall(r'"(\w+)": ', line)) - {"checks", "height_m_s", "velocity_m_s2", "body_m_s"}
    assert printed == set(EVENT_KEYS) - {"reason"} | {"fixed", "settled"}


def test_an_event_without_a_key_is_refused_with_the_stage_to_rerun(tmp_path):
    (tmp_path / "events.jsonl").write_text(json.dumps({"event": "phase_end", "phase": 1, "tag": "drop", "fixed": 0,
                                                       "settled": 1}) + "\n")
    with pytest.raises(OutputError, match="phase 1 lacks t_start_s"):
        parse_events(tmp_path)


def test_each_engine_names_how_its_decks_are_launched():
    assert ENGINES["lammps"].launched(Launch(np=1)) == "in-process lammps module"
    assert ENGINES["lammps"].launched(Launch(np=2)) == "mpiexec -n 2 lmp"
    assert ENGINES["liggghts"].launched(Launch(np=2)) == "liggghts, 1 rank"    # Debian's build is serial
