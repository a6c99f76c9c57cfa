"""A stage's files before anything runs: its phases for this deck (fresh, resumed after k phases
or from a checkpoint, extended, closed after the decided phases), the deck rendered from the
templates with every number computed here, the drop's suspended packing, the plan of the phases.
Pure: nothing is launched or written (dry runs and the behaviour guard render through here)."""

from __future__ import annotations

import json
import dataclasses


from granlab.outputs.tables import Event
from granlab.config.chain import ChainConfig
from granlab.engines import formats
from granlab.engines.decks import COLUMN_SPLIT, render
from granlab.physics.mixture import suspend
from granlab.engines.plugin import plugin_path
from granlab.chain.model import DECK, PLAN, Body, Checkpoint, FINAL_RESTART, Phase, SURFACE_PASSES, Scene, Stage, mark_active_bodies, mixture_radii, size_class, suspended_column
from granlab.chain.registry import STAGES
from granlab.engines import liggghts
from granlab.engines.liggghts import stage_context


def prepare(stage: Stage, scene: Scene, parent: dict, extend_s: float = 0.0,
            own: dict | None = None, resume: int = 0, checkpoint: dict | None = None,
            upto: int | None = None, closing_after: int | None = None) -> dict[str, str]:
    """Every file the stage needs in its directory, as text, before anything runs (dry runs, tests).

    ``resume = k`` continues a killed run of the stage (or its own last deck) after its k-th
    phase, from that phase's restart in the stage's own directory; with ``checkpoint`` (a
    checkpoint.json record) from inside phase k + 1. ``upto``: the deck ends after that phase
    (default: the stage's first decision, all phases for most stages); ``closing_after = n``:
    the stage's closing phases follow its n-th (Stage.closing)."""
    cfg = scene.cfg
    files: dict[str, str] = {}
    ctx = dict(scene.common.as_context(), stage=stage.name, plugin_path=str(plugin_path()),
               surface_radius=stage.surface_radius(cfg), surface_band=stage.surface_band(cfg),
               surface_passes=SURFACE_PASSES,
               history_mode="append" if extend_s or resume or checkpoint else "file",
               # a deck that continues the stage adds its frames to the stage's dump
               dump_append=" append yes" if extend_s or resume or checkpoint else "")
    rmax = cfg.mixture.max_radius_m
    half = cfg.container.radius_m + 2.0 * rmax
    restarted = bool(extend_s or resume or checkpoint)
    fresh_drop = stage.parent is None and not restarted
    if fresh_drop:
        files["particles.data"], column = suspended_particles(cfg, half)
        ctx["zcap"] = column + 2.0 * rmax
        ctx["data_file"] = "particles.data"
    else:
        start = own or parent
        # splash height: above the settled bed, or (resuming the drop itself) above its column
        ctx["zcap"] = (1.5 * start["results"]["surface_m"] + cfg.compaction().lift_m if start
                       else suspended_column(cfg)) + 2.0 * rmax
        ctx["parent_restart"] = FINAL_RESTART if extend_s else f"../{stage.parent}/{FINAL_RESTART}"
    # what carries over from the state we start from: its bodies (same fix IDs, restored from
    # the restart) and its stage-level variables
    if extend_s:
        ctx["persistent_bodies"] = stage.bodies_at_end(scene, own)
        ctx["stage_vars"] = stage.stage_vars(scene, own)
        ctx["phases"] = [extension_phase(stage, scene, own, extend_s)]
    else:
        before = STAGES[stage.parent] if stage.inherits_bodies else None
        ctx["persistent_bodies"] = before.bodies_at_end(scene, parent) if before else []
        ctx["stage_vars"] = before.stage_vars(scene, parent) if before else []
        ctx["phases"] = stage.phases(scene, parent)
        if closing_after is not None:
            ctx["phases"] = closed_after(ctx["phases"], closing_after, stage.closing(cfg))
    mark_active_bodies(scene, ctx["phases"], ctx["persistent_bodies"])
    mark_checkpoints(ctx["phases"], scene)
    files[PLAN] = plan(ctx["phases"], ctx["persistent_bodies"], scene.dt)
    if not extend_s:
        ctx["phases"] = ending_at(ctx["phases"], upto if upto is not None else first_deck(stage, cfg))
    if resume or checkpoint:
        done = ctx["phases"][:resume]
        ctx["persistent_bodies"] = bodies_after(done, ctx["persistent_bodies"])
        ctx["parent_restart"] = checkpoint["restart"] if checkpoint else done[-1].restarts[0]
        ctx["phases"] = ctx["phases"][resume:]
        if checkpoint:
            ctx["phases"][0] = resumed_phase(ctx["phases"][0], checkpoint, scene)
    # a replica's stage starts from its parent's bed with every particle moved (config.ReplicaSection);
    # its own restarts already hold the moved bed
    ctx["disturbance"] = (disturbance(cfg.replica) if cfg.replica.stage == stage.name and not restarted else None)
    ctx.update(engine_context(scene, fresh_drop, ctx["zcap"]))
    if scene.engine == "liggghts":
        if fresh_drop:
            files["particles.data"] = liggghts.stage_data(files["particles.data"], scene.particle_types)
        files.update(liggghts.place_meshes(ctx["phases"], ctx["persistent_bodies"]))
    deck = render(stage.template if not restarted else "chained.lmp.j2", ctx)
    files[DECK] = deck if scene.engine == "lammps" else liggghts.dialect(deck)
    return files


