"""Plots of a run and of a sweep (PNG, headless matplotlib), as the report draws them:
compaction (Figs. 18, 27), plate placement, the load (Fig. 20), DCP penetration with the blows
marked (Fig. 29); for sweeps Delta / E_LWD / DPI against tau and mu (Figs. 57, 58, 62) and the
translated results against the field targets (Figs. 65, 69)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from granlab.figures import pyplot, save_png
from granlab.outputs.tables import Event, parse_history
from granlab.physics import translation as tr
from granlab.run.runs import complete_manifests
from granlab.rundir import read_json
from granlab.studies.trends import values_text


@dataclass(frozen=True)
class Curve:
    column: str
    label: str
    scale: float = 1.0      # to the plotted unit
    right: bool = False     # on the right-hand axis


@dataclass(frozen=True)
class RunPlot:
    stage: str
    name: str               # PNG file name (without .png)
    title: str
    curves: tuple[Curve, ...]
    marks: str = "impact"   # what a new phase is called (vertical lines)


RUN_PLOTS = {
    "lwd": (
        RunPlot("lwd-compact", "compaction", "Compaction by the lid (report Fig. 18)",
                (Curve("body_z_m", "lid base z (mm)", 1e3), Curve("solid_fraction", "solid fraction", right=True))),
        RunPlot("lwd-plate", "plate", "Plate placement",
                (Curve("body_z_m", "plate base z (mm)", 1e3), Curve("body_vz_m_s", "plate velocity (m/s)", right=True)),
                marks=""),
        RunPlot("lwd-load", "load", "LWD load (report Fig. 20)",
                (Curve("load_n", "applied force (N)"), Curve("deflection_um", "plate deflection (um)", right=True))),
    ),
    "dcp": (
        RunPlot("dcp-compact", "compaction", "Compaction by the surcharge (report Fig. 27)",
                (Curve("surcharge_z_m", "surcharge base z (mm)", 1e3),
                 Curve("solid_fraction", "solid fraction", right=True))),
        RunPlot("dcp-cone", "cone", "Cone-rod placement",
                (Curve("penetration_mm", "penetration (mm)"), Curve("cone_vz_m_s", "cone velocity (m/s)", right=True)),
                marks=""),
        RunPlot("dcp-load", "penetration", "DCP penetration, blows marked (report Fig. 29)",
                (Curve("penetration_mm", "penetration (mm)"), Curve("load_n", "applied force (kN)", 1e-3, right=True)),
                marks="blow"),
    ),
}


BODY_COLUMNS = ("body_z_m", "body_vz_m_s", "surcharge_z_m", "cone_vz_m_s")


def phase_label(tag: str, marks: str) -> str:
    """A phase's name on a plot: its number for the stage's impacts or blows ("impact 3"), its own
    name for the others ("lid off", "settle")."""
    number = tag.removeprefix("impact").removeprefix("blow")
    return f"{marks} {number}" if number.isdigit() else tag.replace("_", " ")


def draw_run_plot(spec: RunPlot, df: pd.DataFrame, events: list[Event], out: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    axes = {False: ax, True: ax.twinx() if any(c.right for c in spec.curves) else ax}
    t = df["time_s"].to_numpy()
    for colour, c in zip(("tab:blue", "tab:red", "tab:green"), spec.curves):
        y = df[c.column].to_numpy() * c.scale
        if c.column in BODY_COLUMNS:   # a body's columns read 0 while it is off the bed (the lid removed)
            y = np.where(df[c.column].to_numpy() == 0.0, np.nan, y)
        axes[c.right].plot(t, y, color=colour, lw=1.0, label=c.label)
        axes[c.right].set_ylabel(c.label, color=colour)
    if spec.marks:
        # one mark per start time: an instant phase (the lid's removal) shares it with the next
        marks: dict[float, list[str]] = {}
        for e in events:
            marks.setdefault(e["t_start_s"], []).append(phase_label(e["tag"], spec.marks))
        for t0, labels in marks.items():
            ax.axvline(t0, color="0.6", lw=0.6, ls=":")
            ax.annotate(", ".join(labels), (t0, 1.0), xycoords=("data", "axes fraction"),
                        fontsize=7, rotation=90, va="top", ha="right", color="0.4")
    ax.set_xlabel("time (s)")
    ax.set_title(spec.title, fontsize=10)
    fig.tight_layout()
    return save_png(fig, out)


def draw_load_loops(df: pd.DataFrame, out: Path) -> Path:
    """LWD: the applied force against the plate's deflection, one loop per pulse (report Fig. 20's
    pulses, force against deflection rather than both against time)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for phase, pulse in df.groupby("phase"):
        ax.plot(pulse["deflection_um"], pulse["load_n"], lw=0.9, label=f"impact {phase}")
    ax.set_xlabel("plate deflection (um)")
    ax.set_ylabel("applied force (N)")
    ax.set_title("Load against plate deflection, each impact (the pulses of report Fig. 20)", fontsize=10)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    return save_png(fig, out)


def draw_peaks(peaks_um: list[float], averaged: int, delta_um: float | None, out: Path) -> Path:
    """LWD: each impact's peak deflection, the ones averaged into Delta marked (report 4.2.4)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    n = np.arange(1, len(peaks_um) + 1)
    used = n > len(peaks_um) - averaged
    ax.plot(n[~used], np.asarray(peaks_um)[~used], "o", color="0.6", label="seating impacts")
    ax.plot(n[used], np.asarray(peaks_um)[used], "o", color="tab:red", label=f"averaged (last {averaged})")
    if delta_um is not None:
        ax.axhline(delta_um, color="tab:red", lw=0.8, ls="--", label=f"Delta = {delta_um:.4g} um")
    ax.set_xticks(n)
    ax.set_xlabel("impact")
    ax.set_ylabel("peak deflection (um)")
    ax.set_title("Peak plate deflection per impact", fontsize=10)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return save_png(fig, out)


def draw_blows(initial_mm: float, per_blow_mm: list[float], dpi_mm: float | None, out: Path) -> Path:
    """DCP: the cone's penetration against the blow count (blow 0: its seat under its own weight),
    the field's DCP curve (report 4.3.4, Table 14)."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    depth = initial_mm + np.concatenate([[0.0], np.cumsum(per_blow_mm)])
    ax.plot(np.arange(len(depth)), depth, "o-", color="tab:blue", lw=1.0)
    ax.set_xticks(np.arange(len(depth)))
    ax.invert_yaxis()
    ax.set_xlabel("blows")
    ax.set_ylabel("penetration (mm)")
    title = "DCP penetration against blow count" + (f" (DPI {dpi_mm:.3g} mm/blow)" if dpi_mm is not None else "")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return save_png(fig, out)


def run_plots(rundir: Path, test: str, out_dir: Path | None = None) -> list[Path]:
    """Every plot of the run's complete stages (out_dir defaults to RUN/plots)."""
    out_dir = out_dir or rundir / "plots"
    out_dir.mkdir(parents=True, exist_ok=True)
    done = complete_manifests(rundir, test)
    made = []
    for spec in RUN_PLOTS[test]:
        if spec.stage in done:
            made.append(draw_run_plot(spec, parse_history(rundir / spec.stage, test), done[spec.stage]["events"],
                                      out_dir / f"{spec.name}.png"))
    summary = read_json(rundir / "summary.json") if (rundir / "summary.json").exists() else {}
    if "lwd-load" in done:
        made.append(draw_load_loops(parse_history(rundir / "lwd-load", test), out_dir / "load_loops.png"))
        if summary.get("peak_deflections_um"):
            averaged = read_json(rundir / "config.json")["data"]["load"]["averaged_impacts"]
            made.append(draw_peaks(summary["peak_deflections_um"], averaged, summary.get("delta_um"),
                                   out_dir / "peaks.png"))
    if "dcp-load" in done and summary.get("penetrations_mm"):
        made.append(draw_blows(summary.get("initial_penetration_mm", 0.0), summary["penetrations_mm"],
                               summary.get("dpi_mm"), out_dir / "blows.png"))
    return made