def disturbance(r) -> dict:
    """The deck's moves of a replica's starting bed: each coordinate by amplitude_m times a
    uniform deviate in [-1, 1], its own seed per direction (LAMMPS's atom-style random(); the
    moves depend on the ranks' split of the atoms, not only on the seed)."""
    return {"amplitude": r.amplitude_m, "moves": [(c, 3 * r.seed + k) for k, c in enumerate("xyz")]}


def first_deck(stage: Stage, cfg: ChainConfig) -> int:
    """How many phases a fresh deck runs: all of them, or as many as the stage asks for before
    any result of its own."""
    return stage.more_phases(cfg, [], None) if stage.more_phases else 10**6


def closed_after(phases: list[Phase], n: int, closing: int) -> list[Phase]:
    """The first n phases, then the closing ones (the last ``closing`` of the list) numbered on.
    A closing phase that takes a body off takes the placement the first n made last (the lid of
    the last impact run, not of the last one the stage could have run: on LIGGGHTS each
    placement is its own mesh)."""
    head, tail = phases[:n], phases[len(phases) - closing:]

    def placed_last(body: Body | None) -> Body | None:
        if body is None:
            return None
        return next((p.body_on for p in reversed(head) if p.body_on and p.body_on.id == body.id),
                    body)

    return head + [dataclasses.replace(p, index=n + 1 + k, body_off=placed_last(p.body_off))
                   for k, p in enumerate(tail)]


def phases_run(stage: Stage, cfg: ChainConfig, phases: list[Phase], events: list[Event]) -> list[Phase]:
    """The phase list the completed events belong to: closed after the decided phases once a
    closing phase has run."""
    closing = stage.closing(cfg)
    tags = {p.tag for p in phases[len(phases) - closing:]} if closing else set()
    decided = next((k for k, e in enumerate(events) if e["tag"] in tags), None)
    return phases if decided is None else closed_after(phases, decided, closing)


def next_deck(stage: Stage, cfg: ChainConfig, phases: list[Phase], events: list[Event], history) -> tuple[int, int | None]:
    """For a stage that decides as it goes: how many phases it has run when the next deck ends,
    and, once it closes, after how many decided phases (Stage.more_phases, Stage.closing)."""
    closing = stage.closing(cfg)
    run = phases_run(stage, cfg, phases, events)
    if run is not phases:    # closing: the rest of the closing phases
        decided = len(run) - closing
        return decided + closing, decided
    more = stage.more_phases(cfg, events, history)
    if more or not closing:
        return len(events) + more, None
    return len(events) + closing, len(events)


def ending_at(phases: list[Phase], upto: int) -> list[Phase]:
    """The phases up to ``upto``; the last one run writes the stage's final restart."""
    phases = phases[:upto]
    last = phases[-1]
    if FINAL_RESTART not in last.restarts:
        phases[-1] = dataclasses.replace(last, restarts=last.restarts + [FINAL_RESTART])
    return phases


def engine_context(scene: Scene, fresh_drop: bool, zcap: float) -> dict:
    """What the deck templates take from the engine: its base template and body macros, the
    group of the particles, the names its bed monitors go by (LAMMPS: the plugin's compute
    granlab/bed; LIGGGHTS: atom-style variables over its contact count), the MPI decomposition
    (a falling column or a settled bed; LIGGGHTS runs on one rank)."""
    if scene.engine == "liggghts":
        return dict(stage_context(scene.cfg, scene.particle_types, fresh_drop, 0.5 * zcap),
                    surface_pass_list=liggghts.surface_passes(SURFACE_PASSES))
    return {"base_template": "base.lmp.j2", "body_macros": "macros.lmp.j2", "particles": "all",
            "dump_time": " time yes", "restart_keeps_store_state": True,
            # the bed's monitors in one pass of the plugin's compute granlab/bed (its surface_rest
            # a variable, its flying volume an element)
            "zref_default": "v_surface_rest", "volflying": "v_volflying",
            # every stage split across the cylinder (x-y): the height split of a settled bed is
            # faster on bare LAMMPS (benchmarks/rank_speedup.py --split bed) but a 2-rank chain
            # split that way expanded its bed during compaction (not found why; decks.BED_SPLIT)
            "check_pre": "pre no ", "processors": COLUMN_SPLIT}


def plan(phases: list[Phase], persistent: list[Body], dt: float) -> str:
    """plan.json: the phases a deck runs (caps, bodies present) and the bodies' shapes, for the
    progress line and the body meshes of the viewer output."""
    present = persistent + [p.body_on for p in phases if p.body_on]
    return json.dumps({"phases": [{"index": p.index, "what": p.what, "max_s": p.max_steps * dt,
                                   "bodies": p.bodies} for p in phases],
                       "shapes": {b.id: b.shape.args for b in present}})


def checkpointable(p: Phase) -> bool:
    """A settling phase whose state is all in a restart: no body placed, no load, nothing evaluated
    once at its start (the drop, the settling after compaction)."""
    return not (p.fixed or p.body_on or p.body_off or p.load or p.hammer or p.fine
                or p.defines)


def mark_checkpoints(phases: list[Phase], scene: Scene) -> None:
    every = scene.cfg.numerics.checkpoint_interval_s
    for p in phases:
        if every > 0 and checkpointable(p):
            p.checkpoint = Checkpoint(max(1, round(every / (scene.check_steps * scene.dt))))


def resumed_phase(p: Phase, ck: dict, scene: Scene) -> Phase:
    """Phase p continued from its checkpoint: what is left of its minimum time and of its checks;
    it keeps its start time and body height for its event."""
    left = max(0, p.min_steps - scene.steps(ck["t_s"] - ck["t_start_s"]))
    return dataclasses.replace(p, min_steps=left, max_checks=max(0, p.max_checks - ck["checks"]),
                checkpoint=dataclasses.replace(p.checkpoint, previous=ck["restart"]),
                t_start=repr(ck["t_start_s"]), z_start=repr(ck["body_z_start_m"]),
                # the settling window goes on as it was (a checkpoint written before the window
                # was kept starts a new one)
                window_state=ck.get("window"),
                # checkpoints come after the minimum time: the deck's opening setup stands for the
                # one the uninterrupted run did after writing it. A second setup there changes the
                # order in which per-type bins sum the forces (measured: 7e-18 N at once, a tiny
                # drop 0.16 m apart at its end); with one setup resumes continue bit for bit.
                opening_run=left > 0)


def bodies_after(phases: list[Phase], persistent: list[Body]) -> list[Body]:
    """The bodies present after these phases (each as last defined): they carry on from a restart."""
    active = {b.id: b for b in persistent}
    for p in phases:
        if p.body_on:
            active[p.body_on.id] = p.body_on
        if p.body_off:
            active.pop(p.body_off.id, None)
    # their state (z, vz, history) comes from the restart; z here is only a placeholder
    return [dataclasses.replace(b, z="0.0") for b in active.values()]


def extension_phase(stage: Stage, scene: Scene, own: dict, seconds: float) -> Phase:
    """Continue the stage's last phase for ``seconds`` (PFC: restore; cycle N; save)."""
    last = own["events"][-1]
    p = scene.phase(last["phase"], "extend", f"extension of {last['tag']} by {seconds} s", seconds, seconds,
                    [FINAL_RESTART], fixed=True)
    if stage.pulse is not None:
        # the impact goes on: its load keeps its start time (zero after the pulse), its restart
        # is rewritten
        p.restarts = [f"{stage.impact_restart}_{last['phase']}.restart", FINAL_RESTART]
        p.load = stage.pulse(scene, repr(last["t_start_s"]), repr(last["body_z_start_m"]))
    return p


def suspended_particles(cfg: ChainConfig, half_width: float) -> tuple[str, float]:
    """LAMMPS data file of the suspended packing (report 4.2.1, 4.3.1) and the column height."""
    m = cfg.mixture
    radii, rng = mixture_radii(cfg)
    s = suspend(rng, radii, cfg.container.radius_m, cfg.drop.suspended_solid_fraction,
                gap_m=0.05 * m.min_radius_m, speed_m_s=cfg.drop.initial_speed_m_s)
    rmax = m.max_radius_m
    zhi = 2.0 * s.column_height_m + 0.2
    types = size_class(s.radius, m.radii_m)
    title = f"granlab suspended packing seed {cfg.numerics.seed} (SI units; one atom type per size class)"
    box = ((-half_width, half_width), (-half_width, half_width), (-2.0 * rmax, zhi))
    return formats.sphere_data(title, box, len(m.radii_m), types.tolist(), [2.0 * r for r in s.radius.tolist()],
                               cfg.particle.density_kg_m3, s.position.tolist(), s.velocity.tolist()), s.column_height_m