SWEEP_OBSERVABLES = {"lwd": (("delta_um", "Delta_DEM (um)"), ("e_lwd_mpa", "E_LWD (MPa)")),
                     "dcp": (("dpi_mm", "DPI_DEM (mm/blow)"),)}


def scene_label(keys: list[str], values) -> str:
    """'count 900, ' for a sweep of several scenes, '' for one."""
    return values_text(zip(keys, values if isinstance(values, tuple) else (values,))) + ", " if keys else ""


def sweep_lines(ax, done: pd.DataFrame, col: str, scenes: list[str], by: str, along: str, marker: str, label) -> None:
    """One line per scene and value of `by` against `along`: the mean of the members there (the
    seeds of a sweep over seeds), with their s.d. as error bars."""
    for key, grp in done.groupby([*scenes, by], sort=False, dropna=False):
        g = grp.groupby(along)[col].agg(["mean", "std"]).sort_index()
        ax.errorbar(g.index, g["mean"], yerr=g["std"].fillna(0.0), fmt=marker + "-", capsize=3,
                    label=scene_label(scenes, key[:-1]) + label(key[-1]))


def sweep_plots(table: pd.DataFrame, test: str, out_dir: Path, maps=None, scale=None,
                scenes: list[str] = ()) -> list[Path]:
    """Sweep results against tau (one line per mu) and against mu (one line per tau), report
    Figs. 57, 58, 62, a line for each scene of the sweep (its other varied keys), each point the
    mean over the members there; and translated to the field against the targets, Figs. 65, 69."""
    plt = pyplot()
    done = table[table["complete"]].dropna(subset=["mu", "tau_kpa"]) if len(table) else table
    scenes = [k for k in scenes if k in done]
    made = []
    for col, label in SWEEP_OBSERVABLES[test]:
        if col not in done or done.empty:
            continue
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.0, 3.6), sharey=True)
        sweep_lines(a1, done, col, scenes, "mu", "tau_kpa", "o", lambda mu: f"mu = {mu:g}")
        sweep_lines(a2, done, col, scenes, "tau_kpa", "mu", "s", lambda tau: f"tau = {tau:g} kPa")
        a1.set_xlabel("model suction tau_DEM,eq (kPa), moisture rising to the left")
        a1.invert_xaxis()
        a2.set_xlabel("friction mu, fines rising to the left")
        a2.invert_xaxis()
        a1.set_ylabel(label)
        for a in (a1, a2):
            a.legend(fontsize=7)
        repeats = done.groupby([*scenes, "mu", "tau_kpa"], dropna=False)[col].count().max() > 1
        fig.suptitle(f"{test.upper()} sweep: {label} (report Figs. {'57, 58' if test == 'lwd' else '62'})"
                     + ("; each point the mean of its members, bars their s.d." if repeats else ""), fontsize=10)
        fig.tight_layout()
        made.append(save_png(fig, out_dir / f"sweep_{col}.png"))
    col = SWEEP_OBSERVABLES[test][0][0]
    if col in done and not done.empty:
        maps, scale = maps or tr.MAPS[test], scale or tr.SCALE[test]
        fig, ax = plt.subplots(figsize=(6.4, 3.8))
        w_line = np.linspace(5.0, 11.0, 50)
        for (mu, grp), colour in zip(done.groupby("mu"), ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple")):
            g = grp.sort_values("tau_kpa")
            gn = maps.gn(mu)
            ax.plot([maps.w(t) for t in g["tau_kpa"]], [scale(v) for v in g[col]], "o", color=colour,
                    label=f"model, mu {mu:g} -> GN {gn:.2f}")
            ax.plot(w_line, [tr.FIELD[test](gn, w) for w in w_line], "--", color=colour, lw=0.8,
                    label=f"field target, GN {gn:.2f}")
        ax.set_xlabel("gravimetric moisture w (%)")
        ax.set_ylabel("Delta (um)" if test == "lwd" else "DPI (mm/blow)")
        ax.set_title(f"Translated to the field (report Fig. {'65' if test == 'lwd' else '69'})", fontsize=10)
        ax.legend(fontsize=6)
        fig.tight_layout()
        made.append(save_png(fig, out_dir / "sweep_translated.png"))
    return made
